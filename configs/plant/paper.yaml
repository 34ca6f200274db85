# seat-env plant preset 'paper', calibrated by `seat-env calibrate --target paper`
# against Table 2 simulation column (55 kg, sky-hook); Table 1 fixed, driver range 0-10 V. Free: m_frame, k_spring, x_stop, k_stop, c_stop, f_coulomb, c_friction, g_sky.
# Nelder-Mead, 490 evaluations, seeds [11, 12, 13, 14, 15, 16, 17, 18], 120 s per run.
# Calibration result (mean of those seeds): 1.02: TFE 1.048 s_tx 14.8 mm, 1.36: TFE 1.026 s_tx 22.0 mm, 1.91: TFE 0.995 s_tx 28.4 mm.
# Paper: TFE [1.05, 1.023, 0.997], s_tx [14.7, 22.1, 28.5] mm.
m_frame: 30.584420687980824
k_spring: 449.8650601274406
x_stop: 0.012487492802605074
k_stop: 268217.75537556765
c_stop: 305.5034419330135
f_coulomb: 27.30922173923719
v_friction: 0.01
c_friction: 568.9522774435605
u_min: 0.0
u_max: 10.0
g_sky: 470.4461366759759
c: 1000.0
f0: 0.0
delta: 400.0
beta: 300.0
gamma: 100.0
a1: 40.0
a0: 900.0
b2: -1.0
b1: 20.0
b0: 60.0
t_mr: 0.01
k_mr: 0.42

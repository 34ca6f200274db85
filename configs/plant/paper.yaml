# seat-env plant preset 'paper', calibrated by `seat-env calibrate --target paper`
# against Table 2 simulation column (55 kg, sky-hook); Table 1 fixed. Free: m_frame, k_spring, x_stop, k_stop, c_stop, f_coulomb, c_friction, u_max, g_sky.
# Nelder-Mead, 340 evaluations, seeds [11, 12, 13, 14, 15, 16, 17, 18], 120 s per run.
# Calibration result (mean of those seeds): 1.02: TFE 1.047 s_tx 14.8 mm, 1.36: TFE 1.027 s_tx 22.0 mm, 1.91: TFE 0.996 s_tx 28.5 mm.
# Paper: TFE [1.05, 1.023, 0.997], s_tx [14.7, 22.1, 28.5] mm.
m_frame: 19.124718964113164
k_spring: 679.622327119387
x_stop: 0.013055783536824968
k_stop: 543786.774481564
c_stop: 349.00292702796696
f_coulomb: 25.339226391372602
v_friction: 0.01
c_friction: 297.3301541224929
u_min: 0.0
u_max: 3.387940819562303
g_sky: 294.47545557405266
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

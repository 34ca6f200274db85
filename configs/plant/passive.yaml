# seat-env plant preset 'passive', calibrated by `seat-env calibrate --target passive`
# against Table 3 passive column (90 kg); frame, springs, stops' stiffness and friction of the paper
# preset; a conventional passive damper (a1 = b1 = b2 = 0) in place of the MR damper. Free: a0, b0, c, x_stop.
# Nelder-Mead, 120 evaluations, seeds [11, 12, 13, 14, 15, 16, 17, 18], 120 s per run.
# Calibration result (mean of those seeds): 1.02: TFE 1.050 s_tx 18.3 mm, 1.36: TFE 1.045 s_tx 24.3 mm, 1.91: TFE 1.071 s_tx 28.9 mm.
# Paper: TFE [1.05, 1.046, 1.071], s_tx [18.2, 25.1, 28.2] mm.
m_frame: 30.584420687980824
k_spring: 449.8650601274406
x_stop: 0.010916887848384233
k_stop: 268217.75537556765
c_stop: 305.5034419330135
f_coulomb: 27.30922173923719
v_friction: 0.01
c_friction: 568.9522774435605
u_min: 0.0
u_max: 10.0
g_sky: 470.4461366759759
c: 13297.935383184109
f0: 0.0
delta: 400.0
beta: 300.0
gamma: 100.0
a1: 0.0
a0: 952.0245489783811
b2: 0.0
b1: 0.0
b0: 42.51938630383439
t_mr: 0.01
k_mr: 0.42

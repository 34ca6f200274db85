# seat-env plant preset 'passive', calibrated by `seat-env calibrate --target passive`
# against Table 3 passive column (90 kg); frame, springs, stops' stiffness and friction of the paper
# preset; a conventional passive damper (a1 = b1 = b2 = 0) in place of the MR damper. Free: a0, b0, c, x_stop.
# Nelder-Mead, 204 evaluations, seeds [11, 12, 13, 14, 15, 16, 17, 18], 120 s per run.
# Calibration result (mean of those seeds): 1.02: TFE 1.050 s_tx 18.4 mm, 1.36: TFE 1.046 s_tx 24.7 mm, 1.91: TFE 1.071 s_tx 28.4 mm.
# Paper: TFE [1.05, 1.046, 1.071], s_tx [18.2, 25.1, 28.2] mm.
m_frame: 19.124718964113164
k_spring: 679.622327119387
x_stop: 0.0118111559800856
k_stop: 543786.774481564
c_stop: 349.00292702796696
f_coulomb: 25.339226391372602
v_friction: 0.01
c_friction: 297.3301541224929
u_min: 0.0
u_max: 3.387940819562303
g_sky: 294.47545557405266
c: 12242.627132242262
f0: 0.0
delta: 400.0
beta: 300.0
gamma: 100.0
a1: 0.0
a0: 1072.4810982141037
b2: 0.0
b1: 0.0
b0: 35.74625181797344
t_mr: 0.01
k_mr: 0.42

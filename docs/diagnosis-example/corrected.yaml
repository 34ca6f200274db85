# seat-env plant file written by `seat-env diagnose --export-plant`
# nominal plant: paper; data: fit; held out: holdout folder: hold
# fit runs: c0-55kg, c3-90kg, sky-55kg, sky-90kg
# held-out: c1-55kg-h, sky-90kg-h
# verdict: the model over-predicts transmissibility at 4-10 Hz under all controllers; compliant damper mounts (k 5.99e+04 N/m, c 0 N s/m) and 3.00 mm of free play in the damper mount (piston held inside it: 0.99) explain 99 % of it on held-out runs (2.10 -> 0.02 dB; TFE error 4.9 -> 0.1 %, s_tx error 17.8 -> 0.1 %)
# held-out gap 2.1009 -> 0.0218 dB (noise floor 0.3545 dB); shrink 0.9896, TFE 0.9905, s_tx 0.9965
# fitted values carry their +-1 sd (least-squares Jacobian) and the component they belong to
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
free_play_m: 0.00300074060063248  # effect free_play/piston, +-4.76e-06
free_play_hold: 0.9907041722287573  # effect free_play/piston, +-0.00151
k_mount: 59909.517914959026  # effect mount_compliance, +-74.9
c_mount: 0.0003899025991820641  # effect mount_compliance, +-1.51

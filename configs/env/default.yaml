# SeatSuspension-v0 defaults (seat_env/env.py keeps the same values; tests check they agree).
# Override any of them: gymnasium.make("SeatSuspension-v0", key=value) or on the command line of
# `seat-env train ... --set env.key=value`.
plant: paper
load_kg: [55.0, 90.0]       # kg, drawn uniformly per episode
rms_ms2: [0.8, 2.0]         # m/s^2, drawn uniformly per episode
band_hz: [0.5, 10.0]
episode_s: 30.0
control_hz: 100.0
sample_hz: 1000.0
internal_hz: 1000.0      # lowest RK4 rate, Hz; plants with free play or a compliant mount get >= 2 kHz
stop_penalty: 0.5           # (m/s^2)^2 per mm^2 of stop penetration, squared and averaged
f_hp: 0.05                  # Hz, corner of the absolute-velocity estimator
stroke_penalty: 0.0         # (m/s^2)^2 per mm^2 beyond +-x_soft (off)
x_soft: null                # m; null = x_stop
normalize_wd: false         # true: Wd term divided by the episode's weighted base mean square (-TFE^2)
randomize: null             # plant drawn per episode (seat_env/randomize.py), e.g.
                            # {control_delay.delay_s: [0.0, 0.08], x_stop: [0.9, 1.4]}

# seat-env train --algo ppo --config ppo-robust: configs/train/ppo.yaml on a randomised plant
# (seat_env/randomize.py), for a policy that holds on seats that are not the nominal model.
# Every effect of the catalogue and the limit stops are drawn per episode, each env its own.
algo: ppo
total_timesteps: 3000000
n_envs: 8
seed: 0
torch_threads: 1
policy: MlpPolicy
policy_kwargs: {net_arch: [64, 64], log_std_init: -1.0}
policy_init_action: -1.0
rescale_actions: true
obs_scale: [2.0, 2.0, 0.01, 0.1, 0.1, 10.0]
frame_stack: 1                     # >1: the policy sees the last N observations (to sense a delay)
env:
  plant: paper
  load_kg: [55.0, 90.0]
  rms_ms2: [0.8, 2.0]
  episode_s: 30.0
  normalize_wd: true
  stop_penalty: 0.5
  stroke_penalty: 0.1
  x_soft: 0.004
  randomize:
    control_delay.delay_s: [0.0, 0.06]                 # s
    human_body.body_mass_ratio: [0.0, 0.75]
    human_body.body_f_hz: [2.0, 4.0]                   # Hz
    human_body.body_zeta: [0.1, 0.45]
    mount_compliance.k_mount: {dist: loguniform, low: 1.5e4, high: 3.0e5}   # N/m
    free_play.free_play_m: [0.0, 0.003]                # m, total
    stiction.f_stiction: [0.0, 100.0]                  # N
    x_stop: [0.9, 1.25]                                # x the preset's
    k_stop: {dist: loguniform, low: 0.6, high: 1.6}    # x the preset's
hyper:
  n_steps: 1024
  batch_size: 512
  n_epochs: 10
  learning_rate: 3.0e-4
  gamma: 0.98
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  use_sde: true
  sde_sample_freq: 32
eval:
  every_steps: 100000
  loads: [55.0, 90.0]
  rms: [1.02, 1.36, 1.91]
  duration_s: 30.0
  seed: 90001
checkpoint_every: 250000

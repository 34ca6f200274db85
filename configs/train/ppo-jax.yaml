# seat-env train --algo ppo --config ppo-jax: configs/train/ppo-wide.yaml (64 envs x 128 steps per rollout, ppo.yaml's
# update: minibatches of 512, 10 epochs) on the JAX trainer: the same PPO with its update compiled by JAX, several
# times faster end to end (docs/training-speed.md). Needs the jax extra (pip install 'seat-env[jax]'; make installs it).
algo: ppo
trainer: jax
total_timesteps: 3000000
n_envs: 64
seed: 0
torch_threads: 1
env_threads: 1                     # numba threads of the vector env (0: one per core; beside torch, 1 is fastest)
policy: MlpPolicy
policy_kwargs: {net_arch: [64, 64], log_std_init: -1.0}
policy_init_action: -1.0           # start at u_min (the passive seat at 0 V), in [-1, 1] units
rescale_actions: true              # the policy acts in [-1, 1] -> [u_min, u_max] V
obs_scale: [2.0, 2.0, 0.01, 0.1, 0.1, 10.0]   # a_seat, a_base, x_rel, v_rel, v_abs, u_prev
env:                               # SeatSuspension-v0 keywords (configs/env/default.yaml for the rest)
  plant: paper
  load_kg: [55.0, 90.0]
  rms_ms2: [0.8, 2.0]
  episode_s: 30.0
  normalize_wd: true               # Wd term as -TFE^2 per step: intensities weigh alike
  stop_penalty: 0.5
  stroke_penalty: 0.1              # ask for less stroke before the stops: a TFE-stroke trade-off
  x_soft: 0.004
hyper:
  n_steps: 128
  batch_size: 512
  n_epochs: 10
  learning_rate: 3.0e-4
  gamma: 0.98
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  use_sde: true                    # state-dependent, time-correlated exploration (gSDE)
  sde_sample_freq: 32
eval:                              # periodic physical evaluation, logged to TensorBoard
  every_steps: 500000               # less often than ppo.yaml: at this speed, every 100k would be a large share of a run
  loads: [55.0, 90.0]
  rms: [1.02, 1.36, 1.91]
  duration_s: 30.0
  seed: 90001
checkpoint_every: 250000

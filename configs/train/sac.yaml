# seat-env train --algo sac: slow on 2 cores (about 100 steps/s); see ppo.yaml for the keys.
algo: sac
total_timesteps: 200000
n_envs: 4
seed: 0
torch_threads: 1
policy: MlpPolicy
policy_kwargs: {net_arch: [64, 64]}
rescale_actions: true
obs_scale: [2.0, 2.0, 0.01, 0.1, 0.1, 10.0]
env:
  plant: paper
  load_kg: [55.0, 90.0]
  rms_ms2: [0.8, 2.0]
  episode_s: 30.0
  normalize_wd: true
  stop_penalty: 0.5
  stroke_penalty: 0.1
  x_soft: 0.004
hyper:
  learning_rate: 3.0e-4
  buffer_size: 300000
  batch_size: 256
  gamma: 0.98
  tau: 0.005
  learning_starts: 5000
  train_freq: 4
  gradient_steps: 1
eval:
  every_steps: 50000
  loads: [55.0, 90.0]
  rms: [1.02, 1.36, 1.91]
  duration_s: 30.0
  seed: 90001
checkpoint_every: 100000

# seat-env sweep configs/sweep/ppo-jax-seeds.yaml: configs/train/ppo-jax.yaml (PPO with the JAX update), 5 seeds.
# Keys: see seat_env/sweep/spec.py. Quick look: --trials 2 --total-timesteps 20000
algo: ppo
train_config: ppo-jax              # configs/train/<name>.yaml or a YAML path
total_timesteps: 3000000           # per trial
trials: 5                          # trials per setting, one per seed: first_seed, first_seed + 1, ...
first_seed: 1
set: {}                            # --set overrides of the training config, for every trial
space: {}                          # --set keys that vary: {grid: [..]}, {choice: [..]}, {uniform: [lo, hi]},
                                   # {loguniform: [lo, hi]} or {randint: [lo, hi]} (hi excluded)
samples: 1                         # draws of the random entries of the space (each draw is one setting)
metric: worst_margin               # worst margin against the strongest causal front on the validation seeds
eval_every: 100000                 # timesteps between validation evaluations (each one reported and checkpointed)
validation:                        # the front benchmark's criteria, on the validation excitation seeds
  plant: paper
  seeds: [32001, 32002, 32003, 32004, 32005, 32006, 32007, 32008]
  duration_s: 120.0
  loads: [55.0, 90.0]
  rms: [1.02, 1.36, 1.91]
scheduler: null                    # or {asha: {grace_steps: 300000, reduction_factor: 3}}
cpus_per_trial: 1
max_failures: 2                    # retries of a trial whose worker dies, from its last checkpoint

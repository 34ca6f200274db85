"""``seat-env train``: RL damper policies on the native vector env.

Writes ``<logdir>/<name>/``: TensorBoard event files (SB3's scalars plus
``physical/*``: TFE, s_tx and stop contacts per load and intensity from a
periodic deterministic evaluation), ``checkpoints/*.zip``, ``final.zip`` and
``train.json`` (config, timings, final evaluation), ``run.json`` (the resolved
config, for ``--resume``) and, after Ctrl-C or SIGTERM, ``interrupted.zip``. CPU
only; reproducible under ``--seed`` (one torch thread, seeded envs; the env's
numba kernels on ``env_threads``, default 1).

====================  ==========================================================
module                job
====================  ==========================================================
``run``               :func:`train`: plan, check, hand to the trainer, record
``plan``              a fresh or resumed run, checked before any work
``config``            the training config with ``--set`` overrides, checked
``trainer``           the trainers by name (the config's ``trainer``)
``sb3_trainer``       the Stable-Baselines3 trainer
``batched_trainer``   PPO on whole-batch loops (``trainer: batched``)
``batched_ppo``       those loops: SB3's PPO, batched, the same policy
``jax_trainer``       PPO on those loops with a JAX update (``trainer: jax``)
``jax_ppo``           that model: the torch policy, the update in JAX
``jax_update``        SB3's PPO update as one compiled JAX function
``algorithm``         what differs per algorithm; ``ppo``, ``sac``, ``td3``
``algorithms``        the algorithms by ``--algo`` name
``callbacks``         progress bar, physical evaluation, checkpoints, stop
``monitor``           the batched physical evaluation
``interrupt``         stopping cleanly on SIGINT / SIGTERM
``resume``            ``run.json``, the latest model, continuing from it
``saving``            policy zips with ``seat_env.json``; warm starts
``budget``            the run's memory, estimated before allocating
====================  ==========================================================

Importing this package loads neither torch, Stable-Baselines3 nor JAX.
"""

from .algorithms import ALGOS
from .config import load_train_config
from .resume import RUN_FILE
from .run import train

__all__ = ["ALGOS", "RUN_FILE", "load_train_config", "train"]

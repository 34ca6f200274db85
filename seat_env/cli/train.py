"""``seat-env train``: train an RL damper policy (:mod:`seat_env.agents.training`).

    seat-env train --algo ppo|sac|td3 [--config configs/train/<algo>.yaml]
                   [--total-timesteps N] [--n-envs N] [--seed S] [--logdir DIR] [--name NAME]
                   [--set key=value ...] [--plant P] [--warm-start POLICY.zip]
    seat-env train --resume RUN_DIR [--total-timesteps N]
"""

from __future__ import annotations

import argparse
import sys

from ..agents.training.algorithms import ALGOS
from ..errors import InputError
from . import options as o

HINT = "lower --n-envs"


def add_parser(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser("train", help="train an RL damper policy (Stable-Baselines3)",
                              description="Train PPO, SAC or TD3 on the native vector env; TensorBoard logs, "
                                          "checkpoints and the final model under runs/<name>/.")
    p.add_argument("--algo", choices=ALGOS, help="algorithm (required unless --resume)")
    p.add_argument("--resume", metavar="RUN_DIR", help="continue an interrupted or checkpointed run in place")
    p.add_argument("--config", help="training YAML (default configs/train/<algo>.yaml)")
    p.add_argument("--total-timesteps", type=o.whole(1))
    p.add_argument("--n-envs", type=o.whole(1))
    p.add_argument("--seed", type=o.whole(0, 2 ** 32))
    p.add_argument("--logdir", help="folder for TensorBoard logs and models (default runs/<name>/)")
    p.add_argument("--name", help="run name (default <algo>-s<seed>-<time>)")
    p.add_argument("--set", action="append", metavar="KEY=VALUE", dest="overrides",
                   help="override a config entry, e.g. --set hyper.learning_rate=1e-4 (repeatable)")
    p.add_argument("--plant", help="plant preset or YAML to train on, e.g. a diagnose --export-plant file "
                                   "(the same as --set env.plant=...)")
    p.add_argument("--warm-start", metavar="POLICY.zip", help="start from this policy's network weights "
                                                              "(tensors only), e.g. to fine-tune on a randomised plant")
    p.add_argument("--quiet", "--no-progress", dest="no_progress", action="store_true",
                   help="no progress output (a bar on a terminal, a few lines otherwise)")
    p.set_defaults(func=run, memory_hint=HINT)
    return p


def check_resume_options(a: argparse.Namespace) -> None:
    """``--resume`` continues a run as it was started: only --total-timesteps may change."""
    given = [opt for opt, v in (("--algo", a.algo), ("--config", a.config), ("--set", a.overrides),
                                ("--n-envs", a.n_envs), ("--seed", a.seed), ("--logdir", a.logdir),
                                ("--name", a.name), ("--warm-start", a.warm_start)) if v]
    if given:
        raise InputError(f"--resume continues the run as it was started: {', '.join(given)} cannot change it "
                         "(only --total-timesteps can)")


def report(rec: dict) -> int:
    """Print what the run did; the exit code (128 + signal after an interrupt)."""
    from ..agents.training.interrupt import exit_code

    if rec.get("interrupted"):
        print(f"seat-env: interrupted ({rec['interrupted']}) at step {rec['timesteps']} of {rec['total_timesteps']}; "
              f"saved {rec['model']}; continue with: seat-env train --resume {rec['run_dir']}", file=sys.stderr)
        return exit_code(rec["interrupted"])
    print(f"trained {rec['algo']} for {rec['total_timesteps']} steps in {rec['wall_s']:.0f} s "
          f"({rec['steps_per_s']:.0f} steps/s); model {rec['final_model']}; TensorBoard: "
          f"tensorboard --logdir {rec['run_dir']}")
    last = rec["evaluations"][-1]["rows"] if rec["evaluations"] else []
    for r in last:
        print(f"  {r['load_kg']:g} kg, {r['rms_ms2']:.2f} m/s^2: TFE {r['tfe']:.3f}  s_tx {r['s_tx_mm']:.1f} mm")
    return 0


def run(a: argparse.Namespace) -> int:
    from ..agents.training import train

    a.overrides = list(a.overrides or []) + ([f"env.plant={a.plant}"] if getattr(a, "plant", None) else [])
    if a.resume:
        check_resume_options(a)
        rec = train(None, total_timesteps=a.total_timesteps, progress=not a.no_progress, resume=a.resume)
    elif not a.algo:
        raise InputError("--algo is required (or --resume RUN_DIR)")
    else:
        rec = train(a.algo, a.config, a.overrides, a.total_timesteps, a.n_envs, a.seed, a.logdir, a.name,
                    progress=not a.no_progress, warm_start=a.warm_start)
    return report(rec)

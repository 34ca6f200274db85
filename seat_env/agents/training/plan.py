"""What a training run is before it starts: a fresh run from a config, or a run
folder continued in place (``--resume``); checked before any work."""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

from seat_env.atomic import check_target
from seat_env.errors import InputError

from .config import load_train_config
from .resume import latest_model, read_run_file

#: Where a run goes without --logdir: runs/<name>/.
ROOT_RUNS = Path("runs")


@dataclass
class RunPlan:
    """A training run: its algorithm, resolved config, size and folder, and what it starts from."""

    algo: str
    cfg: dict
    total: int
    n_envs: int
    seed: int
    name: str
    run_dir: Path
    #: an SB3 zip of this code to continue from (weights, optimiser, step count)
    init_model: Path | str | None = None
    #: a policy zip whose network weights start the run
    warm_start: Path | str | None = None
    #: continued in place (--resume): run.json exists already
    resumed: bool = False

    def run_record(self) -> dict:
        """The content of ``run.json``."""
        return {"algo": self.algo, "name": self.name, "total_timesteps": self.total, "n_envs": self.n_envs,
                "seed": self.seed, "config": self.cfg,
                **({"warm_start": str(self.warm_start)} if self.warm_start else {})}


def _check_name(name: str) -> None:
    if not name.strip() or name in (".", "..") or any(c in name for c in "/\\\0"):
        raise InputError(f"--name {name!r} must be a plain folder name (no '/', '\\' or '..')")


def fresh_plan(algo: str, config: str | None = None, overrides: Sequence[str] | None = None,
               total_timesteps: int | None = None, n_envs: int | None = None, seed: int | None = None,
               logdir: str | None = None, name: str | None = None, init_model: str | Path | None = None,
               warm_start: str | Path | None = None) -> RunPlan:
    """A new run of ``algo``; the arguments override the config's values."""
    cfg = load_train_config(algo, config, overrides)
    total = int(total_timesteps if total_timesteps is not None else cfg["total_timesteps"])
    n_envs = int(n_envs if n_envs is not None else cfg.get("n_envs", 8))
    seed = int(seed if seed is not None else cfg.get("seed", 0))
    run_name = name or f"{algo}-s{seed}-{time.strftime('%Y%m%d-%H%M%S')}"
    _check_name(run_name)
    run_dir = Path(logdir) if logdir else ROOT_RUNS / run_name
    return RunPlan(algo, cfg, total, n_envs, seed, run_name, run_dir, init_model=init_model, warm_start=warm_start)


def resumed_plan(run_dir: str | Path, total_timesteps: int | None = None) -> RunPlan:
    """The run of ``run_dir`` as it was started, from its latest model; only the
    total may grow."""
    run_dir = Path(run_dir)
    saved = read_run_file(run_dir)
    total = int(total_timesteps if total_timesteps is not None else saved["total_timesteps"])
    return RunPlan(saved["algo"], saved["config"], total, int(saved["n_envs"]), int(saved["seed"]),
                   str(saved["name"]), run_dir, init_model=latest_model(run_dir), resumed=True)


def check_plan(plan: RunPlan) -> None:
    """Refuse a run that cannot start, before any work: sizes, the folder."""
    if plan.total <= 0 or plan.n_envs <= 0:
        raise InputError("--total-timesteps and --n-envs must be positive")
    check_target(plan.run_dir, "--logdir", folder=True)
    if not plan.resumed and plan.run_dir.exists() and any(plan.run_dir.iterdir()):
        raise InputError(f"{plan.run_dir}: log folder exists and is not empty (choose --name or --logdir, or "
                         f"--resume {plan.run_dir})")

"""``train``: a training run from start to record."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Sequence

from .plan import check_plan, fresh_plan, resumed_plan
from .trainer import trainer_for


def train(algo: str | None, config: str | None = None, overrides: Sequence[str] | None = None,
          total_timesteps: int | None = None, n_envs: int | None = None, seed: int | None = None,
          logdir: str | None = None, name: str | None = None, progress: bool = True,
          callbacks: Sequence[Any] = (), init_model: str | Path | None = None,
          resume: str | Path | None = None, warm_start: str | Path | None = None) -> dict:
    """Train and write ``run_dir``; returns the ``train.json`` record.

    ``callbacks``: further SB3 callbacks (e.g. the sweep's reporting to Ray Tune).
    ``init_model``: an SB3 zip saved by this code (``saving.save_policy``) to continue
    from: its weights, optimiser and timestep count, up to ``total_timesteps``.
    ``warm_start``: a policy zip (e.g. ``seat_env/agents/pretrained/best.zip``) whose
    network weights, read as tensors only, start the new run; its optimiser state and
    step count are not taken. The network of the config must match it.
    ``resume``: a run folder to continue in place (``seat-env train --resume``): its
    config, its latest model (``interrupted.zip`` or a checkpoint), the same
    TensorBoard run and evaluation schedule; ``algo`` and ``config`` are ignored.

    On SIGINT or SIGTERM the model is saved to ``interrupted.zip`` and the
    TensorBoard file closed; the record then has ``interrupted`` (the signal's
    name). Checkpoints come every ``checkpoint_every`` steps and every
    ``checkpoint_every_s`` seconds of wall time."""
    if resume is not None:
        plan = resumed_plan(resume, total_timesteps)
    else:
        plan = fresh_plan(algo, config, overrides, total_timesteps, n_envs, seed, logdir, name,
                          init_model=init_model, warm_start=warm_start)
    check_plan(plan)
    record = trainer_for(plan).train(plan, progress=progress, callbacks=callbacks)
    if not record.get("interrupted"):
        from seat_env.atomic import write_json

        write_json(plan.run_dir / "train.json", record)
    return record

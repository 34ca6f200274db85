"""``seat-env sweep CONFIG.yaml``: start or resume a Ray Tune run of ``seat-env train`` trials.

``DIR`` (``--out``) holds ``sweep.json`` (the checked config), ``front.json`` (the
fronts of every causal family and their envelope on the validation seeds), ``tune/`` (Tune's experiment: one
folder per trial with TensorBoard events, its ``train-N/`` runs and checkpoints)
and, at the end, ``results.csv``, ``results.json``, ``best.zip`` and ``best.md``.
Tune's ``FailureConfig`` retries a trial whose worker died from its last
checkpoint; ``--resume`` restores the experiment (``Tuner.restore``) and runs
only the trials that had not finished.

Which Ray: without ``--address`` a local Ray started for this run, whatever else
runs on the machine; with ``--address`` that cluster (:mod:`.cluster`). The first
line of output says which, and the CPUs it sees.
"""

from __future__ import annotations

import json
import logging
import sys
from pathlib import Path
from typing import Any, Callable

from ..atomic import check_target, write_json
from ..errors import InputError
from .cluster import ClusterInfo, connect

MISSING_RAY = 'seat-env sweep needs Ray Tune: pip install -c constraints.txt "seat-env[sweep]"'
EXPERIMENT = "tune"
DEFAULT_ROOT = Path("runs") / "sweeps"


class _Interruption(logging.Handler):
    """Catches Tune's warning that a run stopped on Ctrl-C with its state saved
    (the returned trials look ended either way)."""

    def __init__(self):
        super().__init__(logging.WARNING)
        self.seen = False

    def emit(self, record):
        self.seen = self.seen or "has been interrupted" in record.getMessage()


def require_ray() -> None:
    try:
        import ray  # noqa: F401
        from ray import tune  # noqa: F401
    except ImportError:
        raise InputError(MISSING_RAY) from None


def search_space(spec: dict, tune) -> dict[str, Any]:
    """Ray Tune's ``param_space`` of a validated sweep ``spec``: the seeds as a grid, and
    each ``space`` entry as the Tune distribution it names."""
    def dist(entry):
        kind, args = next(iter(entry.items()))
        return {"grid": lambda: tune.grid_search(list(args)), "choice": lambda: tune.choice(list(args)),
                "uniform": lambda: tune.uniform(*args), "loguniform": lambda: tune.loguniform(*args),
                "randint": lambda: tune.randint(int(args[0]), int(args[1]))}[kind]()

    seeds = list(range(spec["first_seed"], spec["first_seed"] + spec["trials"]))
    return {"seed": tune.grid_search(seeds), "set": {k: dist(e) for k, e in spec["space"].items()}}


def tune_scheduler(spec: dict):
    """The ASHA scheduler of ``spec["scheduler"]`` (None: every trial runs its budget)."""
    if not spec["scheduler"]:
        return None
    from ray.tune.schedulers import ASHAScheduler

    a = spec["scheduler"]["asha"] or {}
    return ASHAScheduler(time_attr="timesteps", max_t=int(spec["total_timesteps"]),
                         grace_period=int(a.get("grace_steps", spec["eval_every"])),
                         reduction_factor=float(a.get("reduction_factor", 3)))


def _trainable(spec: dict, front: dict, experiment_dir: Path):
    from ray import tune

    from .trainable import run_trial

    return tune.with_resources(tune.with_parameters(run_trial, spec=spec, front=front,
                                                    experiment_dir=str(experiment_dir)),
                               {"cpu": spec["cpus_per_trial"]})


def _check_out(out: Path, spec: dict, resume: bool) -> dict | None:
    """Check ``out`` against ``--resume``; returns the saved validation front on a resume,
    None on a fresh start (nothing is written)."""
    saved = out / "sweep.json"
    if resume:
        if not saved.is_file():
            raise InputError(f"{out}: no sweep to resume (no sweep.json; run without --resume)")
        before = json.loads(saved.read_text())["spec"]
        if before != json.loads(json.dumps(spec)):
            diff = sorted(k for k in set(before) | set(spec) if before.get(k) != spec.get(k))
            raise InputError(f"{out}: --resume with a config that differs from the sweep's ({', '.join(diff)})")
        return json.loads((out / "front.json").read_text())
    if out.exists() and any(out.iterdir()):
        what = "holds a sweep (add --resume to continue it)" if saved.is_file() else "exists and is not empty"
        raise InputError(f"{out}: --out {what}; choose another --out")
    return None


def _start(out: Path, spec: dict, progress: bool) -> dict:
    """Compute the validation front and write ``front.json`` and ``sweep.json``."""
    from .validation import validation_front

    if progress:
        print(f"fronts of every causal family on validation seeds {spec['validation']['seeds']} ...", file=sys.stderr, flush=True)
    front = validation_front(spec["validation"])
    write_json(out / "front.json", front)
    write_json(out / "sweep.json", {"spec": spec})
    return front


def run_sweep(config: str, trials: int | None = None, total_timesteps: int | None = None,
              address: str | None = None, num_cpus: int | None = None, out: str | None = None,
              resume: bool = False, progress: bool = True, command: str = "",
              on_connect: Callable[[ClusterInfo], None] | None = None) -> tuple[dict, bool]:
    """Run (or resume) the sweep on a local Ray (``address`` None) or the cluster at
    ``address`` (:func:`.cluster.connect`; ``on_connect`` gets its :class:`ClusterInfo`
    before any trial runs); returns the ``results.json`` record and whether every
    trial ended (False after an interruption)."""
    require_ray()
    from .spec import check_against_training, load_spec

    spec = load_spec(config, trials, total_timesteps)
    check_against_training(spec)
    if address and num_cpus is not None:
        raise InputError("--num-cpus applies to a local Ray only (a cluster at --address brings its own)")
    if num_cpus is not None and num_cpus < spec["cpus_per_trial"]:
        raise InputError(f"--num-cpus {num_cpus} is fewer than cpus_per_trial {spec['cpus_per_trial']}")
    out_dir = Path(out) if out else DEFAULT_ROOT / spec["name"]
    check_target(out_dir, "--out", folder=True)
    out_dir = out_dir.resolve()
    front = _check_out(out_dir, spec, resume)

    import ray

    info = connect(address, num_cpus)
    try:
        if on_connect is not None:
            on_connect(info)
        if info.local and info.cpus < spec["cpus_per_trial"]:
            raise InputError(f"the local Ray has {info.cpus:g} CPUs, fewer than cpus_per_trial "
                             f"{spec['cpus_per_trial']}")
        if front is None:
            front = _start(out_dir, spec, progress)
        record, ended = _tune(out_dir, spec, front, resume, progress, command)
    finally:
        ray.shutdown()
    return record, ended


def _tune(out_dir: Path, spec: dict, front: dict, resume: bool, progress: bool, command: str) -> tuple[dict, bool]:
    """Fit (or restore and continue) the Tune experiment in ``out_dir`` on the connected Ray;
    write the outputs."""
    from ray import tune
    from ray.tune.search.basic_variant import BasicVariantGenerator

    from ..progress import is_terminal
    from .results import format_summary, rows_from_grid, write_outputs
    from .tune_progress import TimestepsProgress

    path = str(out_dir / EXPERIMENT)
    trainable = _trainable(spec, front, out_dir / EXPERIMENT)
    tables = progress and is_terminal(sys.stdout)  # Tune's status tables; plain progress lines elsewhere
    callbacks = [TimestepsProgress(spec)] if progress and not tables else []
    if resume and tune.Tuner.can_restore(path):
        tuner = tune.Tuner.restore(path, trainable=trainable, resume_unfinished=True, resume_errored=True)
    else:
        tuner = tune.Tuner(
            trainable, param_space=search_space(spec, tune),
            tune_config=tune.TuneConfig(metric=spec["metric"], mode="max", num_samples=spec["samples"],
                                        scheduler=tune_scheduler(spec), reuse_actors=False,
                                        search_alg=BasicVariantGenerator(constant_grid_search=True,
                                                                         random_state=spec["first_seed"])),
            run_config=tune.RunConfig(name=EXPERIMENT, storage_path=str(out_dir), verbose=1 if tables else 0,
                                      callbacks=callbacks,
                                      failure_config=tune.FailureConfig(max_failures=spec["max_failures"]),
                                      checkpoint_config=tune.CheckpointConfig(num_to_keep=2)))
    watch = _Interruption()
    tune_log = logging.getLogger("ray.tune.tune")
    level, propagate = tune_log.level, tune_log.propagate
    tune_log.setLevel(logging.WARNING)
    tune_log.propagate = False
    tune_log.addHandler(watch)
    try:
        grid = tuner.fit()
    finally:
        tune_log.removeHandler(watch)
        tune_log.setLevel(level)
        tune_log.propagate = propagate
    ended = grid.num_terminated + grid.num_errors == len(grid) and not watch.seen
    rows = rows_from_grid(grid, ended=ended, early_stopping=spec["scheduler"] is not None)
    record = write_outputs(out_dir, rows, spec, front, command)
    record["summary_table"] = format_summary(record["summary"], front)
    record["out"] = str(out_dir)
    return record, ended

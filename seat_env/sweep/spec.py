"""A sweep config (``configs/sweep/*.yaml``), checked whole before anything runs.

Keys: ``algo``, ``train_config`` (``configs/train/<name>.yaml`` or a path),
``total_timesteps`` per trial, ``trials`` per setting (one per seed, from
``first_seed``), ``set`` (``--set`` overrides of the training config for every
trial), ``space`` (``--set`` keys that vary: ``grid``, ``choice``, ``uniform``,
``loguniform`` or ``randint`` (high end excluded); a setting is one value of
each), ``samples`` (draws of the space's random entries), ``metric``,
``eval_every``, ``validation``
(plant, seeds, duration_s, loads, rms), ``scheduler`` (``null`` or ``{asha:
{grace_steps, reduction_factor}}``), ``cpus_per_trial``, ``max_failures``.
"""

from __future__ import annotations

import copy
import json
from pathlib import Path
from typing import Any

from ..benchmark.controllers import FRONT_LOADS, FRONT_RMS, FRONT_SEEDS
from ..config import config_path, is_number, is_whole, read_yaml
from ..errors import InputError

#: Metrics a sweep may optimise (all maximised; margins are the envelope's TFE minus the policy's;
#: worst_lower_bound: the lowest 95 % lower bound of a margin over the points).
METRICS = ("worst_margin", "worst_lower_bound", "mean_margin", "worst_margin_vs_guard", "points_below_front")
DISTRIBUTIONS = ("grid", "choice", "uniform", "loguniform", "randint")
VALIDATION_SEEDS = tuple(range(32001, 32009))
DEFAULTS: dict[str, Any] = {
    "train_config": None, "trials": 1, "first_seed": 1, "set": {}, "space": {}, "samples": 1, "metric": "worst_margin",
    "eval_every": 100_000, "scheduler": None, "cpus_per_trial": 1, "max_failures": 2,
    "validation": {"plant": "paper", "seeds": list(VALIDATION_SEEDS), "duration_s": 120.0,
                   "loads": list(FRONT_LOADS), "rms": list(FRONT_RMS)},
}
REQUIRED = ("algo", "total_timesteps")


def _int(spec: dict, key: str, lo: int) -> None:
    v = spec[key]
    if isinstance(v, bool) or not isinstance(v, int) or v < lo:
        raise InputError(f"sweep config: {key} must be an integer >= {lo}, got {v!r}")


def _numbers(v: Any, what: str, positive: bool = True) -> list[float]:
    if not isinstance(v, list) or not v or not all(isinstance(x, (int, float)) and not isinstance(x, bool)
                                                   for x in v):
        raise InputError(f"sweep config: {what} must be a non-empty list of numbers, got {v!r}")
    if positive and min(v) <= 0:
        raise InputError(f"sweep config: {what} must be positive, got {v!r}")
    return [float(x) for x in v]


def check_entry(key: str, entry: Any) -> None:
    """One ``space`` entry: ``{distribution: arguments}``."""
    if not isinstance(entry, dict) or len(entry) != 1 or next(iter(entry)) not in DISTRIBUTIONS:
        raise InputError(f"sweep config: space.{key} must be one of "
                         f"{{{', '.join(DISTRIBUTIONS)}}}: [...], got {entry!r}")
    kind, args = next(iter(entry.items()))
    if not isinstance(args, list) or not args:
        raise InputError(f"sweep config: space.{key}.{kind} needs a non-empty list, got {args!r}")
    if kind in ("uniform", "loguniform", "randint"):
        lo_hi = _numbers(args, f"space.{key}.{kind}", positive=kind == "loguniform")
        if len(lo_hi) != 2 or not lo_hi[0] < lo_hi[1]:
            raise InputError(f"sweep config: space.{key}.{kind} must be [lo, hi] with lo < hi, got {args!r}")


def representative(entry: Any) -> Any:
    """A value the entry can take (to check the key against the training config)."""
    kind, args = next(iter(entry.items()))
    return args[0] if kind in ("grid", "choice") else (int(args[0]) if kind == "randint" else float(args[0]))


def override_strings(values: dict[str, Any]) -> list[str]:
    """``--set`` strings for ``key: value`` pairs (JSON is YAML, so lists and strings survive)."""
    return [f"{k}={json.dumps(v)}" for k, v in values.items()]


def _absolute_paths(space: dict, base: Path) -> dict:
    """YAML file values (plant files, as ``--set`` takes them: relative to the
    working folder) made absolute: trials run in their own folders."""
    def fix(v):
        if isinstance(v, str) and v.endswith((".yaml", ".yml")):
            p = Path(v)
            return str((base / p).resolve() if not p.is_absolute() else p)
        if isinstance(v, list):
            return [fix(x) for x in v]
        if isinstance(v, dict):
            return {k: fix(x) for k, x in v.items()}
        return v
    return {k: fix(v) for k, v in space.items()}


def load_spec(path: str | Path, trials: int | None = None, total_timesteps: int | None = None) -> dict[str, Any]:
    """The checked sweep config at ``path`` (a file or a name in ``configs/sweep``),
    with the command line's ``--trials`` and ``--total-timesteps``."""
    p = config_path("sweep", str(path))
    raw = read_yaml(p)
    if not isinstance(raw, dict):
        raise InputError(f"{p}: a sweep config must be a mapping")
    unknown = sorted(set(raw) - set(DEFAULTS) - set(REQUIRED))
    if unknown:
        raise InputError(f"{p}: unknown key(s) {', '.join(unknown)} (known: "
                         f"{', '.join(sorted(set(DEFAULTS) | set(REQUIRED)))})")
    missing = [k for k in REQUIRED if k not in raw]
    if missing:
        raise InputError(f"{p}: missing key(s) {', '.join(missing)}")
    spec = copy.deepcopy(DEFAULTS)
    val = raw.get("validation") or {}
    if not isinstance(val, dict) or set(val) - set(DEFAULTS["validation"]):
        raise InputError(f"{p}: validation must be a mapping of {', '.join(DEFAULTS['validation'])}")
    spec.update({k: v for k, v in raw.items() if k != "validation"})
    spec["validation"].update(val)
    if trials is not None:
        spec["trials"] = trials
    if total_timesteps is not None:
        spec["total_timesteps"] = total_timesteps
    spec["name"] = p.stem
    check_spec(spec, p)
    here = Path.cwd()
    spec["set"] = _absolute_paths(spec["set"], here)
    spec["space"] = _absolute_paths(spec["space"], here)
    spec["validation"]["plant"] = _absolute_paths({"plant": spec["validation"]["plant"]}, here)["plant"]
    spec["train_config"] = _absolute_paths({"c": spec["train_config"]}, here)["c"]
    return spec


def check_spec(spec: dict[str, Any], where: Path | str) -> None:
    from ..agents.training.algorithms import ALGOS

    if spec["algo"] not in ALGOS:
        raise InputError(f"{where}: algo must be one of {', '.join(ALGOS)}, got {spec['algo']!r}")
    for key, lo in (("total_timesteps", 1), ("trials", 1), ("first_seed", 0), ("samples", 1),
                    ("eval_every", 1), ("cpus_per_trial", 1), ("max_failures", -1)):
        _int(spec, key, lo)
    if spec["metric"] not in METRICS:
        raise InputError(f"{where}: metric must be one of {', '.join(METRICS)}, got {spec['metric']!r}")
    for part in ("set", "space"):
        if not isinstance(spec[part], dict):
            raise InputError(f"{where}: {part} must be a mapping of --set keys")
        if "seed" in spec[part]:
            raise InputError(f"{where}: seeds come from trials and first_seed, not from {part}")
    both = sorted(set(spec["set"]) & set(spec["space"]))
    if both:
        raise InputError(f"{where}: {', '.join(both)} both in set and in space")
    for key, entry in spec["space"].items():
        check_entry(key, entry)
    v = spec["validation"]
    seeds = v["seeds"]
    if not isinstance(seeds, list) or not seeds or not all(isinstance(s, int) and not isinstance(s, bool)
                                                           for s in seeds):
        raise InputError(f"{where}: validation.seeds must be a list of integers, got {seeds!r}")
    if set(seeds) & set(FRONT_SEEDS):
        raise InputError(f"{where}: validation.seeds must not include the benchmark seeds "
                         f"{', '.join(map(str, FRONT_SEEDS))} (they are used for nothing else)")
    if not isinstance(v["duration_s"], (int, float)) or v["duration_s"] <= 4.0:
        raise InputError(f"{where}: validation.duration_s must be a number > 4 s, got {v['duration_s']!r}")
    _numbers(v["loads"], "validation.loads")
    _numbers(v["rms"], "validation.rms")
    if not isinstance(v["plant"], str):
        raise InputError(f"{where}: validation.plant must be a preset name or a YAML path")
    sch = spec["scheduler"]
    if sch is not None:
        if not isinstance(sch, dict) or set(sch) != {"asha"} or not isinstance(sch["asha"] or {}, dict) \
                or set(sch["asha"] or {}) - {"grace_steps", "reduction_factor"}:
            raise InputError(f"{where}: scheduler must be null or {{asha: {{grace_steps: N, reduction_factor: R}}}}")
        asha = sch["asha"] or {}
        grace, factor = asha.get("grace_steps", 1), asha.get("reduction_factor", 2)
        if not is_whole(grace, 1):
            raise InputError(f"{where}: scheduler.asha.grace_steps must be a whole number >= 1, got {grace!r}")
        if not (is_number(factor) and factor > 1):
            raise InputError(f"{where}: scheduler.asha.reduction_factor must be a number > 1, got {factor!r}")


def check_against_training(spec: dict[str, Any]) -> dict:
    """Load the training config with a value of every space entry (refusing what
    ``seat-env train --set`` refuses); returns the base training config."""
    from ..agents.training.config import load_train_config

    rep = {**spec["set"], **{k: representative(e) for k, e in spec["space"].items()}}
    load_train_config(spec["algo"], spec["train_config"], override_strings(rep))
    return load_train_config(spec["algo"], spec["train_config"], override_strings(spec["set"]))

"""Continuing a run in place (``seat-env train --resume RUN_DIR``).

A run folder keeps the resolved config it was started with (``run.json``);
``--resume`` continues from its model of most timesteps (``final.zip``,
``interrupted.zip`` or a checkpoint), reading tensors only.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from seat_env.atomic import write_json
from seat_env.config import is_whole
from seat_env.errors import InputError

from ..policy import read_metadata
from .algorithms import ALGOS

#: The file a run folder keeps its resolved config in, for --resume.
RUN_FILE = "run.json"
#: What ``run.json`` holds.
RUN_KEYS = ("algo", "name", "total_timesteps", "n_envs", "seed", "config")


def write_run_file(run_dir: Path, record: dict[str, Any]) -> None:
    write_json(Path(run_dir) / RUN_FILE, record)


def read_run_file(run_dir: Path) -> dict[str, Any]:
    """The resolved config a run folder was started with (``run.json``)."""
    path = Path(run_dir) / RUN_FILE
    if not Path(run_dir).is_dir():
        raise InputError(f"{run_dir}: --resume needs a run folder written by seat-env train")
    try:
        saved = json.loads(path.read_text())
    except FileNotFoundError:
        raise InputError(f"{run_dir}: no {RUN_FILE}; not a run folder of seat-env train") from None
    except (json.JSONDecodeError, UnicodeDecodeError):
        raise InputError(f"{path}: not valid JSON") from None
    if not isinstance(saved, dict):
        raise InputError(f"{path}: must be a JSON object holding {', '.join(RUN_KEYS)}")
    missing = [k for k in RUN_KEYS if k not in saved]
    if missing:
        raise InputError(f"{path}: lacks {', '.join(missing)}")
    if saved["algo"] not in ALGOS:
        raise InputError(f"{path}: unknown algorithm {saved['algo']!r} (use {', '.join(ALGOS)})")
    for key in ("total_timesteps", "n_envs", "seed"):
        v = saved[key]
        if not is_whole(v, 0 if key == "seed" else 1):
            raise InputError(f"{path}: {key} must be a whole number, got {v!r}")
    if not isinstance(saved["config"], dict) or not isinstance(saved["name"], str):
        raise InputError(f"{path}: 'config' must be an object and 'name' a string")
    return saved


def latest_model(run_dir: Path) -> Path:
    """The model of ``run_dir`` with the most timesteps: ``final.zip``, ``interrupted.zip``
    or a checkpoint."""
    candidates = [Path(run_dir) / "final.zip", Path(run_dir) / "interrupted.zip",
                  *sorted((Path(run_dir) / "checkpoints").glob("step-*.zip"))]
    found = []
    for path in candidates:
        if path.is_file():
            steps = read_metadata(path).get("timesteps")
            if isinstance(steps, int):
                found.append((steps, path))
    if not found:
        raise InputError(f"{run_dir}: nothing to resume from (no interrupted.zip and no checkpoints/step-*.zip)")
    return max(found)[1]


def resume_state(model, path: str | Path) -> None:
    """Continue ``model`` (built from the run's own config) from the checkpoint
    ``path``: its network and optimiser state through SB3's ``set_parameters``
    (tensors only, torch ``weights_only``) and its step count from
    ``seat_env.json``. Nothing of the zip is unpickled."""
    meta = read_metadata(path)
    steps = meta.get("timesteps")
    if not isinstance(steps, int) or steps < 0:
        raise InputError(f"{path}: seat_env.json has no step count; cannot resume from it")
    try:
        model.set_parameters(str(path), exact_match=True, device="cpu")
    except Exception as exc:  # weights_only refuses anything but tensors; a wrong network does not fit
        msg = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise InputError(f"{path}: cannot resume from it ({msg[:160]})") from None
    model.num_timesteps = steps

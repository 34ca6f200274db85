"""Replay of measured runs: the model driven open loop by a run's base
acceleration and recorded command."""

from __future__ import annotations

import numpy as np

from ..params import PlantParams
from ..plant import kernel as K
from ..runs import MeasuredRun
from .rollout import pack_plant, run_from_record
from .step import INTERNAL_HZ, substeps


def replay_arrays(params: PlantParams, load_kg: float, a_base: np.ndarray, u: np.ndarray, fs: float,
                  internal_hz: float = INTERNAL_HZ) -> np.ndarray:
    """Open-loop trajectory (N x TRAJECTORY.size) of the model driven by ``a_base`` and ``u``."""
    P = pack_plant(params, load_kg)
    S = K.new_state(P, 1.0 / fs)
    rec = np.empty((a_base.size, K.TRAJECTORY.size))
    K.integrate(S, P, np.ascontiguousarray(a_base, dtype=float), np.ascontiguousarray(u, dtype=float),
                1.0 / fs, substeps(fs, internal_hz), rec)
    return rec


def replay(params: PlantParams, run: MeasuredRun, internal_hz: float = INTERNAL_HZ) -> MeasuredRun:
    """The model's run for a measured one: its ``a_base`` and its recorded ``u``
    drive the model open loop from rest; same name, same sidecar (noted)."""
    rec = replay_arrays(params, run.load_kg, run.a_base, run.u, run.fs, internal_hz)
    meta = dict(run.meta)
    meta["notes"] = (f"seat-env replay of {run.name} through the model; " + str(run.meta.get("notes", ""))).strip()
    return run_from_record(run.name, run.a_base, rec, run.u, run.fs, meta, t=run.t.copy())

"""A policy's margins against the classical front on the validation seeds.

The front is that of ``seat-env benchmark controllers`` (the same controllers,
criteria and excitations), computed once per sweep on the validation seeds; a
policy is scored on it by :mod:`seat_env.benchmark.policy_score` (re-exported
here).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..benchmark.controllers import WIN_MARGIN, run_controller_benchmark
from ..benchmark.policy_score import CLASSICAL, GUARDS, policy_criteria, score


def validation_front(validation: dict[str, Any]) -> dict[str, Any]:
    """The classical and guard controllers at every validation point (no policy)."""
    return run_controller_benchmark(policy=None, plant=validation["plant"], seeds=list(validation["seeds"]),
                                    duration_s=float(validation["duration_s"]), loads=validation["loads"],
                                    rms_values=validation["rms"], progress=False)


def tag(load_kg: float, rms_ms2: float) -> str:
    return f"{load_kg:g}kg_{rms_ms2:g}"


def tune_metrics(scored: dict[str, Any]) -> dict[str, float]:
    """The flat metrics a trial reports to Tune at each evaluation."""
    s = scored["summary"]
    out: dict[str, float] = {"worst_margin": float(s["worst_margin"]),
                             "mean_margin": float(np.mean([p["policy"]["margin"] for p in scored["points"]])),
                             "worst_margin_vs_guard": float(s["worst_margin_vs_guard"]),
                             "points_below_front": int(s["points_below_front"])}
    for p in scored["points"]:
        t, q = tag(p["load_kg"], p["rms_ms2"]), p["policy"]
        out[f"tfe_{t}"] = q["tfe"]
        out[f"s_tx_mm_{t}"] = q["s_tx_mm"]
        out[f"margin_{t}"] = q["margin"]
    return out


__all__ = ["WIN_MARGIN", "validation_front", "policy_criteria", "score", "tune_metrics", "tag"]

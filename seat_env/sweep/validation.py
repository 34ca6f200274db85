"""A policy's margins against the fronts on the validation seeds, with 95 % intervals.

The fronts are those of ``seat-env benchmark controllers`` (the same families,
criteria, excitations and statistics: :func:`seat_env.benchmark.front.policy_stats`),
computed once per sweep on the validation seeds; a policy is scored on them by
:mod:`seat_env.benchmark.policy_score` (re-exported here).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..benchmark.front import run_front_benchmark
from ..benchmark.policy_score import SCORED_FRONTS, policy_criteria, score


def validation_front(validation: dict[str, Any]) -> dict[str, Any]:
    """Every causal family at every validation point (no policy, no limit)."""
    return run_front_benchmark(policy=None, plant=validation["plant"], seeds=list(validation["seeds"]),
                               duration_s=float(validation["duration_s"]), loads=validation["loads"],
                               rms_values=validation["rms"], progress=False, limit="off")


def tag(load_kg: float, rms_ms2: float) -> str:
    return f"{load_kg:g}kg_{rms_ms2:g}"


def tune_metrics(scored: dict[str, Any]) -> dict[str, float]:
    """The flat metrics a trial reports to Tune at each evaluation: margins over the
    envelope (value and 95 % interval) and over the guard front."""
    s = scored["summary"]
    env = [p["policy"]["margins"]["envelope"] for p in scored["points"]]
    low = s["envelope"]["worst_lower_bound"]
    out: dict[str, float] = {"worst_margin": float(s["envelope"]["worst_margin"]),
                             "worst_lower_bound": float("nan") if low is None else float(low),
                             "mean_margin": float(np.mean([e["value"] for e in env])),
                             "worst_margin_vs_guard": float(s["guard"]["worst_margin"]),
                             "points_below_front": int(s["envelope"]["points_below"]),
                             "points_above_front": int(s["envelope"]["points_above"]),
                             "meets_bar": bool(s["meets_bar"])}
    for p in scored["points"]:
        t, q = tag(p["load_kg"], p["rms_ms2"]), p["policy"]
        e = q["margins"]["envelope"]
        out[f"tfe_{t}"] = q["tfe"]
        out[f"s_tx_mm_{t}"] = q["s_tx_mm"]
        out[f"margin_{t}"] = e["value"]
        out[f"margin_lo_{t}"] = float("nan") if e["ci"][0] is None else e["ci"][0]
        out[f"margin_hi_{t}"] = float("nan") if e["ci"][1] is None else e["ci"][1]
    return out


__all__ = ["SCORED_FRONTS", "validation_front", "policy_criteria", "score", "tune_metrics", "tag"]

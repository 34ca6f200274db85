"""A policy's margins against the classical front on the validation seeds.

The front is that of ``seat-env benchmark controllers`` (the same controllers,
criteria and excitations), computed once per sweep on the validation seeds; the
policy runs every load x intensity x seed in one native vector env. TFE comes
from the kernel's Wd statistics after the 2 s skip and s_tx from the running
stroke: the benchmark's numbers, from its recorded single-env path, to within
a sample of the skip boundary (tested).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..benchmark.controllers import WIN_MARGIN, front_or_edge, run_controller_benchmark, summarise

CLASSICAL = ("constant", "skyhook")
GUARDS = ("guard", "guard+skyhook")


def validation_front(validation: dict[str, Any]) -> dict[str, Any]:
    """The classical and guard controllers at every validation point (no policy)."""
    return run_controller_benchmark(policy=None, plant=validation["plant"], seeds=list(validation["seeds"]),
                                    duration_s=float(validation["duration_s"]), loads=validation["loads"],
                                    rms_values=validation["rms"], progress=False)


def tag(load_kg: float, rms_ms2: float) -> str:
    return f"{load_kg:g}kg_{rms_ms2:g}"


def policy_criteria(agent, front: dict[str, Any]) -> list[dict[str, float]]:
    """TFE and s_tx of ``agent`` (a :class:`agents.policy.PolicyAgent`) at each
    front point, mean over the front's seeds, deterministic actions
    (:func:`seat_env.evaluation.evaluate_batch`)."""
    from ..env_settings import EnvSettings
    from ..evaluation import EvalEpisode, evaluate_batch
    from ..params import load_params

    seeds = list(front["seeds"])
    points = [(p["load_kg"], p["rms_ms2"]) for p in front["points"]]
    conds = [(m, r, j) for m, r in points for j in range(len(seeds))]
    settings = EnvSettings(plant=load_params(front["plant"]), episode_s=float(front["duration_s"]))
    exc = {r: settings.noise([r] * len(seeds), seeds) for r in sorted({r for _, r in points})}
    agent.reset()

    def policy(obs: np.ndarray) -> np.ndarray:
        u, _ = agent.predict(obs, deterministic=True)
        return np.asarray(u, dtype=np.float32).reshape(len(conds), 1)

    st = evaluate_batch(policy, [EvalEpisode(m, a_base=exc[r][j]) for m, r, j in conds], settings,
                        seeds=[seeds[j] for _, _, j in conds])
    out = []
    for m, r in points:
        rows = [i for i, c in enumerate(conds) if c[:2] == (m, r)]
        out.append({"load_kg": m, "rms_ms2": r, "tfe": float(st.tfe[rows].mean()),
                    "s_tx_mm": float(st.s_tx_mm[rows].mean())})
    return out


def score(agent, front: dict[str, Any]) -> dict[str, Any]:
    """Per-point rows (TFE, s_tx, front TFE, margin, guard margin) and the summary
    of ``seat-env benchmark controllers`` for ``agent`` on ``front``."""
    points = []
    for crit, p in zip(policy_criteria(agent, front), front["points"]):
        f, f_edge = front_or_edge(p["classical"], crit["s_tx_mm"], CLASSICAL)
        g, g_edge = front_or_edge(p["classical"], crit["s_tx_mm"], GUARDS)
        points.append({"load_kg": p["load_kg"], "rms_ms2": p["rms_ms2"],
                       "policy": {**crit, "front_tfe": f, "margin": f - crit["tfe"], "front_extrapolated": f_edge,
                                  "guard_front_tfe": g, "margin_vs_guard": g - crit["tfe"],
                                  "guard_front_extrapolated": g_edge}})
    return {"points": points, "summary": summarise(points)}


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

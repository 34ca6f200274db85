"""A policy's margins against the fronts on the validation seeds, with 95 % intervals.

The fronts are those of ``seat-env benchmark controllers`` (the same families,
criteria, excitations and statistics: :func:`seat_env.benchmark.front.policy_stats`),
computed once per sweep on the validation seeds; the policy runs every load x
intensity x seed in one native vector env. TFE comes from the kernel's Wd
statistics after the 2 s skip and s_tx from the running stroke: the benchmark's
numbers, from its recorded single-env path, to within a sample of the skip
boundary (tested).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..benchmark.front import policy_stats, run_front_benchmark, summarise


#: The fronts a trial is scored against at each evaluation (the others cost time a sweep
#: spends training; ``benchmark controllers`` reports them all).
SCORED_FRONTS = ("envelope", "classical", "guard", "mpc")


def validation_front(validation: dict[str, Any]) -> dict[str, Any]:
    """Every causal family at every validation point (no policy, no limit)."""
    return run_front_benchmark(policy=None, plant=validation["plant"], seeds=list(validation["seeds"]),
                               duration_s=float(validation["duration_s"]), loads=validation["loads"],
                               rms_values=validation["rms"], progress=False, limit="off")


def tag(load_kg: float, rms_ms2: float) -> str:
    return f"{load_kg:g}kg_{rms_ms2:g}"


def policy_criteria(agent, front: dict[str, Any]) -> list[dict[str, float]]:
    """TFE and s_tx of ``agent`` (a :class:`agents.policy.PolicyAgent`) at each
    front point, per seed and their means, deterministic actions
    (:func:`seat_env.evaluation.evaluate_batch`)."""
    from ..env_settings import EnvSettings
    from ..evaluation import EvalEpisode, evaluate_batch
    from ..presets import load_params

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
                    "s_tx_mm": float(st.s_tx_mm[rows].mean()), "tfe_seeds": st.tfe[rows].tolist(),
                    "s_tx_mm_seeds": np.asarray(st.s_tx_mm)[rows].tolist()})
    return out


def score(agent, front: dict[str, Any]) -> dict[str, Any]:
    """Per-point rows (the policy's point and its margins with intervals over every
    front) and the summary of ``seat-env benchmark controllers`` for ``agent`` on ``front``."""
    points = []
    for crit, p in zip(policy_criteria(agent, front), front["points"]):
        points.append({"load_kg": p["load_kg"], "rms_ms2": p["rms_ms2"],
                       "policy": policy_stats(p, crit["tfe_seeds"], crit["s_tx_mm_seeds"], SCORED_FRONTS)})
    return {"points": points, "summary": summarise(points)}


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


__all__ = ["validation_front", "policy_criteria", "score", "tune_metrics", "tag"]

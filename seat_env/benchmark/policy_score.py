"""A policy's TFE and stroke at every point of a precomputed front, and its
margins there (the criteria of ``seat-env benchmark controllers``): what the
sweeps and ``benchmark training`` score a policy by on the validation seeds.

The policy runs every load x intensity x seed in one native vector env. TFE
comes from the kernel's Wd statistics after the 2 s skip and s_tx from the
running stroke: the benchmark's numbers, from its recorded single-env path, to
within a sample of the skip boundary (tested).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .controllers import front_or_edge, summarise

CLASSICAL = ("constant", "skyhook")
GUARDS = ("guard", "guard+skyhook")


def policy_criteria(agent, front: dict[str, Any]) -> list[dict[str, float]]:
    """TFE and s_tx of ``agent`` (a :class:`agents.policy.PolicyAgent`) at each
    front point, mean over the front's seeds, deterministic actions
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

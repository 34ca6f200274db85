"""A policy's TFE and stroke at every point of a precomputed front and its margins
there, with 95 % intervals over the seeds (the statistics of ``seat-env benchmark
controllers``, :func:`seat_env.benchmark.front.policy_stats`): what the sweeps and
``benchmark training`` score a policy by on the validation seeds.

The policy runs every load x intensity x seed in one native vector env. TFE
comes from the kernel's Wd statistics after the 2 s skip and s_tx from the
running stroke: the samples of the benchmark's numbers, from its recorded
single-env path (tested).
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from .front import policy_stats, summarise

#: The fronts a policy is scored against by default (the others cost time a sweep
#: spends training; ``benchmark controllers`` reports them all).
SCORED_FRONTS = ("envelope", "classical", "guard", "mpc")
#: The training bar on the classical front (issue 3's): more than WIN_MARGIN below it at
#: all but one point and nowhere more than WORST_MARGIN above it.
WIN_MARGIN = 0.005
WORST_MARGIN = -0.01


def policy_criteria(agent, front: dict[str, Any]) -> list[dict[str, Any]]:
    """TFE and s_tx of ``agent`` (a :class:`seat_env.agents.policy.PolicyAgent`) at each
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


def score(agent, front: dict[str, Any], fronts: Sequence[str] = SCORED_FRONTS) -> dict[str, Any]:
    """Per-point rows (the policy's point and its margins with intervals over each of
    ``fronts`` the front's families make) and the summary of ``seat-env benchmark
    controllers`` for ``agent`` on ``front``."""
    points = []
    for crit, p in zip(policy_criteria(agent, front), front["points"]):
        points.append({"load_kg": p["load_kg"], "rms_ms2": p["rms_ms2"],
                       "policy": policy_stats(p, crit["tfe_seeds"], crit["s_tx_mm_seeds"], fronts)})
    return {"points": points, "summary": summarise(points, "envelope" if "envelope" in fronts else fronts[0])}


def classical_bar(scored: dict[str, Any]) -> dict[str, Any]:
    """The training bar on the classical front of a :func:`score` result: the margins,
    the worst one, the points more than :data:`WIN_MARGIN` below the front, and whether
    the bar is met (all but one point, none worse than :data:`WORST_MARGIN`)."""
    margins = [float(p["policy"]["margins"]["classical"]["value"]) for p in scored["points"]]
    below = sum(m > WIN_MARGIN for m in margins)
    return {"margins": margins, "worst_margin": min(margins), "points_below_front": below,
            "beats_front": below >= len(margins) - 1 and min(margins) >= WORST_MARGIN}

"""The TFE-stroke fronts of every causal family, the strongest causal front (their
envelope), the clairvoyant limit, and a policy's margins over them with 95 %
confidence intervals (``seat-env benchmark controllers``).

At each load x intensity every swept controller (:mod:`seat_env.benchmark.families`)
runs on the same excitations, one per seed, in the batched kernel
(:func:`seat_env.simulate.tally_criteria`); the policy runs them in the env. The statistics
(:mod:`seat_env.benchmark.intervals`) are paired over seeds: a margin is the front
at the candidate's mean stroke minus its mean TFE, its interval a bootstrap over
seeds. A policy **meets the bar** when it is below the envelope with 95 %
confidence (the interval's lower bound > 0) at all points but one and above it
with 95 % confidence (upper bound < 0) at none.
"""

from __future__ import annotations

import time
from typing import Any, Sequence

import numpy as np

from ..memory import check_memory
from ..presets import load_params
from ..progress import Progress
from ..simulate import Setup, tally_criteria
from . import clairvoyant
from .excitations import benchmark_excitations
from .families import CLASSICAL, FAMILIES, FRONTS, GUARDS, causal_sweep
from .intervals import SeedData, best_margin_stat, best_setting, estimate, finite, gap_share_stat, margin_stat

FRONT_LOADS = (55.0, 90.0)
FRONT_RMS = (1.02, 1.36, 1.91)
#: Benchmark seeds, used for nothing else (training draws its own; validation uses 32001-).
FRONT_SEEDS = tuple(range(31001, 31009))
FRONT_DURATION_S = 120.0
LIMIT_GROUP = "limit"
#: What a result says about the limit it used.
LIMIT_META = ("key", "method", "fractions", "maxiter", "cpu_s", "wall_s")


def sweep_point(sim, load: float, exc: np.ndarray, entries, setup: Setup) -> list[dict[str, Any]]:
    """Every entry on every excitation row: per controller its per-seed TFE and stroke and their means."""
    n = exc.shape[0]
    laws = [e.law for e in entries for _ in range(n)]
    order = np.random.default_rng(0).permutation(len(laws))      # mix the costly laws over the threads
    res = tally_criteria(sim, [load] * len(laws), exc, [int(b) % n for b in order], [laws[b] for b in order], setup)
    tfe = np.empty(len(laws))
    stx = np.empty(len(laws))
    tfe[order], stx[order] = res["tfe"], res["s_tx_mm"]
    out = []
    for k, e in enumerate(entries):
        t, s = tfe[k * n:(k + 1) * n], stx[k * n:(k + 1) * n]
        out.append({"family": e.family, "label": e.label, "setting": e.setting, "tfe": float(t.mean()),
                    "s_tx_mm": float(s.mean()), "tfe_seeds": t.tolist(), "s_tx_mm_seeds": s.tolist()})
    return out


def seed_data(point: dict[str, Any], policy: tuple[Sequence[float], Sequence[float]] | None = None) -> SeedData:
    """The point's per-seed results grouped by family (and the limit, the policy)."""
    groups = {}
    for fam in FAMILIES:
        cs = [c for c in point["controllers"] if c["family"] == fam]
        if cs:
            groups[fam] = (np.array([c["tfe_seeds"] for c in cs]), np.array([c["s_tx_mm_seeds"] for c in cs]))
    if point.get("limit"):
        groups[LIMIT_GROUP] = (np.array(point["limit"]["tfe_seeds"]), np.array(point["limit"]["s_tx_mm_seeds"]))
    if policy is not None:
        groups["policy"] = (np.array([policy[0]]), np.array([policy[1]]))
    return SeedData(groups)


def _index(point: dict[str, Any], family: str, k: int) -> int:
    """Index in ``point["controllers"]`` of the ``k``-th setting of ``family``."""
    return [j for j, c in enumerate(point["controllers"]) if c["family"] == family][k]


def _present(data: SeedData, names) -> tuple[str, ...]:
    return tuple(n for n in names if n in data.groups)


def family_stats(point: dict[str, Any]) -> dict[str, Any]:
    """Per family: its best setting's margin over the classical front, the guard
    front and (for the limit's share) the share of the gap closed, with intervals."""
    data = seed_data(point)
    out = {}
    for fam in FAMILIES:
        if fam not in data.groups:
            continue
        row = {}
        for key, ref in (("margin_vs_classical", CLASSICAL), ("margin_vs_guard", GUARDS)):
            ref = _present(data, ref)
            if not ref:     # a benchmark of some families only (training's classical front)
                continue
            best, extrapolated = best_setting(data, fam, ref)
            row[key] = {**estimate(best_margin_stat(data, fam, ref), data.n),
                        "best": point["controllers"][_index(point, fam, best)]["label"], "extrapolated": extrapolated}
        if LIMIT_GROUP in data.groups:
            row["gap_share"] = estimate(gap_share_stat(data, fam, _present(data, CLASSICAL), LIMIT_GROUP, None), data.n)
        out[fam] = row
    return out


def policy_stats(point: dict[str, Any], tfe_seeds: Sequence[float], s_tx_seeds: Sequence[float],
                 fronts: Sequence[str] = tuple(FRONTS)) -> dict[str, Any]:
    """The policy's point and its margin over each of ``fronts`` (default: every front of
    :data:`FRONTS`), its share of the classical-to-limit gap (``gap_share``) and of the
    envelope-to-limit gap (``gap_share_envelope``), each with an interval."""
    data = seed_data(point, (tfe_seeds, s_tx_seeds))
    s = np.mean(s_tx_seeds)
    margins = {}
    for name in fronts:
        fams = FRONTS[name]
        names = _present(data, fams)
        if not names:
            continue
        est = estimate(margin_stat(data, "policy", names), data.n)
        f, extrap = data.front(names, np.arange(data.n)[None, :], np.array([s]))
        margins[name] = {**est, "front_tfe": float(f[0]), "extrapolated": bool(extrap[0])}
    out = {"tfe": float(np.mean(tfe_seeds)), "s_tx_mm": float(s), "tfe_seeds": list(map(float, tfe_seeds)),
           "s_tx_mm_seeds": list(map(float, s_tx_seeds)), "margins": margins}
    if LIMIT_GROUP in data.groups:
        out["gap_share"] = estimate(gap_share_stat(data, "policy", _present(data, CLASSICAL), LIMIT_GROUP), data.n)
        out["gap_share_envelope"] = estimate(gap_share_stat(data, "policy", _present(data, FAMILIES), LIMIT_GROUP),
                                             data.n)
    return out


def below(est: dict) -> bool:
    """Below the front with 95 % confidence: the interval's lower bound is > 0."""
    return finite(est["ci"][0]) and est["ci"][0] > 0.0


def above(est: dict) -> bool:
    """Above the front with 95 % confidence: the interval's upper bound is < 0."""
    return finite(est["ci"][1]) and est["ci"][1] < 0.0


def summarise(points: list[dict], front: str = "envelope") -> dict[str, Any]:
    """The bar on ``front``: below it with confidence at >= all but one point, above it
    with confidence at none; also the same counts for the other fronts."""
    out: dict[str, Any] = {"front": front, "points": len(points)}
    for name in FRONTS:
        ests = [p["policy"]["margins"][name] for p in points if name in p["policy"]["margins"]]
        if len(ests) != len(points):
            continue
        lows = [e["ci"][0] for e in ests]
        out[name] = {"points_below": sum(below(e) for e in ests), "points_above": sum(above(e) for e in ests),
                     "worst_margin": min(e["value"] for e in ests),
                     "worst_lower_bound": min(lows) if all(finite(x) for x in lows) else None}
    bar = out[front]
    out["meets_bar"] = bar["points_below"] >= len(points) - 1 and bar["points_above"] == 0
    return out


def _limit_for(params, plant: str, loads, rms_values, seeds, duration_s, setup, exc, mode: str, progress):
    """The cached limit (``mode`` "cached"), computed and cached ("compute") or none ("off")."""
    if mode == "off":
        return None
    try:
        key = clairvoyant.limit_key(params, loads, rms_values, seeds, duration_s, setup)
        clairvoyant.adjoint.check_rigid(params)
    except Exception:                                            # a plant the limit does not cover
        return None
    rec = clairvoyant.load_limit(key)
    if rec is None and mode == "compute":
        rec = clairvoyant.compute_limit(params, plant, loads, rms_values, seeds, duration_s, exc, setup,
                                        progress=progress)
    return rec


def run_front_benchmark(policy: str | None = None, plant: str = "paper", seeds: Sequence[int] | None = None,
                        duration_s: float | None = None, plot: str | None = None,
                        loads: Sequence[float] = FRONT_LOADS, rms_values: Sequence[float] = FRONT_RMS,
                        progress: bool = True, truth=None, agent=None, limit: str = "cached",
                        families: Sequence[str] = FAMILIES) -> dict[str, Any]:
    """Every family's controllers at every load x intensity, the limit, and the
    policy's margins. ``plant`` is the model preset the controllers read; ``truth``
    (PlantParams, default: the preset) the plant they run on. ``agent``: an already
    loaded policy instead of ``policy``. ``limit``: ``cached`` (use the cache, the
    nominal one ships), ``compute`` (compute what the cache lacks; long), ``off``."""
    from ..agents.registry import load_agent

    t0, c0 = time.time(), time.process_time()
    seeds = list(seeds or FRONT_SEEDS)
    duration_s = float(duration_s or FRONT_DURATION_S)
    params = load_params(plant)
    sim = params if truth is None else truth
    check_memory(len(rms_values) * len(seeds) * (duration_s * 1000.0 + 1) * 8.0 * 3,
                 f"benchmark: {len(seeds)} seeds x {len(rms_values)} intensities x {duration_s:g} s",
                 "shorten --duration or give fewer --seeds")
    if agent is None and policy:
        agent = load_agent(policy, params)
    env_kwargs = {"plant": sim, "episode_s": duration_s}
    exc, control_hz = benchmark_excitations(env_kwargs, rms_values, seeds)
    setup = Setup(fs=1000.0, control_hz=control_hz)
    bar = Progress(len(loads) * len(rms_values), "benchmark controllers", "point", enabled=progress)
    lim = _limit_for(sim, plant, loads, rms_values, seeds, duration_s, setup, exc, limit, bar.note) \
        if truth is None else None
    entries = causal_sweep(params, control_hz, families=families)
    points = [front_point(sim, load, r, exc[float(r)], entries, setup, lim, agent, env_kwargs, seeds, bar)
              for load in loads for r in rms_values]
    bar.close()
    result: dict[str, Any] = {"plant": plant, "seeds": seeds, "duration_s": duration_s, "control_hz": control_hz,
                              "confidence": 0.95, "families": list(families),
                              "fronts": {k: list(v) for k, v in FRONTS.items()},
                              "limit": None if lim is None else {k: lim[k] for k in LIMIT_META},
                              "points": points, "policy": policy}
    if agent is not None:
        result["summary"] = summarise(points)
    result["timing"] = {"wall_s": round(time.time() - t0, 1), "cpu_s": round(time.process_time() - c0, 1)}
    if plot:
        from .front_plot import plot_front

        plot_front(result, plot)
    return result


def front_point(sim, load: float, rms: float, exc: np.ndarray, entries, setup: Setup, lim: dict | None, agent,
                env_kwargs: dict, seeds: Sequence[int], bar: Progress) -> dict[str, Any]:
    """One load x intensity: every entry's per-seed results, the limit's, each
    family's statistics and (with an ``agent``) the policy's margins."""
    from ..agents.evaluate import run_episode

    point: dict[str, Any] = {"load_kg": float(load), "rms_ms2": float(rms),
                             "controllers": sweep_point(sim, load, exc, entries, setup)}
    point["limit"] = _limit_rows(lim, load, rms)
    point["families"] = family_stats(point)
    if agent is not None:
        t, s = policy_seeds(agent, env_kwargs, exc, load, seeds, run_episode)
        point["policy"] = policy_stats(point, t, s)
    bar.note(f"{load:g} kg, {rms:.2f} m/s^2 done")
    bar.update()
    return point


def restate(result: dict[str, Any], limit_record: dict | None = None) -> dict[str, Any]:
    """``result`` with every statistic recomputed from its per-seed data (and the limit
    of ``limit_record``, when given): what a run of the benchmark with that limit cached
    gives, without running the controllers again."""
    out = {**result, "points": []}
    if limit_record is not None:
        out["limit"] = {k: limit_record[k] for k in LIMIT_META}
    for p in result["points"]:
        q = {k: v for k, v in p.items() if k not in ("families", "policy")}
        if limit_record is not None:
            q["limit"] = _limit_rows(limit_record, p["load_kg"], p["rms_ms2"])
        q["families"] = family_stats(q)
        if "policy" in p:
            q["policy"] = policy_stats(q, p["policy"]["tfe_seeds"], p["policy"]["s_tx_mm_seeds"])
        out["points"].append(q)
    if "summary" in result:
        out["summary"] = summarise(out["points"])
    return out


def _limit_rows(lim: dict | None, load: float, rms: float) -> dict | None:
    if lim is None:
        return None
    p = next((q for q in lim["points"] if q["load_kg"] == float(load) and q["rms_ms2"] == float(rms)), None)
    if p is None:
        return None
    return {"settings": p["settings"], "tfe": [float(np.mean(t)) for t in p["tfe"]],
            "s_tx_mm": [float(np.mean(s)) for s in p["s_tx_mm"]], "tfe_seeds": p["tfe"], "s_tx_mm_seeds": p["s_tx_mm"]}


def policy_seeds(agent, env_kwargs: dict, exc: np.ndarray, load: float, seeds, run_episode):
    """The agent's TFE and stroke on each seed's excitation, in the env."""
    from ..env import SeatSuspensionEnv

    env = SeatSuspensionEnv(record=True, load_kg=load, **env_kwargs)
    res = [run_episode(env, agent, s, {"a_base": exc[j], "load_kg": load}) for j, s in enumerate(seeds)]
    return [float(x["tfe"]) for x in res], [float(x["s_tx_mm"]) for x in res]

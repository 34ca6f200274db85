"""``seat-env benchmark controllers``: the TFE-versus-stroke trade-off.

With the paper's damper the seat is heavily damped at 0 V: more damping lowers
the stroke and raises the weighted acceleration, so no controller wins on TFE
alone. At each load x intensity the *classical front* is, for every stroke s,
the lowest TFE of the constant-voltage (0 .. u_max) and sky-hook (any gain)
controllers that use no more stroke than s. A controller beats the front at a
point when its TFE lies below the front at its own stroke. The stroke guard
(:func:`seat_env.control.guard_u`) is swept too and shown as its own front.

All controllers run at the env's control rate through the same kernel, with the
same excitations (seeds never used in training: training draws its excitation
seeds from its own seeded generator, and these are fixed here).
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from ..excitation import white_noise_batch
from ..memory import BATCH_BYTES_PER_SAMPLE, check_memory
from ..presets import load_params
from ..progress import Progress
from ..simulate import Controller, Setup, rollout_criteria

FRONT_LOADS = (55.0, 90.0)
FRONT_RMS = (1.02, 1.36, 1.91)
FRONT_SEEDS = (31001, 31002)
FRONT_DURATION_S = 120.0
#: Beating the front means a TFE below it by more than this (issue 3's bar).
WIN_MARGIN = 0.005


def classical_sweep(params) -> list[tuple[str, float, Controller]]:
    """The swept controllers, every setting (voltage range, gain) taken from the
    model preset ``params``: simulated on another plant, they still read the model."""
    lo, hi, g0 = params.u_min, params.u_max, params.g_sky
    lim = dict(u_min=lo, u_max=hi)
    sweep = [("constant", float(u), Controller("constant", u=float(u), **lim)) for u in np.linspace(lo, hi, 41)]
    sweep += [("skyhook", float(g), Controller("skyhook", g_sky=float(g), **lim))
              for g in np.geomspace(5.0, 5000.0, 25)]
    for x in np.linspace(0.002, 0.014, 13):
        sweep.append(("guard", float(x), Controller("guard", x_guard=float(x), g_sky=g0, **lim)))
        sweep.append(("guard+skyhook", float(x), Controller("guard", x_guard=float(x), guard_on_skyhook=True,
                                                            g_sky=g0, **lim)))
    return sweep


def front_at(points: list[dict], s_tx: float, kinds: Sequence[str]) -> float | None:
    """Lowest TFE among ``points`` of ``kinds`` with stroke <= ``s_tx`` (None if none)."""
    ok = [p["tfe"] for p in points if p["kind"] in kinds and p["s_tx_mm"] <= s_tx]
    return min(ok) if ok else None


def front_or_edge(points: list[dict], s_tx: float, kinds: Sequence[str]) -> tuple[float, bool]:
    """:func:`front_at`, or -- for a stroke below every controller's -- the TFE of the
    controller with the least stroke (a conservative edge: the front can only rise
    towards less stroke). Returns ``(tfe, extrapolated)``."""
    f = front_at(points, s_tx, kinds)
    if f is not None:
        return f, False
    edge = min((p for p in points if p["kind"] in kinds), key=lambda p: p["s_tx_mm"])
    return edge["tfe"], True


def check_front_memory(params, seeds: Sequence[int], duration_s: float, rms_values: Sequence[float],
                       extra_rows: int = 0, what: str = "benchmark") -> None:
    """Refuse, before allocating, a front whose batched runs (every swept controller
    and the policy's excitations, per seed, plus ``extra_rows``) pass the memory budget."""
    rows = len(classical_sweep(params)) * len(seeds) + len(rms_values) * len(seeds) + extra_rows
    check_memory(rows * (duration_s * 1000.0 + 1) * BATCH_BYTES_PER_SAMPLE,
                 f"{what}: {len(seeds)} seeds x {duration_s:g} s ({rows} runs batched per point)",
                 "shorten --duration or give fewer --seeds")


def episode_excitations(env_kwargs: dict, rms_values, seeds) -> tuple[dict, float]:
    from ..env import SeatSuspensionEnv

    env = SeatSuspensionEnv(**env_kwargs)
    n = env.n_samples
    out = {}
    for r in rms_values:
        out[r] = white_noise_batch([r] * len(seeds), n / env.sample_hz, env.sample_hz, list(seeds),
                                   band_hz=env.band_hz)
    return out, env.control_hz


def policy_point(agent, env_kwargs: dict, excitations, load: float, seeds, classical: list[dict],
                 run_episode) -> dict[str, Any]:
    """The agent's TFE and stroke at one point (mean over the seeds' excitations) and its
    margins over the classical and the guard fronts there."""
    from ..env import SeatSuspensionEnv

    env = SeatSuspensionEnv(record=True, load_kg=load, **env_kwargs)
    res = [run_episode(env, agent, s, {"a_base": excitations[j], "load_kg": load}) for j, s in enumerate(seeds)]
    tfe = float(np.mean([x["tfe"] for x in res]))
    stx = float(np.mean([x["s_tx_mm"] for x in res]))
    f, f_edge = front_or_edge(classical, stx, ("constant", "skyhook"))
    g, g_edge = front_or_edge(classical, stx, ("guard", "guard+skyhook"))
    return {"tfe": tfe, "s_tx_mm": stx, "front_tfe": f, "margin": f - tfe, "front_extrapolated": f_edge,
            "guard_front_tfe": g, "margin_vs_guard": g - tfe, "guard_front_extrapolated": g_edge}


def run_controller_benchmark(policy: str | None = None, plant: str = "paper", seeds: Sequence[int] | None = None,
                             duration_s: float | None = None, plot: str | None = None,
                             loads: Sequence[float] = FRONT_LOADS, rms_values: Sequence[float] = FRONT_RMS,
                             progress: bool = True, truth=None, agent=None) -> dict[str, Any]:
    """The front at every load x intensity. ``plant`` is the model preset the
    controllers read; ``truth`` (PlantParams, default: the preset) is the plant they
    are simulated on. ``agent``: an already loaded policy instead of ``policy``."""
    from ..agents.evaluate import run_episode
    from ..agents.registry import load_agent

    seeds = list(seeds or FRONT_SEEDS)
    duration_s = float(duration_s or FRONT_DURATION_S)
    params = load_params(plant)
    check_front_memory(params, seeds, duration_s, rms_values)
    sim = params if truth is None else truth
    if agent is None and policy:
        agent = load_agent(policy, params)
    env_kwargs = {"plant": sim, "episode_s": duration_s}
    exc, control_hz = episode_excitations(env_kwargs, rms_values, seeds)
    setup = Setup(fs=1000.0, control_hz=control_hz)
    sweep = classical_sweep(params)
    points_out = []
    bar = Progress(len(loads) * len(rms_values), "benchmark controllers", "point", enabled=progress)
    for load in loads:
        for r in rms_values:
            n = len(sweep) * len(seeds)
            crit = rollout_criteria(sim, [load] * n, [exc[r][j] for _ in sweep for j in range(len(seeds))],
                                    [c for _, _, c in sweep for _ in seeds], setup)
            classical = []
            for k, (kind, setting, _) in enumerate(sweep):
                cs = crit[k * len(seeds):(k + 1) * len(seeds)]
                classical.append({"kind": kind, "setting": setting, "tfe": float(np.mean([c.tfe for c in cs])),
                                  "s_tx_mm": float(np.mean([c.s_tx_mm for c in cs]))})
            point: dict[str, Any] = {"load_kg": load, "rms_ms2": r, "classical": classical}
            if agent is not None:
                point["policy"] = policy_point(agent, env_kwargs, exc[r], load, seeds, classical, run_episode)
            points_out.append(point)
            bar.note(f"{load:g} kg, {r:.2f} m/s^2 done")
            bar.update()
    bar.close()
    result: dict[str, Any] = {"plant": plant, "seeds": seeds, "duration_s": duration_s, "control_hz": control_hz,
                              "win_margin": WIN_MARGIN, "points": points_out, "policy": policy}
    if agent is not None:
        result["summary"] = summarise(points_out)
    if plot:
        plot_front(result, plot)
    return result


def summarise(points: list[dict]) -> dict[str, Any]:
    margins = [p["policy"]["margin"] for p in points]
    below = sum(1 for m in margins if m > WIN_MARGIN)
    worst = min(margins)
    g = [p["policy"]["margin_vs_guard"] for p in points]
    return {"points_below_front": below, "points": len(points), "worst_margin": worst,
            "beats_front": below >= len(points) - 1 and worst > -0.01,
            "points_below_guard_front": sum(1 for m in g if m > 0.0), "worst_margin_vs_guard": min(g)}


def format_front(result: dict) -> str:
    lines = [f"classical front over {len(result['points'][0]['classical'])} controllers, seeds {result['seeds']}, "
             f"{result['duration_s']:g} s each, control {result['control_hz']:g} Hz"]
    lines.append(f"{'load':>5} {'rms':>5}  {'0 V TFE':>8} {'s_tx':>5}  {'best guard':>18}  policy")
    for p in result["points"]:
        zero = next(c for c in p["classical"] if c["kind"] == "constant")
        guards = [c for c in p["classical"] if c["kind"].startswith("guard")]
        best_g = min(guards, key=lambda c: c["tfe"] - front_or_edge(p["classical"], c["s_tx_mm"],
                                                                     ("constant", "skyhook"))[0])
        gf, _ = front_or_edge(p["classical"], best_g["s_tx_mm"], ("constant", "skyhook"))
        gtxt = f"{best_g['tfe']:.3f}@{best_g['s_tx_mm']:.1f} ({gf - best_g['tfe']:+.3f})"
        ptxt = ""
        if "policy" in p:
            q = p["policy"]
            m = f"{q['margin']:+.3f} vs front" + (" edge*" if q["front_extrapolated"] else "")
            mg = f"{q['margin_vs_guard']:+.3f} vs guards" + (" edge*" if q["guard_front_extrapolated"] else "")
            ptxt = f"TFE {q['tfe']:.3f} @ {q['s_tx_mm']:.1f} mm ({m}, {mg})"
        lines.append(f"{p['load_kg']:>5.0f} {p['rms_ms2']:>5.2f}  {zero['tfe']:>8.3f} {zero['s_tx_mm']:>5.1f}  "
                     f"{gtxt:>18}  {ptxt}")
    if "summary" in result:
        s = result["summary"]
        lines.append(f"policy below the classical front (by > {WIN_MARGIN}) at {s['points_below_front']}/{s['points']} "
                     f"points, worst margin {s['worst_margin']:+.3f}; below the guard front at "
                     f"{s['points_below_guard_front']}/{s['points']}")
    lines.append("(margins: front TFE at the controller's own stroke minus its TFE; positive = below the front;"
                 " edge*: less stroke than any classical controller, compared with the least-stroke one)")
    return "\n".join(lines)


def plot_front(result: dict, path: str) -> None:
    from ..plotting import pyplot

    plt = pyplot()
    pts = result["points"]
    loads = sorted({p["load_kg"] for p in pts})
    rmss = sorted({p["rms_ms2"] for p in pts})
    fig, axes = plt.subplots(len(loads), len(rmss), figsize=(4.2 * len(rmss), 3.4 * len(loads)), squeeze=False)
    styles = {"constant": ("o-", "tab:blue"), "skyhook": ("s-", "tab:orange"), "guard": ("^-", "tab:green"),
              "guard+skyhook": ("v-", "tab:olive")}
    for p in pts:
        ax = axes[loads.index(p["load_kg"])][rmss.index(p["rms_ms2"])]
        for kind, (st, col) in styles.items():
            c = sorted((q for q in p["classical"] if q["kind"] == kind), key=lambda q: q["setting"])
            ax.plot([q["s_tx_mm"] for q in c], [q["tfe"] for q in c], st, color=col, ms=3, lw=0.8, label=kind)
        cl = [q for q in p["classical"] if q["kind"] in ("constant", "skyhook")]
        xs = np.linspace(min(q["s_tx_mm"] for q in cl), max(q["s_tx_mm"] for q in cl) * 1.02, 300)
        ax.step(xs, [front_at(cl, x, ("constant", "skyhook")) for x in xs], where="post", color="k", lw=1.2,
                label="classical front")
        if "policy" in p:
            ax.plot(p["policy"]["s_tx_mm"], p["policy"]["tfe"], "r*", ms=14, label="policy")
        ax.set_title(f"{p['load_kg']:g} kg, {p['rms_ms2']:.2f} m/s²", fontsize=9)
        ax.set_xlabel("s_tx [mm]", fontsize=8)
        ax.set_ylabel("TFE", fontsize=8)
        ax.tick_params(labelsize=7)
        ax.grid(alpha=0.3)
    axes[0][0].legend(fontsize=6)
    fig.tight_layout()
    tmp = f"{path}.tmp.png"
    fig.savefig(tmp, dpi=110)
    plt.close(fig)
    import os

    os.replace(tmp, path)

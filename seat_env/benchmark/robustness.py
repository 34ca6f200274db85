"""``seat-env benchmark robustness``: does a policy still beat the strongest causal
front on plants that are not the model it was trained on?

For every plant (the nominal, each effect of the catalogue at its typical value,
or the plants given) every causal family of :mod:`seat_env.benchmark.families` is
recomputed *on that plant*, and the policy's margin over their envelope at the
six load x intensity points, with 95 % intervals over seeds. Every controller,
the swept ones and the policy, keeps reading the model preset: none knows the
plant's truth. A plant meets the bar when the policy is below the envelope with
95 % confidence at all points but one and above it with 95 % confidence nowhere.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Sequence

import numpy as np

from ..params import PlantParams
from ..progress import Progress
from ..plant.effects import EFFECTS, apply_effects, parse_effect_spec
from ..presets import load_params
from .front import FRONT_LOADS, FRONT_RMS, above, below, policy_seeds, policy_stats, run_front_benchmark
from .intervals import finite


def default_plants(model: PlantParams) -> list[tuple[str, dict, PlantParams]]:
    """The nominal and every catalogue effect at its typical value."""
    out = [("nominal", {}, model)]
    for name, eff in EFFECTS.items():
        vals = eff.typical()
        out.append((_label(name, vals), {name: vals}, apply_effects(model, {name: vals})))
    return out


def _label(name: str, vals: dict) -> str:
    eff = EFFECTS[name]
    shown = [f"{k}={v:g}" for k, v in vals.items() if v != 0.0 or k == eff.fit_keys[0]]
    return f"{name} " + ",".join(shown[:3])


def plants_from(model: PlantParams, plant_files: Sequence[str] = (), effect_specs: Sequence[str] = ()
                ) -> list[tuple[str, dict, PlantParams]]:
    """The nominal, then one plant per file (``diagnose --export-plant``) and per
    ``NAME:key=value,...`` spec (as ``simulate --effect``); the defaults if neither."""
    if not plant_files and not effect_specs:
        return default_plants(model)
    out = [("nominal", {}, model)]
    for f in plant_files:
        out.append((Path(f).stem, {"file": str(f)}, load_params(f)))
    for spec in effect_specs:
        name, vals = parse_effect_spec(spec)
        full = {**EFFECTS[name].typical(), **vals}
        out.append((_label(name, {k: full[k] for k in (vals or full)}), {name: vals},
                    apply_effects(model, {name: vals})))
    return out


def run_robustness(policy: str | Sequence[str], plant: str = "paper", plants: list | None = None,
                   seeds: Sequence[int] | None = None, duration_s: float | None = None,
                   loads: Sequence[float] = FRONT_LOADS, rms_values: Sequence[float] = FRONT_RMS,
                   progress: bool = True) -> dict[str, Any]:
    """One result per policy (``policy`` a path or a list of paths: the fronts, the
    costly part, are computed once per plant for all of them); ``fronts`` keeps each
    plant's controllers with their per-seed results (any statistic can be recomputed)."""
    from ..agents.evaluate import run_episode
    from ..agents.registry import load_agent

    policies = [policy] if isinstance(policy, (str, Path)) else list(policy)
    model = load_params(plant)
    agents = [load_agent(str(p), model) for p in policies]
    plants = plants if plants is not None else default_plants(model)
    rows: list[list[dict]] = [[] for _ in agents]
    per_plant: list[list[dict]] = [[] for _ in agents]
    fronts: dict[str, list[dict]] = {}
    bar = Progress(len(plants) * len(agents), "benchmark robustness", "plant x policy", enabled=progress, lazy=True)
    for label, spec, truth in plants:
        res = run_front_benchmark(plant=plant, seeds=seeds, duration_s=duration_s, loads=loads, rms_values=rms_values,
                                  progress=False, truth=truth, agent=agents[0], limit="off")
        fronts[label] = [{k: v for k, v in p.items() if k != "policy"} for p in res["points"]]
        env_kwargs = {"plant": truth, "episode_s": res["duration_s"]}
        exc = None
        if len(agents) > 1:
            from .excitations import benchmark_excitations

            exc, _ = benchmark_excitations(env_kwargs, rms_values, res["seeds"])
        for k, agent in enumerate(agents):
            ests = []
            for p in res["points"]:
                if k == 0:
                    q = p["policy"]
                else:
                    t, s = policy_seeds(agent, env_kwargs, exc[p["rms_ms2"]], p["load_kg"], res["seeds"], run_episode)
                    q = policy_stats(p, t, s)
                e = q["margins"]["envelope"]
                ests.append(e)
                rows[k].append({"plant": label, "load_kg": p["load_kg"], "rms_ms2": p["rms_ms2"], "tfe": q["tfe"],
                                "s_tx_mm": q["s_tx_mm"], "tfe_seeds": q["tfe_seeds"], "s_tx_mm_seeds": q["s_tx_mm_seeds"],
                                "front_tfe": e["front_tfe"], "margin": e["value"], "ci": e["ci"],
                                "front_extrapolated": e["extrapolated"],
                                "margins": {n: {"value": m["value"], "ci": m["ci"]} for n, m in q["margins"].items()}})
            per_plant[k].append({"plant": label, "spec": spec, **verdict(ests)})
            bar.note(f"{label}: {policies[k]}: worst margin {min(e['value'] for e in ests):+.3f}")
            bar.update()
    bar.close()
    out = [{"policy": str(p), "model": plant, "seeds": res["seeds"], "duration_s": res["duration_s"],
            "control_hz": res["control_hz"], "front": "envelope", "confidence": 0.95,
            "plants": per_plant[k], "rows": rows[k], "all_plants_meet_bar": all(x["meets_bar"] for x in per_plant[k])}
           for k, p in enumerate(policies)]
    if isinstance(policy, (str, Path)):
        return {**out[0], "fronts": fronts}
    return {"results": out, "fronts": fronts}


def verdict(estimates: Sequence[dict]) -> dict[str, Any]:
    """The bar on one plant from the margins' estimates ``{"value", "ci"}``: below the
    envelope with 95 % confidence at all points but one, above it at none."""
    n_below = sum(below(e) for e in estimates)
    n_above = sum(above(e) for e in estimates)
    lows = [e["ci"][0] for e in estimates]
    return {"points_below_front": n_below, "points_above_front": n_above, "points": len(estimates),
            "worst_margin": float(min(e["value"] for e in estimates)),
            "worst_lower_bound": float(min(lows)) if all(finite(x) for x in lows) else None,
            "meets_bar": n_below >= len(estimates) - 1 and n_above == 0}


def _cell(r: dict) -> str:
    lo, hi = r["ci"]
    return f"{r['margin']:+.3f} [{lo:+.3f}, {hi:+.3f}]" if finite(lo) and finite(hi) else f"{r['margin']:+.3f} [—]"


def format_robustness(result: dict) -> str:
    rows = result["rows"]
    points = sorted({(r["load_kg"], r["rms_ms2"]) for r in rows})
    lines = [f"policy {result['policy']}: margin over the strongest causal front (every family) recomputed on each "
             f"plant, 95 % CI over seeds {result['seeds'][0]}-{result['seeds'][-1]} ({len(result['seeds'])}), "
             f"{result['duration_s']:g} s; controllers read the model preset {result['model']!r}", "",
             "| plant | " + " | ".join(f"{m:g} kg {r:.2f}" for m, r in points) + " | below | above | bar |",
             "|---|" + "---|" * (len(points) + 3)]
    for p in result["plants"]:
        ms = {(r["load_kg"], r["rms_ms2"]): r for r in rows if r["plant"] == p["plant"]}
        lines.append(f"| {p['plant']} | " + " | ".join(_cell(ms[pt]) for pt in points)
                     + f" | {p['points_below_front']}/{p['points']} | {p['points_above_front']} | "
                     + ("meets" if p["meets_bar"] else "**FAILS**") + " |")
    n_ok = sum(p["meets_bar"] for p in result["plants"])
    lines.append(f"bar: below the envelope with 95 % confidence at >= {len(points) - 1} of {len(points)} points and "
                 f"above it with 95 % confidence at none; met on {n_ok} of {len(result['plants'])} plants")
    return "\n".join(lines)


def plot_robustness(result: dict, path: str) -> None:
    from ..atomic import atomic_write
    from ..plotting import pyplot

    plt = pyplot()
    rows = result["rows"]
    points = sorted({(r["load_kg"], r["rms_ms2"]) for r in rows})
    fig, ax = plt.subplots(figsize=(8.0, 4.2))
    x = np.arange(len(points))
    n = max(1, len(result["plants"]))
    for j, p in enumerate(result["plants"]):
        ms = {(r["load_kg"], r["rms_ms2"]): r for r in rows if r["plant"] == p["plant"]}
        y = np.array([ms[pt]["margin"] for pt in points])
        lo = np.array([ms[pt]["ci"][0] if finite(ms[pt]["ci"][0]) else ms[pt]["margin"] for pt in points])
        hi = np.array([ms[pt]["ci"][1] if finite(ms[pt]["ci"][1]) else ms[pt]["margin"] for pt in points])
        ax.errorbar(x + 0.3 * (j / n - 0.5), y, yerr=[y - lo, hi - y], fmt="o-", ms=3, lw=0.8, capsize=2,
                    label=p["plant"])
    ax.axhline(0.0, color="k", lw=0.8, ls="--")
    ax.set_xticks(x, [f"{m:g} kg\n{r:.2f} m/s²" for m, r in points], fontsize=8)
    ax.set_ylabel("margin over the envelope (TFE), 95 % CI")
    ax.set_title(f"{Path(result['policy']).name}: robustness", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    atomic_write(path, lambda fh: fig.savefig(fh, format="png", dpi=110), binary=True)
    plt.close(fig)

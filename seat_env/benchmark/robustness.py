"""``seat-env benchmark robustness``: does a policy still beat the classical front on
plants that are not the model it was trained on?

For every plant (the nominal, each effect of the catalogue at its typical value,
or the plants given) the classical front of :mod:`seat_env.benchmark.controllers`
is recomputed *on that plant*, and the policy's margin over it at the six load x
intensity points. Every controller, the swept classical ones and the policy,
keeps reading the model preset: none knows the plant's truth. A plant meets the
bar (issue 8) when the policy is below the front by more than 0.005 at all
points but one and nowhere above it by more than 0.01.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Sequence

import numpy as np

from ..params import PlantParams
from ..progress import Progress
from ..plant.effects import EFFECTS, apply_effects, parse_effect_spec
from ..presets import load_params
from .controllers import (FRONT_DURATION_S, FRONT_LOADS, FRONT_RMS, FRONT_SEEDS, WIN_MARGIN, check_front_memory,
                          episode_excitations, policy_point, run_controller_benchmark)

#: A plant fails the bar if the policy is above the front by more than this anywhere.
LOSS_MARGIN = 0.01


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
    costly part, are computed once per plant for all of them)."""
    from ..agents.evaluate import run_episode
    from ..agents.registry import load_agent

    policies = [policy] if isinstance(policy, (str, Path)) else list(policy)
    model = load_params(plant)
    n_seeds = len(seeds or FRONT_SEEDS)
    check_front_memory(model, seeds or FRONT_SEEDS, float(duration_s or FRONT_DURATION_S), rms_values,
                       extra_rows=len(rms_values) * n_seeds if len(policies) > 1 else 0, what="benchmark robustness")
    agents = [load_agent(str(p), model) for p in policies]
    plants = plants if plants is not None else default_plants(model)
    rows: list[list[dict]] = [[] for _ in agents]
    per_plant: list[list[dict]] = [[] for _ in agents]
    bar = Progress(len(plants) * len(agents), "benchmark robustness", "plant x policy", enabled=progress, lazy=True)
    for label, spec, truth in plants:
        res = run_controller_benchmark(plant=plant, seeds=seeds, duration_s=duration_s, loads=loads,
                                       rms_values=rms_values, progress=False, truth=truth, agent=agents[0])
        env_kwargs = {"plant": truth, "episode_s": res["duration_s"]}
        exc, _ = episode_excitations(env_kwargs, rms_values, res["seeds"]) if len(agents) > 1 else (None, None)
        for k, agent in enumerate(agents):
            margins = []
            for p in res["points"]:
                q = p["policy"] if k == 0 else policy_point(agent, env_kwargs, exc[p["rms_ms2"]], p["load_kg"],
                                                             res["seeds"], p["classical"], run_episode)
                margins.append(q["margin"])
                rows[k].append({"plant": label, "load_kg": p["load_kg"], "rms_ms2": p["rms_ms2"], "tfe": q["tfe"],
                                "s_tx_mm": q["s_tx_mm"], "front_tfe": q["front_tfe"], "margin": q["margin"],
                                "front_extrapolated": q["front_extrapolated"]})
            per_plant[k].append({"plant": label, "spec": spec, **verdict(margins)})
            bar.note(f"{label}: {policies[k]}: worst margin {min(margins):+.3f}")
            bar.update()
    bar.close()
    out = [{"policy": str(p), "model": plant, "seeds": res["seeds"], "duration_s": res["duration_s"],
            "control_hz": res["control_hz"], "win_margin": WIN_MARGIN, "loss_margin": LOSS_MARGIN,
            "plants": per_plant[k], "rows": rows[k], "all_plants_meet_bar": all(x["meets_bar"] for x in per_plant[k])}
           for k, p in enumerate(policies)]
    return out[0] if isinstance(policy, (str, Path)) else {"results": out}


def verdict(margins: Sequence[float]) -> dict[str, Any]:
    below = sum(1 for m in margins if m > WIN_MARGIN)
    worst = float(min(margins))
    return {"points_below_front": below, "points": len(margins), "worst_margin": worst,
            "meets_bar": below >= len(margins) - 1 and worst > -LOSS_MARGIN}


def format_robustness(result: dict) -> str:
    rows = result["rows"]
    points = sorted({(r["load_kg"], r["rms_ms2"]) for r in rows})
    head = "  ".join(f"{m:g}kg/{r:.2f}" for m, r in points)
    width = max(len(p["plant"]) for p in result["plants"])
    lines = [f"policy {result['policy']}: margin over the classical front recomputed on each plant "
             f"(seeds {result['seeds']}, {result['duration_s']:g} s; controllers read the model preset "
             f"{result['model']!r})",
             f"{'plant':<{width}}  {head}  below/{len(points)}  worst   bar"]
    for p in result["plants"]:
        ms = {(r["load_kg"], r["rms_ms2"]): r for r in rows if r["plant"] == p["plant"]}
        cells = "  ".join(f"{ms[pt]['margin']:>+{len(f'{pt[0]:g}kg/{pt[1]:.2f}')}.3f}" for pt in points)
        lines.append(f"{p['plant']:<{width}}  {cells}  {p['points_below_front']:>7}  {p['worst_margin']:+.3f}  "
                     f"{'meets' if p['meets_bar'] else 'FAILS'}")
    n_ok = sum(p["meets_bar"] for p in result["plants"])
    lines.append(f"bar: below the front by > {result['win_margin']} at >= {len(points) - 1} of {len(points)} points "
                 f"and nowhere above it by > {result['loss_margin']}; met on {n_ok} of {len(result['plants'])} plants")
    return "\n".join(lines)


def plot_robustness(result: dict, path: str) -> None:
    from ..atomic import atomic_write
    from ..plotting import pyplot

    plt = pyplot()
    rows = result["rows"]
    points = sorted({(r["load_kg"], r["rms_ms2"]) for r in rows})
    fig, ax = plt.subplots(figsize=(8.0, 4.2))
    x = np.arange(len(points))
    for p in result["plants"]:
        ms = {(r["load_kg"], r["rms_ms2"]): r["margin"] for r in rows if r["plant"] == p["plant"]}
        ax.plot(x, [ms[pt] for pt in points], "o-", ms=4, lw=1.0, label=p["plant"])
    ax.axhline(result["win_margin"], color="k", lw=0.8, ls="--")
    ax.axhline(-result["loss_margin"], color="r", lw=0.8, ls=":")
    ax.set_xticks(x, [f"{m:g} kg\n{r:.2f} m/s²" for m, r in points], fontsize=8)
    ax.set_ylabel("margin over the classical front (TFE)")
    ax.set_title(f"{Path(result['policy']).name}: robustness", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    atomic_write(path, lambda fh: fig.savefig(fh, format="png", dpi=110), binary=True)
    plt.close(fig)

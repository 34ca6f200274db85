"""``seat-env evaluate``: TFE, s_tx and mean reward of an agent at one load and several intensities."""

from __future__ import annotations

import argparse

from ..atomic import check_target, write_json
from ..errors import InputError
from . import options as o

HINT = "shorten --duration or give fewer --rms"


def add_parser(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser("evaluate", help="TFE, s_tx and reward of an agent",
                              description="Evaluate an agent on SeatSuspension-v0 at one load and several "
                                          "intensities.")
    p.add_argument("--agent", required=True, help="constant | skyhook | guard | add | sh-add | groundhook | hybrid | "
                                                  "lqg | mpc (settings: NAME:key=value,..., docs/results/front.md) | "
                                                  "PATH.zip (SB3 policy) | DIR (seat-env export-policy)")
    p.add_argument("--u", type=o.finite, help="voltage of --agent constant, V")
    p.add_argument("--g-sky", type=o.non_negative, help="sky-hook gain, V s/m (default: the preset's)")
    p.add_argument("--x-guard", type=o.positive, help="stroke-guard threshold, m")
    p.add_argument("--load", type=o.non_negative, required=True, metavar="KG")
    p.add_argument("--rms", type=o.floats, required=True, metavar="R1,R2,...")
    o.add_duration(p, None, required=True, metavar="S")
    p.add_argument("--seed", type=o.seed, required=True)
    o.add_json(p)
    o.add_plant(p, help="the model preset the agent and env use",
                effect_help="evaluate on an augmented plant (the agent still reads the preset)")
    p.set_defaults(func=run, memory_hint=HINT)
    return p


def check_agent_options(a: argparse.Namespace, model=None) -> None:
    if a.agent != "constant" and a.u is not None:
        raise InputError("--u applies to --agent constant only")
    if model is not None:
        o.check_u_in_range(a.u, model)
    if a.agent not in ("skyhook", "guard") and a.g_sky is not None:
        raise InputError("--g-sky applies to --agent skyhook or guard only")


def run(a: argparse.Namespace) -> int:
    from ..agents.evaluate import evaluate
    from ..agents.registry import load_agent
    from ..plant.effects import apply_effects
    from ..presets import check_effect_ranges

    check_target(a.json, "--json")
    effects = o.effects_from(a.effect)
    model = o.plant_from(a.plant)
    check_effect_ranges(apply_effects(model, effects), "--effect", a.allow_out_of_range)
    o.check_samples(a.duration * 1000.0 * len(a.rms), f"evaluate: --duration {a.duration:g} s x {len(a.rms)} --rms",
                    HINT)
    check_agent_options(a, model)
    agent = load_agent(a.agent, model, u=a.u, g_sky=a.g_sky, x_guard=a.x_guard)
    rows = evaluate(agent, a.load, a.rms, a.duration, a.seed, plant=model, effects=effects)
    result = {"agent": agent.describe(), "load_kg": a.load, "duration_s": a.duration, "seed": a.seed,
              "plant": a.plant, "effects": effects, "rows": rows}
    for r in rows:
        print(f"rms {r['rms_ms2']:.2f} m/s^2: TFE {r['tfe']:.3f}  s_tx {r['s_tx_mm']:.1f} mm  "
              f"mean reward {r['mean_reward']:.4f}")
    if a.json:
        write_json(a.json, result)
    return 0

"""``seat-env simulate``: a measured run of the model, closed loop (NAME.csv + NAME.json)."""

from __future__ import annotations

import argparse
import json

from ..atomic import check_target
from ..errors import InputError
from . import options as o

HINT = "shorten --duration or lower --fs"


def add_parser(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser("simulate", help="write a measured run of the model",
                              description="Simulate the model closed loop and write NAME.csv + NAME.json.")
    p.add_argument("--plant", default="paper", help="plant preset or YAML (default: paper)")
    p.add_argument("--load", type=o.non_negative, required=True, metavar="KG", help="load on the seat, kg")
    p.add_argument("--controller", choices=("constant", "skyhook"), required=True)
    p.add_argument("--u", type=o.finite, help="voltage of --controller constant, V (default u_min)")
    p.add_argument("--g-sky", type=o.non_negative, help="sky-hook gain, V s/m (default: the preset's)")
    p.add_argument("--rms", type=o.positive, required=True, help="base RMS acceleration, m/s^2")
    o.add_duration(p, "seconds", required=True, metavar="S")
    p.add_argument("--seed", type=o.seed, required=True, help="excitation seed (>= 0)")
    p.add_argument("--out", required=True, metavar="DIR", help="folder for the run")
    p.add_argument("--name", help="run name (file stem)")
    p.add_argument("--fs", type=o.positive, default=1000.0, help="sample rate, Hz (default 1000)")
    p.add_argument("--control-hz", type=o.positive, help="controller rate, Hz (default: every sample)")
    p.add_argument("--effect", action="append", metavar=o.EFFECT_METAVAR,
                   help="switch an effect on in the simulated plant (repeatable)")
    p.add_argument("--allow-out-of-range", action="store_true", help=o.OUT_OF_RANGE_HELP)
    p.add_argument("--overwrite", action="store_true", help="replace an existing run of the same name")
    p.set_defaults(func=run, memory_hint=HINT)
    return p


def controller_from(a: argparse.Namespace, params):
    """The ``--controller`` with its ``--u`` / ``--g-sky``, checked against the plant."""
    from ..simulate import Controller

    if a.controller == "constant":
        o.check_u_in_range(a.u, params)
        return Controller("constant", u=params.u_min if a.u is None else a.u)
    if a.u is not None:
        raise InputError("--u applies to --controller constant only")
    return Controller("skyhook", g_sky=a.g_sky)


def run(a: argparse.Namespace) -> int:
    from ..excitation import white_noise
    from ..metrics import criteria
    from ..runs import check_run_name, write_run
    from ..simulate import Setup, simulate

    effects = o.effects_from(a.effect)
    params = o.plant_from(a.plant, effects, a.allow_out_of_range)
    out = check_target(a.out, "--out", folder=True)
    name = a.name or f"{a.controller}-{a.load:g}kg-{a.rms:g}ms2-s{a.seed}"
    check_run_name(out, name, a.overwrite)
    o.check_samples(a.duration * a.fs, f"simulate: --duration {a.duration:g} s at --fs {a.fs:g} Hz", HINT)
    ctrl = controller_from(a, params)
    exc = white_noise(a.rms, a.duration, a.fs, seed=a.seed)
    notes = f"seat-env simulate, plant {a.plant}" + (f", effects {json.dumps(effects)}" if effects else "")
    sim = simulate(params, a.load, exc, ctrl, Setup(fs=a.fs, control_hz=a.control_hz), name=name, notes=notes)
    sim.meta["excitation"].update({"kind": "white-noise", "band_hz": [0.5, 10.0], "seed": a.seed})
    stem = write_run(sim, out, overwrite=a.overwrite)
    c = criteria(sim.a_base, sim.a_seat, sim.x_rel, sim.fs)
    print(f"{stem}.csv: {sim.t.size} samples at {sim.fs:g} Hz, TFE {c.tfe:.3f}, s_tx {c.s_tx_mm:.1f} mm")
    return 0

"""``seat-env replay``: a measured run's a_base and recorded u through the model, open loop."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..atomic import check_target
from ..errors import InputError
from . import options as o

HINT = "replay a shorter run (split its CSV)"


def add_parser(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser("replay", help="replay a measured run through the model",
                              description="Drive the model open loop with a run's a_base and recorded u, from "
                                          "rest; write the model's run (same stem, same format).")
    p.add_argument("run", metavar="RUN.csv")
    p.add_argument("--plant", default="paper")
    p.add_argument("--out", required=True, metavar="DIR")
    p.add_argument("--effect", action="append", metavar=o.EFFECT_METAVAR)
    p.add_argument("--allow-out-of-range", action="store_true", help=o.OUT_OF_RANGE_HELP)
    p.add_argument("--overwrite", action="store_true", help="replace an existing run of the same name")
    p.add_argument("--sensors", metavar="FILE", help="pass the model through this measurement chain (a sensors "
                   "file, e.g. from diagnose --export-sensors): driven by the true base, recorded as the stand would")
    p.set_defaults(func=run, memory_hint=HINT)
    return p


def run(a: argparse.Namespace) -> int:
    from ..metrics import criteria
    from ..runs import check_run_name, read_run, run_stem, write_run
    from ..simulate import replay

    params = o.plant_from(a.plant, o.effects_from(a.effect), a.allow_out_of_range)
    chain = None
    if getattr(a, "sensors", None):
        from ..sensor_chain import read_sensors

        chain = read_sensors(a.sensors)
    out = check_target(a.out, "--out", folder=True)
    src = run_stem(Path(a.run).resolve())
    if out.resolve() == src.parent:
        raise InputError(f"{a.out}: --out is the run's own folder; the replay would overwrite {src.name}.csv")
    check_run_name(out, src.name, a.overwrite)
    measured = read_run(a.run)
    if chain is not None:
        chain.check_rate(measured.fs, a.sensors)
    o.check_samples(measured.t.size, f"replay of {measured.label()} ({measured.t.size} samples)", HINT)
    if chain is None:
        model = replay(params, measured)
    else:
        from ..simulate import replay_through

        model = replay_through(params, measured, chain)
    stem = write_run(model, out, overwrite=a.overwrite)
    cm = criteria(measured.a_base, measured.a_seat, measured.x_rel, measured.fs)
    cs = criteria(model.a_base, model.a_seat, model.x_rel, model.fs)
    print(f"{stem}.csv: model TFE {cs.tfe:.3f} s_tx {cs.s_tx_mm:.1f} mm "
          f"(measured TFE {cm.tfe:.3f} s_tx {cm.s_tx_mm:.1f} mm)")
    return 0

"""``seat-env demo``: simulate a sky-hook run and print the paper benchmark (``make demo``)."""

from __future__ import annotations

import argparse

from ..atomic import check_target, write_json


def add_parser(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser("demo", help="simulate a run and print the paper benchmark",
                              description="The main job: simulate a sky-hook run, run the paper benchmark, print "
                                          "the table.")
    p.add_argument("--out", default="out/demo", metavar="DIR")
    p.set_defaults(func=run)
    return p


def run(a: argparse.Namespace) -> int:
    from ..benchmark.paper import format_table, run_paper_benchmark
    from ..excitation import white_noise
    from ..metrics import criteria
    from ..presets import load_params
    from ..runs import write_run
    from ..simulate import Controller, simulate

    out = check_target(a.out, "--out", folder=True)
    params = load_params("paper")
    print("1. Simulating 60 s of the paper's seat (55 kg, sky-hook, 1.36 m/s^2) ...")
    sim = simulate(params, 55.0, white_noise(1.36, 60.0, 1000.0, seed=7), Controller("skyhook"),
                   name="demo-skyhook-55kg")
    stem = write_run(sim, out, overwrite=True)  # the demo's own folder: a second make demo replaces it
    c = criteria(sim.a_base, sim.a_seat, sim.x_rel, sim.fs)
    print(f"   wrote {stem}.csv/.json: TFE {c.tfe:.3f}, s_tx {c.s_tx_mm:.1f} mm")
    print("2. The paper benchmark (Tables 2 and 3) ...")
    result = run_paper_benchmark()
    print(format_table(result))
    write_json(out / "benchmark-paper.json", result)
    print(f"   wrote {out / 'benchmark-paper.json'}")
    return 0

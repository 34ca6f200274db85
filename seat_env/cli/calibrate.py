"""``seat-env calibrate``: fit the parameters the paper leaves out (:mod:`seat_env.calibrate`)."""

from __future__ import annotations

import argparse

from ..atomic import check_target
from ..progress import Progress
from . import options as o

HINT = "shorten --duration or give fewer --seeds"


def add_parser(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser("calibrate", help="calibrate a plant preset against the paper",
                              description="Fit the parameters the paper leaves out (see seat_env/calibrate.py).")
    p.add_argument("--target", choices=("paper", "passive"), required=True)
    p.add_argument("--start", help="preset to start from (default: the target's own preset)")
    p.add_argument("--out", help="YAML to write (default: print only)")
    o.add_seeds(p, help="calibration seeds (default 11-18)")
    o.add_duration(p, None, default=120.0)
    p.add_argument("--maxiter", type=o.whole(1), default=600, help="objective evaluations (>= 1)")
    o.add_quiet(p)
    p.set_defaults(func=run, memory_hint=HINT)
    return p


def run(a: argparse.Namespace) -> int:
    from .. import calibrate

    if a.out:
        check_target(a.out, "--out")
    start = a.start or ("paper" if a.target == "paper" else "passive")
    n_seeds = len(a.seeds or calibrate.CAL_SEEDS)
    o.check_samples(3 * n_seeds * a.duration * 1000.0, f"calibrate: {n_seeds} seeds x 3 intensities x "
                    f"{a.duration:g} s batched", HINT)
    bar = Progress(a.maxiter, "calibrate", "eval", enabled=not a.quiet, lazy=True)

    def progress(n: int, best: float) -> None:
        bar.note(f"best cost {best:.3f}")
        bar.update(n - bar.n)

    report = calibrate.run(a.target, start, a.out, a.seeds or calibrate.CAL_SEEDS, a.duration, a.maxiter,
                           progress)
    bar.close()
    for r, tfe, stx in zip(report["results"], report["paper"]["tfe"], report["paper"]["s_tx_mm"]):
        print(f"rms {r['rms_ms2']:.2f}: TFE {r['tfe']:.3f} (paper {tfe:.3f})  s_tx {r['s_tx_mm']:.1f} mm "
              f"(paper {stx:.1f})")
    print("fitted: " + ", ".join(f"{k}={v:.6g}" for k, v in report["params"].items()))
    if a.out:
        print(f"written to {a.out}")
    return 0

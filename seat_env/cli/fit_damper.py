"""``seat-env fit-damper``: identify the MR-damper model from measured force (:mod:`seat_env.damper`)."""

from __future__ import annotations

import argparse

from ..atomic import check_apart, check_target
from ..errors import InputError
from ..damper.fit import MODELS
from . import options as o

HINT = "use a shorter record"


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Register ``fit-damper`` on an ``argparse`` sub-parser collection."""
    p = subparsers.add_parser(
        "fit-damper", help="identify the MR-damper model from measured force",
        description="Fit the paper's damper model (eqs. 2-5), a generalised Spencer et al. (1997) model "
                    "and a linear viscous + Coulomb baseline to a measured force record; fit on the first "
                    "1-FRAC of the record, score on the last FRAC.")
    p.add_argument("file", metavar="FILE", help="CSV or CSV.gz with a header row")
    p.add_argument("--x", required=True, metavar="COL[:unit]", help="displacement column (m, cm, mm)")
    p.add_argument("--v", required=True, metavar="COL[:unit]", help="velocity column (m/s, cm/s, mm/s)")
    p.add_argument("--u", required=True, metavar="COL[:unit]", help="command voltage column (V, mV)")
    p.add_argument("--force", required=True, metavar="COL[:unit]", help="force column (N, kN)")
    p.add_argument("--holdout", type=float, default=0.3, metavar="FRAC",
                   help="share of the record at its end kept for validation (default 0.3)")
    p.add_argument("--model", choices=MODELS, default="best",
                   help="best (default): fit paper and spencer, select on an inner validation split")
    p.add_argument("--t", dest="t_col", metavar="COL", help="time column in s (default: t)")
    p.add_argument("--fs", type=float, metavar="HZ", help="sample rate when the file has no time column")
    o.add_json(p, "write the result as JSON")
    o.add_plot(p, "measured vs model vs baseline plot")
    o.add_quiet(p)
    p.set_defaults(func=run, memory_hint=HINT)
    return p


def _print_result(result: dict, json_out, plot_out) -> None:
    print(f"model {result['model']} ({result['selected_by']})")
    print(f"  NRMSE fit {result['nrmse_fit']:.4f}  hold-out {result['nrmse_holdout']:.4f}  "
          f"(baseline hold-out {result['baseline_nrmse_holdout']:.4f}); best on the hold-out: "
          f"{result['winner_on_holdout']}; {result['fit_time_s']:.1f} s")
    if json_out:
        print(f"  wrote {json_out}")
    if plot_out:
        print(f"  wrote {plot_out}")


def run(args: argparse.Namespace) -> int:
    """Handler of ``seat-env fit-damper``; ``args`` needs ``file, x, v, u, force``
    (the other options default as on the command line)."""
    from ..damper.data import read_damper_csv
    from ..damper.fit import check_options, fit_record
    from ..damper.output import plot_fit, write_result_json

    g = lambda k, d=None: getattr(args, k, d)  # noqa: E731
    json_out, plot_out = g("json"), g("plot")
    check_target(json_out, "--json")
    check_target(plot_out, "--plot")
    check_apart({"--json": json_out, "--plot": plot_out}, [g("file")])
    if plot_out is not None and not str(plot_out).lower().endswith(".png"):
        raise InputError(f"{plot_out}: --plot writes PNG; name the file *.png")
    holdout = g("holdout", 0.3)
    holdout = 0.3 if holdout is None else holdout
    model = g("model", "best") or "best"
    check_options(holdout, model)
    rec = read_damper_csv(args.file, args.x, args.v, args.u, args.force, t_col=g("t_col"), fs=g("fs"))
    progress = None if g("quiet", False) else (lambda msg: print(f"fit-damper: {msg}", flush=True))
    if progress:
        progress(f"{rec.source}: {rec.n} samples at {rec.fs:.6g} Hz; fitting on the first "
                 f"{100 * (1 - holdout):.0f} %, scoring on the last {100 * holdout:.0f} %")
    result = fit_record(rec, holdout=holdout, model=model, progress=progress, quick=bool(g("quick", False)))
    if json_out is not None:
        write_result_json(json_out, result)
    if plot_out is not None:
        plot_fit(plot_out, rec, result)
    _print_result(result, json_out, plot_out)
    return 0

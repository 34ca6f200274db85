"""``seat-env diagnose``: the command-line face of :func:`run_diagnosis`.

Wiring (in ``seat_env/cli.py``)::

    from .diagnosis.cli import add_parser as add_diagnose
    add_diagnose(sub)            # inside build_parser, after the other commands

``cmd_diagnose`` raises :class:`~seat_env.errors.InputError` on bad input like
the other command handlers; ``seat_env.cli.main`` (or :func:`main` here, the
same loop for ``python -m seat_env.diagnosis``) turns it into one line on
stderr and exit code 2.
"""

from __future__ import annotations

import argparse
import sys
from typing import Sequence

from ..errors import InputError

DESCRIPTION = ("Where do the model and the measured runs disagree, which missing effect explains it, and how "
               "much better does the model get on held-out runs? RUNS_DIR is a folder of measured runs "
               "(NAME.csv + NAME.json) or a table (CSV/YAML) of rows load_kg, controller, rms_ms2, tfe, "
               "s_tx_mm. Candidates: human_body, control_delay, stiction, free_play, mount_compliance.")


def add_parser(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser("diagnose", help="diagnose the gap between the model and measured runs",
                              description=DESCRIPTION)
    p.add_argument("runs", metavar="RUNS_DIR", help="folder of measured runs, or a criteria table (.csv/.yaml)")
    p.add_argument("--plant", default="paper", help="nominal plant preset or YAML (default: paper)")
    p.add_argument("--holdout", metavar="DIR", help="held-out runs (or table) never used for any fit or choice")
    p.add_argument("--json", metavar="OUT", help="write the diagnosis (schema seat-env/diagnosis/1)")
    p.add_argument("--report", metavar="DIR", help="write report.md and figures into DIR")
    p.add_argument("--self-holdout", choices=("split", "loro"), default="split",
                   help="without --holdout: a stratified split (default) or leave-one-run-out")
    p.add_argument("--effects", metavar="A,B,...", help="candidates to try (default: all five)")
    p.add_argument("--quick", action="store_true", help="smaller fit budget (faster, less thorough)")
    p.add_argument("--workers", type=int, metavar="N", help="fit processes (default: up to 2)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_diagnose)
    return p


def cmd_diagnose(a: argparse.Namespace) -> int:
    from . import fit
    from .core import run_diagnosis

    effects = getattr(a, "effects", None)
    if isinstance(effects, str):
        effects = [e.strip() for e in effects.split(",") if e.strip()]
    workers = getattr(a, "workers", None)
    if workers is not None and workers < 1:
        raise InputError(f"--workers must be at least 1, got {workers}")
    result = run_diagnosis(a.runs, plant=getattr(a, "plant", "paper"), holdout=getattr(a, "holdout", None),
                           json_out=getattr(a, "json", None), report_dir=getattr(a, "report", None),
                           progress=not getattr(a, "no_progress", False), workers=workers,
                           budget=fit.QUICK if getattr(a, "quick", False) else None,
                           self_holdout=getattr(a, "self_holdout", "split"), effects=effects)
    print(format_result(result))
    if getattr(a, "json", None):
        print(f"wrote {a.json}")
    if getattr(a, "report", None):
        print(f"wrote {a.report}/report.md")
    return 0


def format_result(result: dict) -> str:
    v = result["verdict"]
    lines = [result["line"], "",
             f"where: {result['where']['summary']}",
             f"verdict: {v['effect']}  held-out gap {v['gap_before_db']:.3f} -> {v['gap_after_db']:.3f} dB "
             f"(shrink {100 * v['shrink']:.0f} %, noise floor {v['noise_floor_db']:.3f} dB, "
             f"threshold {v['threshold_db']:.3f} dB)",
             f"held out: {result['holdout_method']}", "",
             f"{'candidate':<18} {'fit gap dB':>10} {'held-out dB':>11}  parameters"]
    for c in result["candidates"]:
        pars = ", ".join(f"{k}={val:.4g}" for k, val in c["params"].items())
        lines.append(f"{c['effect']:<18} {c['fit_gap_db']:>10.3f} {c['holdout_gap_db']:>11.3f}  {pars}")
    lines.append(f"(time {result['timing']['total_s']:.1f} s)")
    return "\n".join(lines)


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="seat-env")
    sub = ap.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    add_parser(sub)
    return ap


def main(argv: Sequence[str] | None = None) -> int:
    """``seat-env diagnose`` on its own (``python -m seat_env.diagnosis diagnose ...``), with the
    project's error convention: one line on stderr and exit 2 for bad input."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] != "diagnose":
        argv = ["diagnose"] + argv
    from ..cli import run_command


    return run_command(build_parser().parse_args(argv))

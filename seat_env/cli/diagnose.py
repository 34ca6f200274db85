"""``seat-env diagnose``: the command-line face of :func:`seat_env.diagnosis.run_diagnosis`.

``cmd_diagnose`` raises :class:`~seat_env.errors.InputError` on bad input like
the other command handlers; :func:`seat_env.cli.main` (or :func:`main` here, the
same loop for ``python -m seat_env.diagnosis``) turns it into one line on
stderr and exit code 2.
"""

from __future__ import annotations

import argparse
import sys
from typing import Sequence

from ..errors import InputError

HINT = "use fewer or shorter runs, or --workers 1"

DESCRIPTION = ("Where do the model and the measured runs disagree, what explains the whole gap (missing effects, "
               "wrong nominal values, or several at once), and how much better does the model get on held-out "
               "runs? RUNS_DIR is a folder of measured runs (NAME.csv + NAME.json) or a table (CSV/YAML) of rows "
               "load_kg, controller, rms_ms2, tfe, s_tx_mm. Effects: human_body, control_delay, stiction, "
               "free_play, mount_compliance; calibration keys: x_stop, k_stop, k_spring, f_coulomb, c_friction, "
               "m_frame. --export-plant writes the corrected plant file that every --plant option accepts.")


def add_parser(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser("diagnose", help="diagnose the gap between the model and measured runs",
                              description=DESCRIPTION)
    p.add_argument("runs", metavar="RUNS_DIR", help="folder of measured runs, or a criteria table (.csv/.yaml)")
    p.add_argument("--plant", default="paper", help="nominal plant preset or YAML (default: paper)")
    p.add_argument("--holdout", metavar="DIR", help="held-out runs (or table) never used for any fit or choice")
    p.add_argument("--json", metavar="OUT", help="write the diagnosis (schema seat-env/diagnosis/2)")
    p.add_argument("--export-plant", metavar="OUT.yaml",
                   help="write the corrected plant (nominal + accepted effects and recalibrated values)")
    p.add_argument("--report", metavar="DIR", help="write report.md and figures into DIR")
    p.add_argument("--self-holdout", choices=("split", "loro"), default="split",
                   help="without --holdout: a stratified split (default) or leave-one-run-out")
    p.add_argument("--effects", metavar="A,B,...", help="effects to try (default: all five; 'none' for none)")
    p.add_argument("--calibrations", metavar="K,L,...",
                   help="nominal values that may be refitted (default: all six; 'none' for none)")
    p.add_argument("--max-components", type=int, default=3, metavar="N",
                   help="largest number of components of a compound explanation, 1-3 (default 3)")
    p.add_argument("--quick", action="store_true", help="smaller fit budget (faster, less thorough)")
    p.add_argument("--workers", type=int, metavar="N", help="fit processes (default: up to 2)")
    p.add_argument("--quiet", "--no-progress", dest="no_progress", action="store_true",
                   help="no progress output (a bar on a terminal, a few lines otherwise)")
    p.set_defaults(func=cmd_diagnose, memory_hint=HINT)
    return p


def cmd_diagnose(a: argparse.Namespace) -> int:
    from ..diagnosis import fit
    from ..diagnosis.core import run_diagnosis

    effects = _list(getattr(a, "effects", None))
    calibrations = _list(getattr(a, "calibrations", None))
    workers = getattr(a, "workers", None)
    if workers is not None and workers < 1:
        raise InputError(f"--workers must be at least 1, got {workers}")
    result = run_diagnosis(a.runs, plant=getattr(a, "plant", "paper"), holdout=getattr(a, "holdout", None),
                           json_out=getattr(a, "json", None), report_dir=getattr(a, "report", None),
                           progress=not getattr(a, "no_progress", False), workers=workers,
                           budget=fit.QUICK if getattr(a, "quick", False) else None,
                           self_holdout=getattr(a, "self_holdout", "split"), effects=effects,
                           calibrations=calibrations, export_plant=getattr(a, "export_plant", None),
                           max_components=getattr(a, "max_components", 3))
    print(format_result(result))
    if getattr(a, "json", None):
        print(f"wrote {a.json}")
    if getattr(a, "export_plant", None):
        print(f"wrote {a.export_plant}")
    if getattr(a, "report", None):
        print(f"wrote {a.report}/report.md")
    return 0


def _list(text):
    if text is None or not isinstance(text, str):
        return text
    items = [e.strip() for e in text.split(",") if e.strip()]
    return [] if items == ["none"] else items


def format_result(result: dict) -> str:
    v = result["verdict"]
    lines = [result["line"], "",
             f"where: {result['where']['summary']}",
             f"verdict: {v['effect']} ({v['explained']})  held-out gap {v['gap_before_db']:.3f} -> "
             f"{v['gap_after_db']:.3f} dB (noise floor {v['noise_floor_db']:.3f} dB, threshold "
             f"{v['threshold_db']:.3f} dB)",
             f"held out: {result['holdout_method']}"]
    for i, c in enumerate(v["components"], 1):
        pars = ", ".join(f"{k}={val:.4g}" for k, val in c["params"].items())
        lines.append(f"  {i}. {c['kind']:<11} {c['name']}{'' if c['form'] in ('template', 'value') else '/' + c['form']}"
                     f"  held-out gap {c['holdout_gap_db']:.3f} dB  {pars}")
    lines += ["", f"{'candidate':<18} {'kind':<11} {'fit gap dB':>10} {'held-out dB':>11}  parameters"]
    for c in result["candidates"]:
        pars = ", ".join(f"{k}={val:.4g}" for k, val in c["params"].items())
        lines.append(f"{c['effect']:<18} {c['kind']:<11} {c['fit_gap_db']:>10.3f} {c['holdout_gap_db']:>11.3f}  {pars}")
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
    from .runner import run_command

    return run_command(build_parser().parse_args(argv))


#: The command's handler under the name every command module uses.
run = cmd_diagnose

"""The ``seat-env`` parser: every command module's ``add_parser``, and :func:`main`."""

from __future__ import annotations

import argparse
import sys
from typing import Sequence

from . import (bench, benchmark, calibrate, demo, diagnose, evaluate, export_policy, fit_damper, replay, simulate,
               sweep, train)
from .runner import PROG, interrupted, run_command

#: The commands, in the order ``seat-env --help`` lists them.
COMMANDS = (simulate, replay, benchmark, evaluate, bench, calibrate, train, diagnose, fit_damper, sweep,
            export_policy, demo)


class Parser(argparse.ArgumentParser):
    """argparse, with usage errors on one line (and a pointer to --help)."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    from .. import __version__

    ap = Parser(prog=PROG, description="Semi-active MR-damper seat suspension: "
                                       "simulate, replay, benchmark, evaluate, train, diagnose.")
    ap.add_argument("--version", action="version", version=f"{PROG} {__version__}")
    sub = ap.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)
    sub.required = True
    for command in COMMANDS:
        command.add_parser(sub)
    return ap


def main(argv: Sequence[str] | None = None) -> int:
    """``seat-env`` with ``argv`` (default: the process's arguments); the exit code."""
    try:
        args = build_parser().parse_args(argv)
    except KeyboardInterrupt:
        return interrupted()
    return run_command(args)


if __name__ == "__main__":
    sys.exit(main())

"""``seat-env bench speed|accuracy``: a deprecated alias of ``seat-env benchmark speed|accuracy``.

It warns on stderr in one line, then runs the benchmark (its removal: ``CHANGELOG.md``, "Deprecated").
"""

from __future__ import annotations

import argparse
import sys

from . import benchmark
from . import options as o


def add_parser(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser("bench", help="deprecated: use seat-env benchmark speed|accuracy",
                              description="Deprecated spelling of seat-env benchmark speed|accuracy (goes in the "
                                          "next release).")
    p.add_argument("which", choices=("speed", "accuracy"))
    p.add_argument("--quick", action="store_true", help="(speed) shorter timing windows")
    o.add_duration(p, "(accuracy) seconds per run (default 30)")
    o.add_json(p)
    o.add_quiet(p, "(accuracy) no progress output")
    p.set_defaults(func=run, memory_hint=benchmark.HINT)
    return p


def run(a: argparse.Namespace) -> int:
    print(f"seat-env: warning: 'seat-env bench {a.which}' is deprecated and goes in the next release; "
          f"use 'seat-env benchmark {a.which}'", file=sys.stderr, flush=True)
    return benchmark.run(a)

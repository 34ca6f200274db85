"""Sim-to-real diagnosis (spec ``diagnosis.md``): locate the gap between the
model and measured runs (or summary-level criteria), fit the candidate
effects of :mod:`seat_env.plant.effects`, rank them on held-out data and say
which one, if any, explains the gap beyond measurement noise.

Entry points: :func:`run_diagnosis` (library) and
:func:`seat_env.diagnosis.cli.add_parser` / :func:`seat_env.diagnosis.cli.cmd_diagnose`
(``seat-env diagnose``). Importing this package is cheap; numba and scipy load
with the first diagnosis.
"""

from __future__ import annotations

import importlib

__all__ = ["run_diagnosis", "SCHEMA", "add_parser", "cmd_diagnose"]

_LAZY = {"run_diagnosis": "core", "SCHEMA": "core", "add_parser": "cli", "cmd_diagnose": "cli"}


def __getattr__(name: str):
    if name in _LAZY:
        return getattr(importlib.import_module(f"{__name__}.{_LAZY[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

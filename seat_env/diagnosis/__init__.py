"""Sim-to-real diagnosis (spec ``diagnosis.md``): locate the gap between the
model and measured runs (or summary-level criteria), explain the whole of it
with the effects of :mod:`seat_env.plant.effects` and refitted nominal values
(one or several at once, judged on held-out data against the measurement's
noise), and write the corrected plant as a file.

Entry points: :func:`run_diagnosis` (library) and ``seat-env diagnose``
(:mod:`seat_env.cli.diagnose`). Importing this package is cheap; numba and scipy load
with the first diagnosis.
"""

from __future__ import annotations

import importlib

__all__ = ["run_diagnosis", "SCHEMA"]

_LAZY = {"run_diagnosis": "core", "SCHEMA": "core"}


def __getattr__(name: str):
    if name in _LAZY:
        return getattr(importlib.import_module(f"{__name__}.{_LAZY[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

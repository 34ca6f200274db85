"""``seat-env sweep``: seed / hyper-parameter sweeps of train on Ray Tune.

The command's options and handler live with the sweep driver
(:func:`seat_env.sweep.driver.add_parser`, ``cmd_sweep``); this module wires them
into ``seat-env`` like every other command.
"""

from __future__ import annotations


def add_parser(subparsers) -> None:
    from ..sweep.driver import add_parser as add_sweep

    add_sweep(subparsers)

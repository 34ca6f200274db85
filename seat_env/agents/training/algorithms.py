"""The algorithms ``seat-env train --algo`` knows, by name."""

from __future__ import annotations

from seat_env.errors import InputError

from . import ppo, sac, td3
from .algorithm import Algorithm

ALGORITHMS: dict[str, Algorithm] = {m.ALGORITHM.name: m.ALGORITHM for m in (ppo, sac, td3)}
ALGOS = tuple(ALGORITHMS)


def algorithm(name: str) -> Algorithm:
    try:
        return ALGORITHMS[name]
    except KeyError:
        raise InputError(f"unknown algorithm {name!r} (use {', '.join(ALGOS)})") from None

"""seat-env: a semi-active seat suspension with an MR damper for control and RL.

Importing the package is cheap: numba, matplotlib and torch load only when the
parts that need them are used. It registers ``SeatSuspension-v0`` with Gymnasium
(:mod:`seat_env.registration`); from another project make the env either way::

    import gymnasium as gym
    env = gym.make("seat_env:SeatSuspension-v0")   # Gymnasium imports seat_env

    import seat_env
    gym.register_envs(seat_env)
    env = gym.make("SeatSuspension-v0")            # or gym.make_vec(..., num_envs=N)

Nothing runs at interpreter start: without one of these imports Gymnasium does
not know the env.
"""

from __future__ import annotations

import importlib

__version__ = "0.2.3"

_LAZY = {
    "PlantParams": "seat_env.params",
    "load_params": "seat_env.presets",
    "SeatSuspensionEnv": "seat_env.env",
    "SeatSuspensionVectorEnv": "seat_env.vector",
    "simulate": "seat_env.simulate",
    "replay": "seat_env.simulate",
    "MeasuredRun": "seat_env.runs",
    "read_run": "seat_env.runs",
    "write_run": "seat_env.runs",
    "white_noise": "seat_env.excitation",
    "tfe": "seat_env.metrics",
    "s_tx_mm": "seat_env.metrics",
}

__all__ = sorted(_LAZY) + ["__version__"]


def __getattr__(name: str):
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'seat_env' has no attribute {name!r}")


try:
    from .registration import register_envs as _register_envs

    _register_envs()
except ImportError:  # gymnasium absent: the library parts still work
    pass

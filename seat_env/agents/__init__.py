"""Controllers for ``SeatSuspension-v0``: classical agents, learned policies, training and evaluation.

Every agent maps an observation (:mod:`seat_env.sensors`) to an action in volts
and reads its settings from the *model* preset it is given, never from the
plant it controls.

==========================  ====================================================
module                      what it holds
==========================  ====================================================
``base``                    the :class:`Agent` interface
``constant``, ``skyhook``,  the classical agents (constant voltage, the paper's
``guard``                   sky-hook, the stroke guard)
``laws``                    the stateful laws of :mod:`seat_env.laws` (ADD,
                            SH-ADD, groundhook, hybrid, clipped-optimal LQG, MPC)
``policy``                  a trained SB3 policy (read as tensors only) and an
                            exported ONNX policy as agents
``registry``                :func:`load_agent`: an agent by name or file
``evaluate``                recorded episodes: TFE, s_tx, mean reward
``training``                ``seat-env train`` (Stable-Baselines3)
``export``                  ``seat-env export-policy`` (ONNX + policy.json)
``model_card``              the model card beside a shipped policy
``pretrained/``             the shipped policies and their model cards
==========================  ====================================================
"""

from __future__ import annotations

import importlib
from pathlib import Path

#: Folder of the shipped policies (``best.zip``, ``robust.zip``) and their model cards.
PRETRAINED = Path(__file__).resolve().parent / "pretrained"

_LAZY = {"Agent": "base", "ConstantVoltageAgent": "constant", "SkyHookAgent": "skyhook",
         "StrokeGuardAgent": "guard", "load_agent": "registry", "LawAgent": "laws", "ADDAgent": "laws",
         "SHADDAgent": "laws", "GroundhookAgent": "laws", "HybridAgent": "laws", "ClippedOptimalAgent": "laws",
         "MPCAgent": "laws"}

__all__ = ["PRETRAINED", *_LAZY]


def __getattr__(name: str):
    """The agent classes and :func:`load_agent`, imported on first use (numba loads
    with the classical agents' controllers, not with this package)."""
    if name in _LAZY:
        return getattr(importlib.import_module(f"{__name__}.{_LAZY[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

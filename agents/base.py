"""The agent interface and loading an agent by name or file."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from seat_env.errors import InputError


class Agent:
    """Maps an observation to an action (volts). ``predict`` mirrors SB3's
    signature so evaluation code treats classical agents and learned policies alike."""

    name = "agent"
    #: the control law this agent is (seat_env.simulate.Controller), if any
    controller = None

    def act(self, obs: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def predict(self, obs, state=None, episode_start=None, deterministic: bool = True):
        obs = np.asarray(obs)
        if obs.ndim == 2:
            return np.stack([self.act(o) for o in obs]), None
        return self.act(obs), None

    def describe(self) -> dict[str, Any]:
        return {"agent": self.name}


def load_agent(spec: str, params=None, **settings) -> Agent:
    """``constant``, ``skyhook``, ``guard`` (settings as keyword arguments, defaults
    from the model preset ``params``), a law of :mod:`agents.laws` (``add``, ``sh-add``,
    ``groundhook``, ``hybrid``, ``lqg``, ``mpc``, settings as ``NAME:key=value,...``),
    the path of an SB3 policy ``.zip`` or of a folder written by ``seat-env export-policy``."""
    from seat_env.params import load_params

    from .constant import ConstantVoltageAgent
    from .guard import StrokeGuardAgent
    from .skyhook import SkyHookAgent

    params = params or load_params("paper")
    settings = {k: v for k, v in settings.items() if v is not None}
    if spec == "constant":
        return ConstantVoltageAgent(settings.get("u", params.u_min), params)
    if spec == "skyhook":
        return SkyHookAgent.from_params(params, g_sky=settings.get("g_sky"))
    if spec == "guard":
        return StrokeGuardAgent.from_params(params, x_guard=settings.get("x_guard", 0.01),
                                            on_skyhook=settings.get("on_skyhook", False),
                                            g_sky=settings.get("g_sky"))
    from .laws import AGENTS, law_agent

    if spec.partition(":")[0] in AGENTS:
        return law_agent(spec, params)
    path = Path(spec)
    if path.is_dir():
        from .policy import OnnxAgent

        return OnnxAgent(path)
    if path.suffix == ".zip":
        if not path.is_file():
            raise InputError(f"{spec}: no such policy file")
        from .policy import PolicyAgent

        return PolicyAgent.load(path)
    raise InputError(f"unknown agent {spec!r} (use constant, skyhook, guard, {', '.join(AGENTS)}, a policy .zip "
                     "or an exported policy folder)")

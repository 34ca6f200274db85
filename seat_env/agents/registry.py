"""Loading an agent by name or file: the one place that knows every agent class.

The registry imports the agents; no agent imports the registry.
"""

from __future__ import annotations

from pathlib import Path

from seat_env.errors import InputError
from seat_env.presets import load_params

from .base import Agent
from .constant import ConstantVoltageAgent
from .guard import StrokeGuardAgent
from .laws import AGENTS, law_agent
from .policy import OnnxAgent, PolicyAgent
from .skyhook import SkyHookAgent


def load_agent(spec: str, params=None, **settings) -> Agent:
    """``constant``, ``skyhook``, ``guard`` (settings as keyword arguments, defaults
    from the model preset ``params``), a law of :mod:`seat_env.agents.laws` (``add``,
    ``sh-add``, ``groundhook``, ``hybrid``, ``lqg``, ``mpc``, settings as
    ``NAME:key=value,...``), the path of an SB3 policy ``.zip`` or of a folder written
    by ``seat-env export-policy``."""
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
    if spec.partition(":")[0] in AGENTS:
        return law_agent(spec, params)
    path = Path(spec)
    if path.is_dir():
        return OnnxAgent(path)
    if path.suffix == ".zip":
        if not path.is_file():
            raise InputError(f"{spec}: no such policy file")
        return PolicyAgent.load(path)
    raise InputError(f"unknown agent {spec!r} (use constant, skyhook, guard, {', '.join(AGENTS)}, a policy .zip "
                     "or an exported policy folder)")

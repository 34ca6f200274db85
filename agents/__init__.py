"""Controllers for ``SeatSuspension-v0``: classical agents, SB3 training and evaluation.

Every agent maps an observation (:mod:`seat_env.sensors`) to an action in volts
and reads its settings from the *model* preset it is given, never from the
plant it controls.
"""

from .base import Agent, load_agent
from .constant import ConstantVoltageAgent
from .guard import StrokeGuardAgent
from .laws import (ADDAgent, ClippedOptimalAgent, GroundhookAgent, HybridAgent, LawAgent, MPCAgent, SHADDAgent)
from .skyhook import SkyHookAgent

__all__ = ["ADDAgent", "Agent", "ClippedOptimalAgent", "ConstantVoltageAgent", "GroundhookAgent", "HybridAgent",
           "LawAgent", "MPCAgent", "SHADDAgent", "SkyHookAgent", "StrokeGuardAgent", "load_agent"]

"""The paper's sky-hook controller (eqs. 6-7) on the seat's sensors."""

from __future__ import annotations

import numpy as np

from seat_env.control import skyhook_u
from seat_env.sensors import OBS
from seat_env.simulate import Controller

from .base import Agent


class SkyHookAgent(Agent):
    """``u = g_sky |v_abs|`` when ``v_abs * v_rel >= 0``, else ``u_min``; clipped to
    ``[u_min, u_max]``. ``v_abs`` is the observation's estimate, not the true velocity."""

    name = "skyhook"

    def __init__(self, g_sky: float, u_min: float, u_max: float):
        self.g_sky, self.u_min, self.u_max = float(g_sky), float(u_min), float(u_max)
        self.controller = Controller("skyhook", g_sky=self.g_sky, u_min=self.u_min, u_max=self.u_max)

    @classmethod
    def from_params(cls, params, g_sky: float | None = None) -> "SkyHookAgent":
        """Settings from the model preset (``g_sky``, ``u_min``, ``u_max``)."""
        return cls(params.g_sky if g_sky is None else g_sky, params.u_min, params.u_max)

    def act(self, obs):
        return np.array([skyhook_u(float(obs[OBS.v_abs]), float(obs[OBS.v_rel]), self.g_sky, self.u_min,
                                   self.u_max)], dtype=np.float32)

    def describe(self):
        return {"agent": "skyhook", "g_sky": self.g_sky, "u_min": self.u_min, "u_max": self.u_max}

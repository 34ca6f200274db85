"""Stroke guard: 0 V (or sky-hook) mid-stroke, full voltage when moving outward
beyond ``x_guard``: it spends damping only where the stroke is about to run out."""

from __future__ import annotations

import numpy as np

from seat_env.control import guard_u, skyhook_u
from seat_env.sensors import OBS
from seat_env.simulate import Controller

from .base import Agent


class StrokeGuardAgent(Agent):
    name = "guard"

    def __init__(self, x_guard: float, u_min: float, u_max: float, on_skyhook: bool = False,
                 g_sky: float = 0.0):
        self.x_guard, self.u_min, self.u_max = float(x_guard), float(u_min), float(u_max)
        self.on_skyhook, self.g_sky = bool(on_skyhook), float(g_sky)
        self.controller = Controller("guard", x_guard=self.x_guard, guard_on_skyhook=self.on_skyhook,
                                     g_sky=self.g_sky, u_min=self.u_min, u_max=self.u_max)

    @classmethod
    def from_params(cls, params, x_guard: float, on_skyhook: bool = False, g_sky: float | None = None):
        return cls(x_guard, params.u_min, params.u_max, on_skyhook, params.g_sky if g_sky is None else g_sky)

    def act(self, obs):
        base = (skyhook_u(float(obs[OBS.v_abs]), float(obs[OBS.v_rel]), self.g_sky, self.u_min, self.u_max)
                if self.on_skyhook else self.u_min)
        return np.array([guard_u(float(obs[OBS.x_rel]), float(obs[OBS.v_rel]), self.x_guard, base, self.u_max)],
                        dtype=np.float32)

    def describe(self):
        return {"agent": "guard", "x_guard": self.x_guard, "on_skyhook": self.on_skyhook,
                "g_sky": self.g_sky if self.on_skyhook else None}

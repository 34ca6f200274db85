"""A constant damper voltage: the passive seat at ``u`` volts."""

from __future__ import annotations

import numpy as np

from seat_env.control import saturate
from seat_env.simulate import Controller

from .base import Agent


class ConstantVoltageAgent(Agent):
    name = "constant"

    def __init__(self, u: float, params):
        self.u_min, self.u_max = params.u_min, params.u_max
        self.u = float(saturate(float(u), self.u_min, self.u_max))
        self._action = np.array([self.u], dtype=np.float32)
        self.controller = Controller("constant", u=self.u)

    def act(self, obs):
        return self._action.copy()

    def describe(self):
        return {"agent": "constant", "u": self.u}

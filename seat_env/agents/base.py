"""The agent interface: an observation in, a damper voltage out."""

from __future__ import annotations

from typing import Any

import numpy as np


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


class ResettingEnv:
    """The env seen through a stateful agent (a law's state, a policy's observation
    history): ``reset`` also resets the agent."""

    def __init__(self, env, agent):
        self._env, self._agent = env, agent

    def reset(self, **kwargs):
        self._agent.reset()
        return self._env.reset(**kwargs)

    def step(self, action):
        return self._env.step(action)

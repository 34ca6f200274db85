"""Stable-Baselines3 over the native vector env (imports SB3; ``seat_env`` itself does not)."""

from __future__ import annotations

from typing import Callable

import gymnasium as gym
import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import VecEnv

from .history import ObsHistory
from .params import PlantParams
from .vector import SeatSuspensionVectorEnv


def _scaled(obs, obs_scale):
    return obs if obs_scale is None else obs / obs_scale


def _volts(actions, n: int, rescale: bool, lo: float, hi: float) -> np.ndarray:
    a = np.asarray(actions, dtype=np.float64).reshape(n, -1)
    if rescale:
        a = lo + (np.clip(a, -1.0, 1.0) + 1.0) * 0.5 * (hi - lo)
    return a


class SB3VecEnv(VecEnv):
    """Stable-Baselines3 ``VecEnv`` over :class:`SeatSuspensionVectorEnv` (same-step
    autoreset, ``terminal_observation`` and ``TimeLimit.truncated`` in the infos).

    ``rescale_actions``: the policy acts in [-1, 1], mapped linearly onto
    [u_min, u_max] volts (SB3's recommendation); the env itself stays in volts.
    ``obs_scale``: observations are divided by it (a fixed, stateless normalisation).
    ``frame_stack``: the policy sees the last that many (scaled) observations,
    oldest first (:class:`seat_env.history.ObsHistory`).
    """

    def __init__(self, venv: SeatSuspensionVectorEnv, rescale_actions: bool = True,
                 obs_scale: np.ndarray | None = None, frame_stack: int = 1):
        from gymnasium.vector import AutoresetMode

        if venv.metadata["autoreset_mode"] is not AutoresetMode.SAME_STEP:
            raise ValueError("SB3VecEnv needs a vector env built with autoreset_mode='same_step'")
        self.venv = venv
        self.rescale = rescale_actions
        self._lo, self._hi = venv.params.u_min, venv.params.u_max
        obs_space = venv.single_observation_space
        self.obs_scale = None if obs_scale is None else np.asarray(obs_scale, dtype=np.float32)
        if self.obs_scale is not None:
            obs_space = gym.spaces.Box(obs_space.low / self.obs_scale, obs_space.high / self.obs_scale,
                                       dtype=np.float32)
        self.frames = ObsHistory(frame_stack)
        if self.frames.n > 1:
            obs_space = gym.spaces.Box(np.tile(obs_space.low, self.frames.n), np.tile(obs_space.high, self.frames.n),
                                       dtype=np.float32)
        act_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32) if rescale_actions else venv.single_action_space
        super().__init__(venv.num_envs, obs_space, act_space)
        self._actions = np.zeros((venv.num_envs, 1))
        self._seed: int | None = None

    def scale_obs(self, obs):
        """Observations as the policy sees them (divided by ``obs_scale``), before stacking."""
        return _scaled(obs, self.obs_scale)

    def volts(self, actions) -> np.ndarray:
        """The policy's actions in volts (``(N, 1)`` float64)."""
        return _volts(actions, self.num_envs, self.rescale, self._lo, self._hi)

    def reset(self):
        obs, _ = self.venv.reset(seed=self._seed)
        self._seed = None
        self.frames.clear()
        return self.frames.push(self.scale_obs(obs))

    def step_async(self, actions):
        self._actions = self.volts(actions)

    def step_wait(self):
        obs, rew, term, trunc, info = self.venv.step(self._actions)
        dones = term | trunc
        infos = [{"reward_wd": float(info["reward_wd"][i]), "reward_stop": float(info["reward_stop"][i]),
                  "stop_contact": bool(info["stop_contact"][i])} for i in range(self.num_envs)]
        done_rows = np.flatnonzero(dones)
        obs = self.scale_obs(obs)
        if done_rows.size:
            last = obs.copy()
            last[done_rows] = self.scale_obs(info["final_obs"][done_rows])
            stacked = self.frames.push(last)
            for i in done_rows:
                infos[i]["terminal_observation"] = stacked[i]
                infos[i]["TimeLimit.truncated"] = bool(trunc[i] and not term[i])
            self.frames.restart(done_rows, obs)
            stacked = self.frames.stacked() if self.frames.n > 1 else obs
        else:
            stacked = self.frames.push(obs)
        return stacked, rew.astype(np.float32), dones, infos

    def seed(self, seed=None):
        self._seed = seed
        return [None if seed is None else seed + i for i in range(self.num_envs)]

    def close(self):
        self.venv.close()

    def get_attr(self, attr_name, indices=None):
        """An attribute of the env settings (or of the vector env), the same for every env."""
        source = self.venv.settings if hasattr(self.venv.settings, attr_name) else self.venv
        return [getattr(source, attr_name) for _ in self._indices(indices)]

    def set_attr(self, attr_name, value, indices=None):
        raise AttributeError("SB3VecEnv: attributes of the batched env cannot be set per env")

    def env_method(self, method_name, *method_args, indices=None, **method_kwargs):
        raise AttributeError("SB3VecEnv: env methods cannot be called per env")

    def env_is_wrapped(self, wrapper_class, indices=None):
        return [False for _ in self._indices(indices)]

    def _indices(self, indices):
        if indices is None:
            return range(self.num_envs)
        return [indices] if isinstance(indices, int) else indices


def make_sb3_vec_env(num_envs: int, seed: int | None = None, rescale_actions: bool = True,
                     obs_scale=None, frame_stack: int = 1, **env_kwargs) -> SB3VecEnv:
    venv = SeatSuspensionVectorEnv(num_envs, autoreset_mode="same_step", **env_kwargs)
    vec = SB3VecEnv(venv, rescale_actions=rescale_actions, obs_scale=obs_scale, frame_stack=frame_stack)
    vec.seed(seed)
    return vec


def sb3_policy(model, params: PlantParams, rescale_actions: bool = True, obs_scale=None,
               frame_stack: int = 1) -> Callable[[np.ndarray], np.ndarray]:
    """The deterministic policy of an SB3 ``model`` as a function of the vector env's
    observations to volts, seen through what :class:`SB3VecEnv` trained it on (the
    same observation scaling, frame stack and action mapping onto
    ``[params.u_min, params.u_max]``); for :func:`seat_env.evaluation.evaluate_batch`."""
    scale = None if obs_scale is None else np.asarray(obs_scale, dtype=np.float32)
    frames = ObsHistory(int(frame_stack))

    def policy(obs: np.ndarray) -> np.ndarray:
        act, _ = model.predict(frames.push(_scaled(obs, scale)), deterministic=True)
        return _volts(act, obs.shape[0], rescale_actions, params.u_min, params.u_max)

    return policy

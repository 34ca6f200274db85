"""A native batched ``SeatSuspension-v0``: N plants stepped in one jitted call.

``gymnasium.make_vec("SeatSuspension-v0", num_envs=N)`` builds
:class:`SeatSuspensionVectorEnv` (registered as the ``vector_entry_point``).
Sub-env ``i`` behaves exactly as a single env seeded with ``seed + i``: the same
episode draws (:meth:`SeatSuspensionEnv.draw_episode`), the same excitation, the
same kernel, step for step. :class:`SB3VecEnv` adapts it to Stable-Baselines3.
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from .env import SeatSuspensionEnv
from .errors import InputError
from .excitation import white_noise_batch
from .memory import VECTOR_BYTES_PER_SAMPLE, check_memory
from .plant import kernel as K
from .rewards import WdReward
from .sensors import NO
from .simulate import (E_U_PREV, FL_CLIPPED, FL_CONTACT, FL_TERMINATED, FL_TRUNCATED, NFL, NRES, RES_R,
                       RES_R_STOP, RES_R_WD, RES_S_TX, RES_U, W_E, W_OBS, W_P, W_S, W_SOS, W_ST, W_WD_SCALE,
                       compiled_for, env_reset, steal_counters, vector_step, vector_step_serial,
                       workspace_size)

_NO_REC = np.zeros((0, K.NR + 1))
#: From this many sub-envs on, a step runs in numba threads.
PARALLEL_MIN_ENVS = 32
_MODES = {"next_step": AutoresetMode.NEXT_STEP, "nextstep": AutoresetMode.NEXT_STEP,
          "same_step": AutoresetMode.SAME_STEP, "samestep": AutoresetMode.SAME_STEP}


class SeatSuspensionVectorEnv(VectorEnv):
    """``num_envs`` seat suspensions in one batch; every keyword of
    :class:`~seat_env.env.SeatSuspensionEnv` applies to all of them.

    ``autoreset_mode``: ``"next_step"`` (Gymnasium's default: the step after an
    episode ends resets that sub-env and ignores its action) or ``"same_step"``
    (reset at once; the last observation is in ``info["final_obs"]``).
    ``max_episode_steps`` (from the registration) truncates episodes as
    Gymnasium's ``TimeLimit`` does for the single env.
    """

    def __init__(self, num_envs: int = 1, autoreset_mode: str | AutoresetMode = AutoresetMode.NEXT_STEP,
                 max_episode_steps: int | None = None, **env_kwargs: Any):
        if not (isinstance(num_envs, (int, np.integer)) and num_envs >= 1):
            raise InputError(f"num_envs must be a positive integer, got {num_envs!r}")
        env_kwargs.pop("render_mode", None)
        if env_kwargs.get("record"):
            raise InputError("the vector env does not record trajectories (use SeatSuspensionEnv(record=True))")
        self.template = SeatSuspensionEnv(**env_kwargs)
        mode = _MODES.get(str(autoreset_mode).lower()) if not isinstance(autoreset_mode, AutoresetMode) \
            else autoreset_mode
        if mode not in (AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP):
            raise InputError(f"autoreset_mode {autoreset_mode!r} is not supported (next_step or same_step)")
        self.metadata = {"autoreset_mode": mode, "render_modes": []}
        self.num_envs = int(num_envs)
        t = self.template
        self.single_observation_space = t.observation_space
        self.single_action_space = t.action_space
        self.observation_space = batch_space(t.observation_space, self.num_envs)
        self.action_space = batch_space(t.action_space, self.num_envs)
        self.params = t.params
        self._wdr = type(t.reward_fn) is WdReward
        n = self.num_envs
        check_memory(n * t.n_samples * VECTOR_BYTES_PER_SAMPLE,
                     f"SeatSuspension-v0 vector env: {n} envs x {t.episode_s:g} s episodes",
                     "use fewer envs (--n-envs) or a shorter episode_s")
        ws = t._W.size
        self._state_len = ws - W_S
        assert ws == workspace_size(self._state_len)
        self._W = np.tile(t._W, (n, 1))
        self._a_base = np.zeros((n, t.n_samples))
        self._out = np.zeros((n, NO), dtype=np.float32)
        self._u = np.zeros(n)
        self._steps_left = np.zeros(n, dtype=np.int64)
        self._autoreset = np.zeros(n, dtype=bool)
        self._any_autoreset = False
        self._rngs: list[np.random.Generator] = [seeding.np_random(None)[0] for _ in range(n)]
        self.load_kg = np.zeros(n)
        self.rms_ms2 = np.zeros(n)
        #: the current episode's randomised plant values per sub-env (seat_env.randomize)
        self.draws = {k: np.full(n, np.nan) for k in t.randomization.keys()}
        self._wd_scale = np.ones(n)
        self._steps_per_episode = (t.n_samples - 1) // t.samples_per_step
        every = np.ones(n, dtype=bool)
        every.flags.writeable = False
        self._info_masks = {f"_{k}": every for k in
                            ("reward_wd", "reward_stop", "u_applied", "u_clipped", "stop_contact", "s_tx_mm")}
        if max_episode_steps is not None:
            self._steps_per_episode = min(self._steps_per_episode, int(max_episode_steps))
        self._next_step = mode is AutoresetMode.NEXT_STEP
        self._taken = steal_counters()
        kernel = vector_step if n >= PARALLEL_MIN_ENVS else vector_step_serial
        self._step_kernel = compiled_for(kernel, *self._step_args(*self._new_results()))

    def _new_results(self) -> tuple[np.ndarray, np.ndarray]:
        return np.empty((NRES, self.num_envs)), np.empty((NFL, self.num_envs), dtype=bool)

    def _step_args(self, res: np.ndarray, flags: np.ndarray) -> tuple:
        return (self._W, self._a_base, self._out, self._u, self._autoreset, self._steps_left, self._next_step,
                res, flags, self._taken)

    # ------------------------------------------------------------------ resets
    def _reset_rows(self, rows: np.ndarray, options: dict | None) -> None:
        t = self.template
        eps = [t.draw_episode(self._rngs[i], options) for i in rows]
        noise_rows = [j for j, ep in enumerate(eps) if ep.a_base is None]
        if noise_rows:
            every_row = len(noise_rows) == self.num_envs  # then rows is 0..N-1: straight into a_base
            a = white_noise_batch([eps[j].rms_ms2 for j in noise_rows], t.n_samples / t.sample_hz, t.sample_hz,
                                  [eps[j].excitation_seed for j in noise_rows], band_hz=t.band_hz,
                                  out=self._a_base if every_row else None)
            if not every_row:
                for k, j in enumerate(noise_rows):
                    self._a_base[rows[j]] = a[k]
        for j, ep in enumerate(eps):
            i = rows[j]
            if ep.a_base is not None:
                if ep.a_base.size != t.n_samples:
                    raise InputError(f"reset: a_base must have {t.n_samples} samples in the vector env")
                self._a_base[i] = ep.a_base
            self._W[i, W_P:W_SOS] = K.pack(t.plant_for(ep), ep.load_kg)
            for k, v in (ep.draws or {}).items():
                self.draws[k][i] = v
            env_reset(self._W[i], self._a_base[i], self._out[i], _NO_REC)
            self.load_kg[i], self.rms_ms2[i] = ep.load_kg, ep.rms_ms2
            self._wd_scale[i] = self._W[i, W_WD_SCALE] = t.wd_scale_for(self._a_base[i])
        self._steps_left[rows] = self._steps_per_episode
        self._autoreset[rows] = False
        self._any_autoreset = bool(self._autoreset.any())

    def reset(self, *, seed: int | Sequence[int] | None = None, options: dict | None = None):
        options = dict(options or {})
        mask = options.pop("reset_mask", None)
        rows = np.arange(self.num_envs) if mask is None else np.flatnonzero(np.asarray(mask, dtype=bool))
        if seed is not None:
            seeds = [seed + i for i in range(self.num_envs)] if isinstance(seed, (int, np.integer)) else list(seed)
            if len(seeds) != self.num_envs:
                raise InputError(f"reset: {len(seeds)} seeds for {self.num_envs} envs")
            for i in rows:
                self._rngs[i], _ = seeding.np_random(int(seeds[i]))
        self._reset_rows(rows, options)
        info = {"load_kg": self.load_kg.copy(), "rms_ms2": self.rms_ms2.copy()}
        if self.draws:
            info["randomized"] = {k: v.copy() for k, v in self.draws.items()}
        return self._out.copy(), info

    # ------------------------------------------------------------------ steps
    def step(self, actions):
        n = self.num_envs
        try:
            self._u[:] = np.reshape(actions, n)
        except (TypeError, ValueError):
            raise ValueError(f"SeatSuspension-v0 vector step: actions must be {n} voltages in V "
                             f"(shape ({n}, 1)), got {np.shape(actions)}") from None
        reset_rows = np.flatnonzero(self._autoreset) if self._any_autoreset else None
        res, flags = self._new_results()  # fresh arrays: the returned columns are their rows
        bad, ends = self._step_kernel(*self._step_args(res, flags))
        if bad >= 0:
            raise ValueError(f"SeatSuspension-v0 vector step: action of env {bad} is NaN")
        self._any_autoreset = self._next_step and ends > 0
        rewards, truncated = res[RES_R], flags[FL_TRUNCATED]
        infos: dict[str, Any] = {
            "reward_wd": res[RES_R_WD], "reward_stop": res[RES_R_STOP], "u_applied": res[RES_U],
            "u_clipped": flags[FL_CLIPPED], "stop_contact": flags[FL_CONTACT], "s_tx_mm": res[RES_S_TX],
            **self._info_masks}
        if not self._wdr:
            self._custom_rewards(rewards, infos)
        if reset_rows is not None:
            self._reset_rows(reset_rows, None)
            res[RES_U, reset_rows] = self._W[reset_rows, W_E + E_U_PREV]  # the voltage it now rests at
            if not self._wdr:
                for r in (rewards, infos["reward_wd"], infos["reward_stop"]):
                    r[reset_rows] = 0.0
        obs = self._out.copy()
        if ends and not self._next_step:
            rows = np.flatnonzero(truncated)
            infos["final_obs"] = obs.copy()
            infos["_final_obs"] = truncated.copy()
            self._reset_rows(rows, None)
            obs[rows] = self._out[rows]
        return obs, rewards, flags[FL_TERMINATED], truncated, infos

    def _custom_rewards(self, rewards: np.ndarray, infos: dict) -> None:
        """The env's own reward function (not the default WdReward) on each sub-env's step books."""
        st = self._W[:, W_ST:W_OBS]
        rwd = [self.template.reward_fn(row.tolist(), sc) for row, sc in zip(st, self._wd_scale)]
        for dst, col in zip((rewards, infos["reward_wd"], infos["reward_stop"]), zip(*rwd)):
            dst[:] = col

    def close_extras(self, **kwargs):
        pass

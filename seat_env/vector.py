"""A native batched ``SeatSuspension-v0``: N plants stepped in one jitted call.

``gymnasium.make_vec("SeatSuspension-v0", num_envs=N)`` builds
:class:`SeatSuspensionVectorEnv` (registered as the ``vector_entry_point``).
Sub-env ``i`` behaves exactly as a single env seeded with ``seed + i``: the same
episode draws (:meth:`EnvSettings.draw_episode`), the same excitation, the same
kernel, step for step. :class:`seat_env.sb3.SB3VecEnv` adapts it to Stable-Baselines3.
"""

from __future__ import annotations

from typing import Any, Callable, Sequence

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from . import metrics
from .env_settings import EnvSettings
from .errors import InputError, UnstablePlantError
from .memory import VECTOR_BYTES_PER_SAMPLE, check_memory
from .plant import kernel as K
from .sensors import OBS, OBS_LIMITS
from .simulate import (LOOP_STATE, RECORD, VECTOR_FLAG, VECTOR_RESULT, WORKSPACE, EpisodeStatistics, compiled_for,
                       env_reset, episode_statistics, steal_counters, vector_step, vector_step_serial)

_NO_REC = np.zeros((0, RECORD.size))
#: From this many sub-envs on, a step runs in numba threads.
PARALLEL_MIN_ENVS = 32
_MODES = {"next_step": AutoresetMode.NEXT_STEP, "nextstep": AutoresetMode.NEXT_STEP,
          "same_step": AutoresetMode.SAME_STEP, "samestep": AutoresetMode.SAME_STEP}
_INFO_KEYS = ("reward_wd", "reward_stop", "u_applied", "u_clipped", "stop_contact", "s_tx_mm")


def _autoreset_mode(mode: str | AutoresetMode) -> AutoresetMode:
    found = _MODES.get(str(mode).lower()) if not isinstance(mode, AutoresetMode) else mode
    if found not in (AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP):
        raise InputError(f"autoreset_mode {mode!r} is not supported (next_step or same_step)")
    return found


class SeatSuspensionVectorEnv(VectorEnv):
    """``num_envs`` seat suspensions in one batch; every keyword of
    :class:`~seat_env.env.SeatSuspensionEnv` applies to all of them (or pass
    validated ``settings``, :class:`~seat_env.env_settings.EnvSettings`).

    ``autoreset_mode``: ``"next_step"`` (Gymnasium's default: the step after an
    episode ends resets that sub-env and ignores its action) or ``"same_step"``
    (reset at once; the last observation is in ``info["final_obs"]``).
    ``max_episode_steps`` (from the registration) truncates episodes as
    Gymnasium's ``TimeLimit`` does for the single env.
    :meth:`episode_statistics` gives each sub-env's TFE, stroke and stop contacts
    so far.
    """

    def __init__(self, num_envs: int = 1, autoreset_mode: str | AutoresetMode = AutoresetMode.NEXT_STEP,
                 max_episode_steps: int | None = None, settings: EnvSettings | None = None, **env_kwargs: Any):
        if not (isinstance(num_envs, (int, np.integer)) and num_envs >= 1):
            raise InputError(f"num_envs must be a positive integer, got {num_envs!r}")
        if settings is not None and env_kwargs:
            raise InputError(f"give the vector env settings or keywords, not both (got {', '.join(env_kwargs)})")
        self.settings = settings if settings is not None else EnvSettings.for_vector(**env_kwargs)
        s = self.settings
        s.check_memory(False)
        mode = _autoreset_mode(autoreset_mode)
        self.metadata = {"autoreset_mode": mode, "render_modes": []}
        self.num_envs = n = int(num_envs)
        self._spaces(s)
        self.params = s.params
        self._wdr = s.reward_in_kernel
        check_memory(n * s.n_samples * VECTOR_BYTES_PER_SAMPLE,
                     f"SeatSuspension-v0 vector env: {n} envs x {s.episode_s:g} s episodes",
                     "use fewer envs (--n-envs) or a shorter episode_s")
        self._W = np.tile(s.new_workspace(), (n, 1))
        self._a_base = np.zeros((n, s.n_samples))
        self._out = np.zeros((n, OBS.size), dtype=np.float32)
        self._u = np.zeros(n)
        self._steps_left = np.zeros(n, dtype=np.int64)
        self._autoreset = np.zeros(n, dtype=bool)
        self._any_autoreset = False
        self._rngs: list[np.random.Generator] = [seeding.np_random(None)[0] for _ in range(n)]
        self.load_kg = np.zeros(n)
        self.rms_ms2 = np.zeros(n)
        #: the current episode's randomised plant values per sub-env (seat_env.randomize)
        self.draws = {k: np.full(n, np.nan) for k in s.randomization.keys()}
        self._wd_scale = np.ones(n)
        self._wd_rms_base = np.full(n, np.nan)
        self._steps_per_episode = s.steps_per_episode
        if max_episode_steps is not None:
            self._steps_per_episode = min(self._steps_per_episode, int(max_episode_steps))
        every = np.ones(n, dtype=bool)
        every.flags.writeable = False
        self._info_masks = {f"_{k}": every for k in _INFO_KEYS}
        self._next_step = mode is AutoresetMode.NEXT_STEP
        self._taken = steal_counters()
        kernel = vector_step if n >= PARALLEL_MIN_ENVS else vector_step_serial
        self._step_kernel = compiled_for(kernel, *self._step_args(*self._new_results()))

    def _spaces(self, s: EnvSettings) -> None:
        p = s.params
        hi = np.array(OBS_LIMITS, dtype=np.float32)
        self.single_observation_space = spaces.Box(-hi, hi, dtype=np.float32)
        self.single_action_space = spaces.Box(np.float32(p.u_min), np.float32(p.u_max), (1,), np.float32)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)

    def _new_results(self) -> tuple[np.ndarray, np.ndarray]:
        return np.empty((VECTOR_RESULT.size, self.num_envs)), np.empty((VECTOR_FLAG.size, self.num_envs), dtype=bool)

    def _step_args(self, res: np.ndarray, flags: np.ndarray) -> tuple:
        return (self._W, self._a_base, self._out, self._u, self._autoreset, self._steps_left, self._next_step,
                res, flags, self._taken)

    @property
    def steps_per_episode(self) -> int:
        """Control steps of every sub-env's episode."""
        return self._steps_per_episode

    # ------------------------------------------------------------------ resets
    def _reset_rows(self, rows: np.ndarray, options: dict | None) -> None:
        s = self.settings
        eps = [s.draw_episode(self._rngs[i], options) for i in rows]
        noise_rows = [j for j, ep in enumerate(eps) if ep.a_base is None]
        if noise_rows:
            every_row = len(noise_rows) == self.num_envs  # then rows is 0..N-1: straight into a_base
            a = s.noise([eps[j].rms_ms2 for j in noise_rows], [eps[j].excitation_seed for j in noise_rows],
                        out=self._a_base if every_row else None)
            if not every_row:
                for k, j in enumerate(noise_rows):
                    self._a_base[rows[j]] = a[k]
        for j, ep in enumerate(eps):
            i = rows[j]
            if ep.a_base is not None:
                if ep.a_base.size != s.n_samples:
                    raise InputError(f"reset: a_base must have {s.n_samples} samples in the vector env")
                self._a_base[i] = ep.a_base
            try:
                self._W[i, WORKSPACE.slice("params")] = K.pack(s.plant_for(ep), ep.load_kg)
            except ValueError as exc:  # as the single env refuses it
                raise InputError(f"reset: {exc}") from None
            for k, v in (ep.draws or {}).items():
                self.draws[k][i] = v
            env_reset(self._W[i], self._a_base[i], self._out[i], _NO_REC)
            self.load_kg[i], self.rms_ms2[i] = ep.load_kg, ep.rms_ms2
            self._wd_scale[i] = self._W[i, WORKSPACE.wd_scale] = s.wd_scale_for(self._a_base[i])
        self._wd_rms_base[rows] = np.nan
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
        rewards, truncated = res[VECTOR_RESULT.reward], flags[VECTOR_FLAG.truncated]
        infos: dict[str, Any] = {
            "reward_wd": res[VECTOR_RESULT.reward_wd], "reward_stop": res[VECTOR_RESULT.reward_stop],
            "u_applied": res[VECTOR_RESULT.u_applied], "u_clipped": flags[VECTOR_FLAG.u_clipped],
            "stop_contact": flags[VECTOR_FLAG.stop_contact], "s_tx_mm": res[VECTOR_RESULT.s_tx_mm],
            **self._info_masks}
        if not self._wdr:
            self._custom_rewards(rewards, infos)
        if not np.isfinite(rewards).all():
            self._refuse_unstable(rewards)
        if reset_rows is not None:
            self._reset_rows(reset_rows, None)
            # the voltage a reset sub-env now rests at
            res[VECTOR_RESULT.u_applied, reset_rows] = self._W[reset_rows, WORKSPACE.loop_state + LOOP_STATE.u_prev]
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
        return obs, rewards, flags[VECTOR_FLAG.terminated], truncated, infos

    def _refuse_unstable(self, rewards: np.ndarray) -> None:
        """A sub-env whose state became non-finite ends the run in one line, as the single env does."""
        i = int(np.flatnonzero(~np.isfinite(rewards))[0])
        t = self._W[i, WORKSPACE.sample_index] * self.settings.Ts
        raise UnstablePlantError(f"SeatSuspension-v0 vector env: the plant's state of sub-env {i} became non-finite "
                                 f"at t = {t:.3f} s (load {self.load_kg[i]:g} kg, {self.rms_ms2[i]:g} m/s^2 rms): the "
                                 "plant's parameters, effects or excitation make it unstable")

    def _custom_rewards(self, rewards: np.ndarray, infos: dict) -> None:
        """The env's own reward function (not the default WdReward) on each sub-env's step books."""
        st = self._W[:, WORKSPACE.slice("step_stats")]
        rwd = [self.settings.reward(row.tolist(), sc) for row, sc in zip(st, self._wd_scale)]
        for dst, col in zip((rewards, infos["reward_wd"], infos["reward_stop"]), zip(*rwd)):
            dst[:] = col

    # ------------------------------------------------------------------ the episodes' figures
    def episode_statistics(self) -> EpisodeStatistics:
        """TFE, stroke s_tx, stop contacts and steps of each sub-env's episode so far
        (arrays, :class:`~seat_env.simulate.EpisodeStatistics`). With ``same_step``
        autoreset, a finished episode's figures are gone after its step: read them
        with ``next_step``, where the sub-env waits for the next step to reset."""
        for i in np.flatnonzero(np.isnan(self._wd_rms_base)):
            self._wd_rms_base[i] = metrics.weighted_rms(self._a_base[i], self.settings.sample_hz)
        return episode_statistics(self._W, self._wd_rms_base.copy())

    def excitations(self) -> np.ndarray:
        """A copy of every sub-env's base acceleration (rows), m/s^2."""
        return self._a_base.copy()

    def kernel_stepper(self) -> tuple[Callable[[int], int], int]:
        """For benchmarks: a function ``run(m)`` that takes ``m`` batched kernel
        steps (constant actions, no resets, no Python books) on a copy of the
        sub-envs, rewinding their sample index before the excitations end, and
        returns the env steps done; and the RK4 steps per env step."""
        W, out, u = self._W.copy(), self._out.copy(), self._u.copy()
        no_reset, far = np.zeros(self.num_envs, dtype=bool), np.full(self.num_envs, 1 << 40, dtype=np.int64)
        res, flags = self._new_results()
        kernel, taken, a_base = self._step_kernel, self._taken, self._a_base
        last = (self._steps_per_episode - 1) * self.settings.samples_per_step

        def run(m: int) -> int:
            for _ in range(m):
                if W[0, WORKSPACE.sample_index] >= last:
                    W[:, WORKSPACE.sample_index] = 0.0
                kernel(W, a_base, out, u, no_reset, far, False, res, flags, taken)
            return m * self.num_envs

        return run, self.settings.samples_per_step * self.settings.n_sub

    def close_extras(self, **kwargs):
        pass

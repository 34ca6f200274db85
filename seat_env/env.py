"""``SeatSuspension-v0``: the seat suspension with an MR damper as a Gymnasium env.

The env is thin: the plant is :mod:`seat_env.plant.kernel`, the control step
:mod:`seat_env.simulate.step` (on the workspace of :mod:`seat_env.simulate.workspace`),
the sensors :mod:`seat_env.sensors`, the reward :mod:`seat_env.rewards`, the
excitation :mod:`seat_env.excitation` and the validated settings and episode draws
:mod:`seat_env.env_settings`; this class only wires them and keeps the books.
"""

from __future__ import annotations

import math
from typing import Any, Callable, Mapping

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from . import metrics
from .env_settings import RESET_OPTIONS, EnvSettings, Episode, Range, short_repr
from .errors import InputError, UnstablePlantError
from .excitation import PAPER_BAND_HZ, Excitation
from .params import PlantParams
from .plant import kernel as K
from .registration import CONTROL_HZ, EPISODE_S
from .sensors import F_HP_DEFAULT, OBS, OBS_LIMITS, OBS_NAMES
from .simulate import (INTERNAL_HZ, RECORD, WORKSPACE, EpisodeStatistics, compiled_for, env_reset,
                       env_step_record, episode_statistics, workspace_views)

__all__ = ["SeatSuspensionEnv", "EnvSettings", "Episode", "EpisodeStatistics", "RESET_OPTIONS"]


class _Setting:
    """A read-only attribute of the env that is its settings' (``name`` there)."""

    def __init__(self, name: str | None = None):
        self.source = name

    def __set_name__(self, owner, name: str) -> None:
        self.source = self.source or name

    def __get__(self, env, owner=None):
        return self if env is None else getattr(env.settings, self.source)


class SeatSuspensionEnv(gym.Env):
    """Semi-active fore-aft seat suspension with an MR damper (Maciejewski et al. 2017).

    **Action** ``Box(u_min, u_max, (1,))``: the damper control voltage in V, held
    over the control step. Values outside the box are clipped as the driver does
    (eq. 7), +-inf included, and counted in ``info["u_clipped"]``; NaN, or anything
    but one number, raises :class:`~seat_env.errors.InputError` (a ``ValueError``).

    **Observation** ``Box(6,)`` float32, the seat's sensors at the end of the step
    (table in :mod:`seat_env.sensors`): a_seat, a_base, x_rel, v_rel, v_abs
    (estimate), u_prev. Readings saturate at the sensor ranges.

    **Reward** ``-mean(a_w^2) - stop_penalty * mean(depth_mm^2)`` over the step's
    samples (:class:`seat_env.rewards.WdReward`; an optional soft-stroke term), with
    ``info["reward_wd"]`` and ``info["reward_stop"]`` the two terms.

    **Episode**: the base is excited by band-limited white noise (or a recorded
    signal passed to ``reset``); load and intensity are drawn per episode. The
    episode truncates when the excitation ends (``episode_s``); it never terminates.

    Parameters (``gymnasium.make("SeatSuspension-v0", **kwargs)``):

    ================  =====================  =================================================
    name              default                meaning
    ================  =====================  =================================================
    plant             ``"paper"``            preset name, YAML path or ``PlantParams``
    effects           ``None``               effects to switch on, ``{name: {key: value}}``
                                             (:mod:`seat_env.plant.effects`)
    load_kg           ``(55.0, 90.0)``       load on the seat, kg: a value or a (low, high) range
                                             drawn uniformly per episode
    rms_ms2           ``(0.8, 2.0)``         base RMS acceleration, m/s^2: value or range
    band_hz           ``(0.5, 10.0)``        excitation band, Hz
    episode_s         ``30.0``               episode length, s
    control_hz        ``100.0``              control rate, Hz (a divisor of ``sample_hz``)
    sample_hz         ``1000.0``             sensor / excitation sample rate, Hz
    internal_hz       ``1000.0``             lowest RK4 rate, Hz (sub-steps per sample); a
                                             plant with free play or a compliant mount
                                             gets at least 2 kHz (``bench accuracy``)
    stop_penalty      ``0.5``                reward weight of the squared stop penetration,
                                             (m/s^2)^2 per mm^2
    stroke_penalty    ``0.0``                reward weight of the squared excursion beyond
                                             ``+-x_soft``, (m/s^2)^2 per mm^2
    x_soft            ``None`` (= x_stop)    soft stroke limit of that term, m
    f_hp              ``0.05``               corner of the v_abs estimator's high-pass, Hz
    normalize_wd      ``False``              divide the Wd term by the episode's mean-square
                                             Wd-weighted base acceleration (-TFE^2 per step)
    reward_fn         ``None``               a callable ``(stats, wd_scale) -> (r, r_wd, r_stop)``
                                             of the step's statistics
                                             (:data:`seat_env.rewards.STEP_STATS`)
                                             replacing :class:`~seat_env.rewards.WdReward`
    randomize         ``None``               plant parameters drawn per episode,
                                             ``{key: distribution}`` (:mod:`seat_env.randomize`);
                                             the draws are in ``info["randomized"]`` at reset
    record            ``False``              keep every sample of the episode (:meth:`trajectory`)
    render_mode       ``None``               ``"rgb_array"`` draws the last seconds
    allow_out_of_range ``False``             accept effect values outside the catalogue's
                                             documented ranges (refused otherwise)
    ================  =====================  =================================================

    ``reset(options=...)`` accepts ``load_kg``, ``rms_ms2`` (fix them for the
    episode), ``excitation_seed`` and ``a_base`` (a recorded base acceleration at
    ``sample_hz``, replacing the noise).

    The keywords but ``record`` and ``render_mode`` are validated into
    :attr:`settings`, an :class:`~seat_env.env_settings.EnvSettings`
    (:meth:`from_settings` builds an env from one); :meth:`episode_statistics`
    gives the episode's TFE, stroke and stop contacts so far.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    # the settings' values, as attributes of the env
    params = _Setting()
    randomization = _Setting()
    load_range = _Setting()
    rms_range = _Setting()
    band_hz = _Setting()
    episode_s = _Setting()
    sample_hz = _Setting()
    control_hz = _Setting()
    samples_per_step = _Setting()
    Ts = _Setting()
    n_sub = _Setting()
    n_samples = _Setting()
    f_hp = _Setting()
    normalize_wd = _Setting()
    x_soft = _Setting("x_soft_m")
    reward_fn = _Setting("reward")

    def __init__(self, plant: str | PlantParams = "paper", effects: Mapping | None = None,
                 load_kg: Range = (55.0, 90.0), rms_ms2: Range = (0.8, 2.0),
                 band_hz: tuple[float, float] = PAPER_BAND_HZ, episode_s: float = EPISODE_S,
                 control_hz: float = CONTROL_HZ, sample_hz: float = 1000.0,
                 internal_hz: float = INTERNAL_HZ, stop_penalty: float = 0.5,
                 stroke_penalty: float = 0.0, x_soft: float | None = None,
                 normalize_wd: bool = False, f_hp: float = F_HP_DEFAULT, reward_fn: Callable | None = None,
                 randomize: Mapping | None = None, record: bool = False, render_mode: str | None = None,
                 allow_out_of_range: bool = False):
        settings = EnvSettings(plant=plant, effects=effects, load_kg=load_kg, rms_ms2=rms_ms2, band_hz=band_hz,
                               episode_s=episode_s, control_hz=control_hz, sample_hz=sample_hz,
                               internal_hz=internal_hz, stop_penalty=stop_penalty, stroke_penalty=stroke_penalty,
                               x_soft=x_soft, normalize_wd=normalize_wd, f_hp=f_hp, reward_fn=reward_fn,
                               randomize=randomize, allow_out_of_range=allow_out_of_range)
        self._build(settings, record, render_mode)

    @classmethod
    def from_settings(cls, settings: EnvSettings, record: bool = False,
                      render_mode: str | None = None) -> "SeatSuspensionEnv":
        """The env of validated ``settings`` (:class:`~seat_env.env_settings.EnvSettings`)."""
        env = cls.__new__(cls)
        env._build(settings, record, render_mode)
        return env

    def _build(self, settings: EnvSettings, record: bool, render_mode: str | None) -> None:
        self.settings = settings
        settings.check_memory(bool(record))
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise InputError(f"render_mode {render_mode!r} is not supported (use 'rgb_array')")
        self.render_mode = render_mode
        self.record = bool(record)
        p = settings.params
        self.action_space = spaces.Box(np.float32(p.u_min), np.float32(p.u_max), (1,), np.float32)
        hi = np.array(OBS_LIMITS, dtype=np.float32)
        self.observation_space = spaces.Box(-hi, hi, dtype=np.float32)
        self.episode_params = p
        self._jit_reward = settings.reward_in_kernel
        self._W = settings.new_workspace()
        self._views = workspace_views(self._W)
        self._stats = self._views["step_stats"]
        self._wd_scale = 1.0
        self._wd_rms_base: float | None = None
        self._out = np.zeros(OBS.size, dtype=np.float32)
        self._a_base = np.zeros(settings.n_samples)
        self._history: list[np.ndarray] = []
        self.load_kg = settings.load_range[0]
        self.rms_ms2 = settings.rms_range[0]
        self._steps_left = -1  # never reset
        self._env_step = env_step_record
        self._rec = np.zeros((0, RECORD.size))

    # ------------------------------------------------------------------ episode
    def draw_episode(self, rng: np.random.Generator, options: Mapping | None) -> Episode:
        """Load, intensity and excitation seed of a new episode (``options`` fix them)
        (:meth:`EnvSettings.draw_episode`)."""
        return self.settings.draw_episode(rng, options)

    def plant_for(self, ep: Episode) -> PlantParams:
        """The plant of episode ``ep``: the env's, with the episode's draws applied."""
        return self.settings.plant_for(ep)

    def wd_scale_for(self, a_base: np.ndarray) -> float:
        """Multiplier of the reward's Wd term for an episode with this excitation."""
        return self.settings.wd_scale_for(a_base)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        ep = self.settings.draw_episode(self.np_random, options)
        self.load_kg, self.rms_ms2, exc_seed = ep.load_kg, ep.rms_ms2, ep.excitation_seed
        self._a_base = ep.a_base if ep.a_base is not None else self.settings.noise([self.rms_ms2], [exc_seed])[0]
        self.episode_params = self.settings.plant_for(ep)
        try:
            self._views["params"][:] = K.pack(self.episode_params, self.load_kg)
        except ValueError as exc:
            raise InputError(f"reset: {exc}") from None
        self._rec = np.zeros((self._a_base.size, RECORD.size)) if self.record else np.zeros((0, RECORD.size))
        env_reset(self._W, self._a_base, self._out, self._rec)
        self._env_step = compiled_for(env_step_record, self._W, self._a_base, self._out, 0.0, self._rec)
        self._wd_scale = self._W[WORKSPACE.wd_scale] = self.settings.wd_scale_for(self._a_base)
        self._wd_rms_base = None
        self._steps_left = (self._a_base.size - 1) // self.settings.samples_per_step
        self._history = [self._out.copy()] if self.render_mode else []
        info = {"load_kg": self.load_kg, "rms_ms2": self.rms_ms2, "excitation_seed": exc_seed}
        if ep.draws:
            info["randomized"] = dict(ep.draws)
        return self._out.copy(), info

    def step(self, action):
        try:
            u = action.item()  # a float array of one element: a Python float
        except (AttributeError, ValueError):
            u = None
        if type(u) is not float:
            u = self._action_volts(action)
        if u != u:
            raise InputError("SeatSuspension-v0.step: action is NaN (a voltage in V was expected)")
        if self._steps_left <= 0:
            when = "before the first reset()" if self._steps_left < 0 else "after the episode ended; call reset()"
            raise RuntimeError(f"SeatSuspension-v0.step called {when}")
        reward, r_wd, r_stop, u_applied, contact, s_tx = self._env_step(self._W, self._a_base, self._out, u, self._rec)
        if not self._jit_reward:
            reward, r_wd, r_stop = self.settings.reward(self._stats.tolist(), self._wd_scale)
        self._steps_left -= 1
        if not math.isfinite(reward):
            raise UnstablePlantError(f"SeatSuspension-v0: the plant's state became non-finite at t = "
                               f"{(self._W[WORKSPACE.sample_index]) * self.settings.Ts:.3f} s (load "
                               f"{self.load_kg:g} kg): the plant's parameters or effects make it unstable")
        if self._history:
            self._history.append(self._out.copy())
        info = {"reward_wd": r_wd, "reward_stop": r_stop, "u_applied": u_applied,
                "u_clipped": u_applied != u, "stop_contact": contact, "s_tx_mm": s_tx}
        return self._out.copy(), reward, False, self._steps_left <= 0, info

    @staticmethod
    def _action_volts(action) -> float:
        """The voltage of any other action (a list, a 0-d or integer array, a number)."""
        try:
            a = action if isinstance(action, np.ndarray) else np.asarray(action, dtype=np.float64)
            if action is None or a.size != 1 or a.dtype == object:
                raise ValueError
            return float(a.flat[0])
        except (TypeError, ValueError):
            raise InputError(f"SeatSuspension-v0.step: action must be one voltage in V, got "
                             f"{short_repr(action)}") from None

    # ------------------------------------------------------------------ render
    def render(self):
        if self.render_mode != "rgb_array":
            return None
        from .plotting import render_signals

        hist = np.array(self._history) if self._history else self._out[None, :].copy()
        keep = int(5.0 * self.settings.control_hz)
        return render_signals(hist[-keep:], 1.0 / self.settings.control_hz, OBS_NAMES,
                              (OBS.a_seat, OBS.a_base, OBS.x_rel, OBS.u_prev), title=f"load {self.load_kg:.0f} kg, "
                              f"base {self.rms_ms2:.2f} m/s^2")

    # ------------------------------------------------------------------ the episode's figures
    def episode_statistics(self) -> EpisodeStatistics:
        """TFE, stroke s_tx, stop contacts and steps of the episode so far
        (:class:`~seat_env.simulate.EpisodeStatistics`)."""
        if self._steps_left < 0:
            raise RuntimeError("episode_statistics() needs an episode: call reset() first")
        if self._wd_rms_base is None:
            self._wd_rms_base = metrics.weighted_rms(self._a_base, self.settings.sample_hz)
        return episode_statistics(self._W, self._wd_rms_base)

    def excitation(self) -> Excitation:
        """The current episode's base acceleration."""
        return Excitation(self.settings.sample_hz, self._a_base.copy())

    def trajectory(self) -> dict[str, np.ndarray]:
        """The episode so far at every sample (needs ``record=True``): t, a_base,
        a_seat, x_rel, v_rel, v_abs (true), i, f_damper, u (commanded)."""
        if not self.record:
            raise RuntimeError("trajectory() needs SeatSuspensionEnv(record=True)")
        n = int(self._W[WORKSPACE.sample_index]) + 1
        r = self._rec[:n]
        columns = {name: r[:, getattr(RECORD, name)].copy() for name in
                   ("a_seat", "x_rel", "v_rel", "v_abs", "i", "f_damper", "u")}
        return {"t": np.arange(n) * self.settings.Ts, "a_base": self._a_base[:n].copy(), **columns}

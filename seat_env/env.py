"""``SeatSuspension-v0``: the seat suspension with an MR damper as a Gymnasium env.

The env is thin: the plant is :mod:`seat_env.plant.kernel`, the control step
:func:`seat_env.simulate.control_step`, the sensors :mod:`seat_env.sensors`,
the reward :mod:`seat_env.rewards` and the excitation :mod:`seat_env.excitation`;
this class only wires defaults, randomises episodes and keeps the books.
"""

from __future__ import annotations

import math
from typing import Any, Callable, Mapping, NamedTuple

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from . import metrics
from .errors import InputError
from .excitation import PAPER_BAND_HZ, Excitation, white_noise_batch
from .filters import highpass_pole
from .memory import check_memory
from .params import PlantParams, check_effect_ranges, load_params
from .plant import kernel as K
from .plant.effects import apply_effects
from .randomize import Randomization
from .registration import CONTROL_HZ, EPISODE_S
from .rewards import WdReward
from .sensors import F_HP_DEFAULT, NO, OBS_LIMITS, OBS_NAMES, O_A_SEAT, O_U_PREV, O_X_REL
from .simulate import (INTERNAL_HZ, NREC, R_U, W_K, W_NSUB, W_POLE, W_SPC, W_STOP_PEN, W_STROKE_PEN, W_TS,
                       W_WD_SCALE, W_XSOFT, compiled_for, env_reset, env_step, env_step_record, padded_wd_sos,
                       substeps, workspace_size, workspace_views)

Range = float | tuple[float, float]


class Episode(NamedTuple):
    load_kg: float
    rms_ms2: float
    excitation_seed: int
    a_base: np.ndarray | None
    draws: dict[str, float] | None = None

_RESET_OPTIONS = ("load_kg", "rms_ms2", "a_base", "excitation_seed")


def _as_range(value: Range, name: str) -> tuple[float, float]:
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        lo = hi = float(value)
    else:
        try:
            lo, hi = (float(v) for v in value)
        except (TypeError, ValueError):
            raise InputError(f"{name} must be a number or a (low, high) pair, got {value!r}") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and 0 <= lo <= hi):
        raise InputError(f"{name} must satisfy 0 <= low <= high, got {value!r}")
    return lo, hi


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _real(value: Any, name: str, unit: str, minimum: float | None = None, strict: bool = False) -> float:
    """A finite number (>= or, with ``strict``, > ``minimum``) or a one-line refusal."""
    ok = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool) \
        and math.isfinite(value)
    if ok and minimum is not None:
        ok = value > minimum if strict else value >= minimum
    if not ok:
        bound = "" if minimum is None else f" {'>' if strict else '>='} {minimum:g}"
        raise InputError(f"{name} must be a finite number{bound} in {unit}, got {_short(value)}")
    return float(value)


def _option_number(options: Mapping, key: str) -> float:
    value = options[key]
    try:
        if isinstance(value, (bool, str, bytes)):
            raise TypeError
        return float(value)
    except (TypeError, ValueError):
        shown = repr(value) if len(repr(value)) <= 60 else repr(value)[:57] + "..."
        raise InputError(f"reset: option {key!r} must be a number, got {shown}") from None


def _option_seed(options: Mapping) -> int:
    value = options["excitation_seed"]
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not 0 <= value < 2 ** 63:
        shown = repr(value) if len(repr(value)) <= 60 else repr(value)[:57] + "..."
        raise InputError(f"reset: option 'excitation_seed' must be a whole number >= 0, got {shown}")
    return int(value)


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
                                             replacing :class:`WdReward`
    randomize         ``None``               plant parameters drawn per episode,
                                             ``{key: distribution}`` (:mod:`seat_env.randomize`);
                                             the draws are in ``info["randomized"]`` at reset
    render_mode       ``None``               ``"rgb_array"`` draws the last seconds
    allow_out_of_range ``False``             accept effect values outside the catalogue's
                                             documented ranges (refused otherwise)
    ================  =====================  =================================================

    ``reset(options=...)`` accepts ``load_kg``, ``rms_ms2`` (fix them for the
    episode), ``excitation_seed`` and ``a_base`` (a recorded base acceleration at
    ``sample_hz``, replacing the noise).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(self, plant: str | PlantParams = "paper", effects: Mapping | None = None,
                 load_kg: Range = (55.0, 90.0), rms_ms2: Range = (0.8, 2.0),
                 band_hz: tuple[float, float] = PAPER_BAND_HZ, episode_s: float = EPISODE_S,
                 control_hz: float = CONTROL_HZ, sample_hz: float = 1000.0,
                 internal_hz: float = INTERNAL_HZ, stop_penalty: float = 0.5,
                 stroke_penalty: float = 0.0, x_soft: float | None = None,
                 normalize_wd: bool = False, f_hp: float = F_HP_DEFAULT, reward_fn: Callable | None = None,
                 randomize: Mapping | None = None, record: bool = False, render_mode: str | None = None,
                 allow_out_of_range: bool = False):
        params = plant if isinstance(plant, PlantParams) else load_params(plant, allow_out_of_range)
        if effects is not None and not (isinstance(effects, Mapping) and all(
                isinstance(v, Mapping) or v is None for v in effects.values())):
            raise InputError(f"effects must map an effect name to its parameters, got {_short(effects)}")
        episode_s = _real(episode_s, "episode_s", "s")
        stop_penalty = _real(stop_penalty, "stop_penalty", "(m/s^2)^2 per mm^2", minimum=0.0)
        stroke_penalty = _real(stroke_penalty, "stroke_penalty", "(m/s^2)^2 per mm^2", minimum=0.0)
        f_hp = _real(f_hp, "f_hp", "Hz", minimum=0.0, strict=True)
        x_soft = None if x_soft is None else _real(x_soft, "x_soft", "m", minimum=0.0)
        self.params: PlantParams = apply_effects(params, effects)
        check_effect_ranges(self.params, "SeatSuspension-v0", allow_out_of_range)
        self.randomization = Randomization(randomize, params, effects)
        self.episode_params = self.params
        self.load_range = _as_range(load_kg, "load_kg")
        self.rms_range = _as_range(rms_ms2, "rms_ms2")
        if self.rms_range[0] <= 0:
            raise InputError(f"rms_ms2 must be positive, got {rms_ms2!r}")
        for name, hz in (("sample_hz", sample_hz), ("control_hz", control_hz), ("internal_hz", internal_hz)):
            if not (isinstance(hz, (int, float, np.integer, np.floating)) and math.isfinite(hz) and hz > 0):
                raise InputError(f"{name} must be a positive number of Hz, got {hz!r}")
        try:
            self.band_hz = (float(band_hz[0]), float(band_hz[1]))
        except (TypeError, ValueError, IndexError):
            raise InputError(f"band_hz must be (low, high) in Hz, got {band_hz!r}") from None
        if not (0 < self.band_hz[0] < self.band_hz[1] < 0.5 * sample_hz):
            raise InputError(f"band_hz {band_hz!r} must satisfy 0 < low < high < sample_hz / 2")
        if not (episode_s > metrics.SKIP_S):
            raise InputError(f"episode_s must exceed {metrics.SKIP_S} s, got {episode_s!r}")
        self.episode_s = float(episode_s)
        self.sample_hz = float(sample_hz)
        self.control_hz = float(control_hz)
        spc = self.sample_hz / self.control_hz
        if not (spc >= 1 and abs(spc - round(spc)) < 1e-9):
            raise InputError(f"control_hz {control_hz} must divide sample_hz {sample_hz}")
        self.samples_per_step = int(round(spc))
        self.Ts = 1.0 / self.sample_hz
        self.n_sub = substeps(self.sample_hz, internal_hz)
        self.n_samples = int(round(self.episode_s * self.sample_hz)) + 1
        check_memory(self.n_samples * 8.0 * (4 + (NREC if record else 0)),
                     f"SeatSuspension-v0: episode_s {self.episode_s:g} s at sample_hz {self.sample_hz:g} Hz",
                     "shorten episode_s or lower sample_hz")
        self.f_hp = float(f_hp)
        self.reward_fn = reward_fn if reward_fn is not None else WdReward(stop_penalty, stroke_penalty)
        self.normalize_wd = bool(normalize_wd)
        self._wd_scale = 1.0
        self.x_soft = self.params.x_stop if x_soft is None else float(x_soft)
        if not (self.x_soft >= 0.0):
            raise InputError(f"x_soft must be a distance >= 0 in m, got {x_soft!r}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise InputError(f"render_mode {render_mode!r} is not supported (use 'rgb_array')")
        self.render_mode = render_mode

        p = self.params
        self.action_space = spaces.Box(np.float32(p.u_min), np.float32(p.u_max), (1,), np.float32)
        hi = np.array(OBS_LIMITS, dtype=np.float32)
        self.observation_space = spaces.Box(-hi, hi, dtype=np.float32)
        self._obs_hi = hi.astype(np.float64)

        P = K.pack(p, self.load_range[0])
        longest = K.pack(p.replace(delay_s=self.randomization.max_delay_s(p)), self.load_range[0])
        state_len = K.new_state(longest, self.Ts).shape[-1]
        self._W = np.zeros(workspace_size(state_len))
        self._views = workspace_views(self._W, state_len)
        self._W[W_SPC], self._W[W_TS], self._W[W_NSUB] = self.samples_per_step, self.Ts, self.n_sub
        self._W[W_POLE] = highpass_pole(self.f_hp, self.Ts)
        self._W[W_XSOFT] = self.x_soft
        self._W[W_WD_SCALE] = 1.0
        #: the jitted step computes the default reward itself; another reward_fn is called on its statistics
        self._jit_reward = type(self.reward_fn) is WdReward
        if self._jit_reward:
            self._W[W_STOP_PEN], self._W[W_STROKE_PEN] = self.reward_fn.stop_penalty, self.reward_fn.stroke_penalty
        self._views["sos"][:] = padded_wd_sos(self.sample_hz)
        self._views["obs_hi"][:] = self._obs_hi
        self._views["P"][:] = P
        self._stats = self._views["stats"]
        self._out = np.zeros(NO, dtype=np.float32)
        self._a_base = np.zeros(self.n_samples)
        self._history: list[np.ndarray] = []
        self.load_kg = self.load_range[0]
        self.rms_ms2 = self.rms_range[0]
        self._steps_left = -1  # never reset
        self._env_step = env_step
        self.record = bool(record)
        self._rec = np.zeros((0, NREC))

    # ------------------------------------------------------------------ episode
    def draw_episode(self, rng: np.random.Generator, options: Mapping | None) -> "Episode":
        """Load, intensity and excitation seed of a new episode (``options`` fix them);
        the single env and the vector env draw through this one function."""
        options = dict(options or {})
        unknown = sorted(set(options) - set(_RESET_OPTIONS))
        if unknown:
            raise InputError(f"reset: unknown option {unknown[0]!r} (known: {', '.join(_RESET_OPTIONS)})")
        lo, hi = self.load_range
        load = _option_number(options, "load_kg") if "load_kg" in options else float(rng.uniform(lo, hi))
        lo, hi = self.rms_range
        rms = _option_number(options, "rms_ms2") if "rms_ms2" in options else float(rng.uniform(lo, hi))
        exc_seed = _option_seed(options) if "excitation_seed" in options else int(rng.integers(2 ** 63 - 1))
        if not (math.isfinite(load) and load >= 0.0):
            raise InputError(f"reset: load_kg must be a non-negative number, got {options.get('load_kg')!r}")
        if not (math.isfinite(rms) and rms > 0.0):
            raise InputError(f"reset: rms_ms2 must be positive, got {options.get('rms_ms2')!r}")
        a_base = None
        if "a_base" in options:
            try:
                a_base = np.array(options["a_base"], dtype=float)
            except (TypeError, ValueError):
                raise InputError(f"reset: a_base must be a 1-D signal of numbers in m/s^2, got "
                                 f"{_short(options['a_base'])}") from None
            if a_base.ndim != 1 or a_base.size < self.samples_per_step + 1 or not np.all(np.isfinite(a_base)):
                raise InputError("reset: a_base must be a finite 1-D signal longer than one control step")
            rms = float(np.sqrt(np.mean(a_base ** 2)))
        draws = self.randomization.draw(rng) if self.randomization else None
        return Episode(load, rms, exc_seed, a_base, draws)

    def plant_for(self, ep: "Episode") -> PlantParams:
        """The plant of episode ``ep``: the env's, with the episode's draws applied."""
        return self.randomization.plant(ep.draws) if ep.draws else self.params

    def wd_scale_for(self, a_base: np.ndarray) -> float:
        """Multiplier of the reward's Wd term for an episode with this excitation."""
        if not self.normalize_wd:
            return 1.0
        rms = metrics.weighted_rms(a_base, self.sample_hz)
        if not rms > 0.0:
            raise InputError("reset: normalize_wd divides by the Wd-weighted RMS of a_base, which is zero "
                             "(a_base all zero?)")
        return 1.0 / rms ** 2

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        ep = self.draw_episode(self.np_random, options)
        self.load_kg, self.rms_ms2, exc_seed = ep.load_kg, ep.rms_ms2, ep.excitation_seed
        self._a_base = ep.a_base if ep.a_base is not None else white_noise_batch(
            [self.rms_ms2], self.n_samples / self.sample_hz, self.sample_hz, [exc_seed], band_hz=self.band_hz)[0]
        self.episode_params = self.plant_for(ep)
        try:
            self._views["P"][:] = K.pack(self.episode_params, self.load_kg)
        except ValueError as exc:
            raise InputError(f"reset: {exc}") from None
        self._rec = np.zeros((self._a_base.size, NREC)) if self.record else np.zeros((0, NREC))
        env_reset(self._W, self._a_base, self._out, self._rec)
        self._env_step = compiled_for(env_step, self._W, self._a_base, self._out, 0.0)
        self._wd_scale = self._W[W_WD_SCALE] = self.wd_scale_for(self._a_base)
        self._steps_left = (self._a_base.size - 1) // self.samples_per_step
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
        if self.record:
            reward, r_wd, r_stop, u_applied, contact, s_tx = env_step_record(self._W, self._a_base, self._out, u,
                                                                             self._rec)
        else:
            reward, r_wd, r_stop, u_applied, contact, s_tx = self._env_step(self._W, self._a_base, self._out, u)
        if not self._jit_reward:
            reward, r_wd, r_stop = self.reward_fn(self._stats.tolist(), self._wd_scale)
        self._steps_left -= 1
        if not math.isfinite(reward):
            raise RuntimeError(f"SeatSuspension-v0: the plant's state became non-finite at t = "
                               f"{(self._W[W_K]) * self.Ts:.3f} s (load {self.load_kg:g} kg): the plant's "
                               "parameters or effects make it unstable")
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
            raise InputError(f"SeatSuspension-v0.step: action must be one voltage in V, got {_short(action)}") \
                from None

    # ------------------------------------------------------------------ render
    def render(self):
        if self.render_mode != "rgb_array":
            return None
        from .plotting import render_signals

        hist = np.array(self._history) if self._history else self._out[None, :].copy()
        keep = int(5.0 * self.control_hz)
        return render_signals(hist[-keep:], 1.0 / self.control_hz, OBS_NAMES,
                              (O_A_SEAT, 1, O_X_REL, O_U_PREV), title=f"load {self.load_kg:.0f} kg, "
                              f"base {self.rms_ms2:.2f} m/s^2")

    # ------------------------------------------------------------------ helpers
    def excitation(self) -> Excitation:
        """The current episode's base acceleration."""
        return Excitation(self.sample_hz, self._a_base.copy())

    def trajectory(self) -> dict[str, np.ndarray]:
        """The episode so far at every sample (needs ``record=True``): t, a_base,
        a_seat, x_rel, v_rel, v_abs (true), i, f_damper, u (commanded)."""
        if not self.record:
            raise RuntimeError("trajectory() needs SeatSuspensionEnv(record=True)")
        n = int(self._W[W_K]) + 1
        r = self._rec[:n]
        return {"t": np.arange(n) * self.Ts, "a_base": self._a_base[:n].copy(),
                "a_seat": r[:, K.R_A_SEAT].copy(), "x_rel": r[:, K.R_X].copy(), "v_rel": r[:, K.R_V].copy(),
                "v_abs": r[:, K.R_V_ABS].copy(), "i": r[:, K.R_I].copy(), "f_damper": r[:, K.R_F_MR].copy(),
                "u": r[:, R_U].copy()}

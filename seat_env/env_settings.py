"""The settings of ``SeatSuspension-v0`` as one validated, frozen object, and the
episode draws made from them.

:class:`EnvSettings` holds the env's keywords (the table of
:class:`seat_env.env.SeatSuspensionEnv`), checked once when it is built (a bad
value is refused in one line, :class:`~seat_env.errors.InputError`), and what
follows from them (the plant with its effects, the sample counts, the reward).
The single env and the vector env are built from one; both draw their episodes
through :meth:`EnvSettings.draw_episode`, so that sub-env ``i`` of a vector env
seeded with ``s`` repeats a single env seeded with ``s + i``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, NamedTuple

import numpy as np

from . import metrics
from .errors import InputError
from .excitation import PAPER_BAND_HZ, white_noise_batch
from .filters import highpass_pole
from .memory import check_memory
from .params import PlantParams, check_effect_ranges, load_params
from .plant import kernel as K
from .plant.effects import apply_effects
from .randomize import Randomization
from .registration import CONTROL_HZ, EPISODE_S
from .rewards import WdReward, in_kernel
from .sensors import F_HP_DEFAULT, OBS_LIMITS
from .simulate import INTERNAL_HZ, RECORD, new_workspace, padded_wd_sos, substeps

Range = float | tuple[float, float]
#: The options ``reset`` accepts.
RESET_OPTIONS = ("load_kg", "rms_ms2", "a_base", "excitation_seed")


class Episode(NamedTuple):
    """One episode's draws: load (kg), base RMS (m/s^2), the noise's seed, a
    recorded base acceleration (or None: noise) and the randomised plant values."""

    load_kg: float
    rms_ms2: float
    excitation_seed: int
    a_base: np.ndarray | None
    draws: dict[str, float] | None = None


def short_repr(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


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


def _real(value: Any, name: str, unit: str, minimum: float | None = None, strict: bool = False) -> float:
    """A finite number (>= or, with ``strict``, > ``minimum``) or a one-line refusal."""
    ok = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool) \
        and math.isfinite(value)
    if ok and minimum is not None:
        ok = value > minimum if strict else value >= minimum
    if not ok:
        bound = "" if minimum is None else f" {'>' if strict else '>='} {minimum:g}"
        raise InputError(f"{name} must be a finite number{bound} in {unit}, got {short_repr(value)}")
    return float(value)


def _option_number(options: Mapping, key: str) -> float:
    value = options[key]
    try:
        if isinstance(value, (bool, str, bytes)):
            raise TypeError
        return float(value)
    except (TypeError, ValueError):
        raise InputError(f"reset: option {key!r} must be a number, got {short_repr(value)}") from None


def _option_seed(options: Mapping) -> int:
    value = options["excitation_seed"]
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not 0 <= value < 2 ** 63:
        raise InputError(f"reset: option 'excitation_seed' must be a whole number >= 0, got {short_repr(value)}")
    return int(value)


def _option_signal(options: Mapping, min_size: int) -> np.ndarray:
    try:
        a_base = np.array(options["a_base"], dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"reset: a_base must be a 1-D signal of numbers in m/s^2, got "
                         f"{short_repr(options['a_base'])}") from None
    if a_base.ndim != 1 or a_base.size < min_size or not np.all(np.isfinite(a_base)):
        raise InputError("reset: a_base must be a finite 1-D signal longer than one control step")
    return a_base


@dataclass(frozen=True)
class EnvSettings:
    """The validated settings of ``SeatSuspension-v0`` (keywords and defaults as
    in :class:`seat_env.env.SeatSuspensionEnv`'s table, where they are explained).

    Derived on construction: ``params`` (the plant with its effects),
    ``randomization``, ``load_range`` and ``rms_range``, ``samples_per_step``,
    ``Ts``, ``n_sub`` (RK4 sub-steps per sample), ``n_samples`` (of an episode's
    excitation), ``x_soft_m`` (``x_soft`` resolved), ``reward`` (the reward
    function) and ``statistics_from_sample`` (the first sample of the control
    steps the episode's TFE counts: the start-up skip, :data:`metrics.SKIP_S`)."""

    plant: str | PlantParams = "paper"
    effects: Mapping | None = None
    load_kg: Range = (55.0, 90.0)
    rms_ms2: Range = (0.8, 2.0)
    band_hz: tuple[float, float] = PAPER_BAND_HZ
    episode_s: float = EPISODE_S
    control_hz: float = CONTROL_HZ
    sample_hz: float = 1000.0
    internal_hz: float = INTERNAL_HZ
    stop_penalty: float = 0.5
    stroke_penalty: float = 0.0
    x_soft: float | None = None
    normalize_wd: bool = False
    f_hp: float = F_HP_DEFAULT
    reward_fn: Callable | None = None
    randomize: Mapping | None = None
    allow_out_of_range: bool = False

    params: PlantParams = field(init=False, repr=False, compare=False)
    randomization: Randomization = field(init=False, repr=False, compare=False)
    load_range: tuple[float, float] = field(init=False, repr=False, compare=False)
    rms_range: tuple[float, float] = field(init=False, repr=False, compare=False)
    samples_per_step: int = field(init=False, repr=False, compare=False)
    Ts: float = field(init=False, repr=False, compare=False)
    n_sub: int = field(init=False, repr=False, compare=False)
    n_samples: int = field(init=False, repr=False, compare=False)
    x_soft_m: float = field(init=False, repr=False, compare=False)
    reward: Callable = field(init=False, repr=False, compare=False)
    statistics_from_sample: int = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        base = self.plant if isinstance(self.plant, PlantParams) else load_params(self.plant, self.allow_out_of_range)
        effects = self.effects
        if effects is not None and not (isinstance(effects, Mapping) and all(
                isinstance(v, Mapping) or v is None for v in effects.values())):
            raise InputError(f"effects must map an effect name to its parameters, got {short_repr(effects)}")
        self._set(episode_s=_real(self.episode_s, "episode_s", "s"),
                  stop_penalty=_real(self.stop_penalty, "stop_penalty", "(m/s^2)^2 per mm^2", minimum=0.0),
                  stroke_penalty=_real(self.stroke_penalty, "stroke_penalty", "(m/s^2)^2 per mm^2", minimum=0.0),
                  f_hp=_real(self.f_hp, "f_hp", "Hz", minimum=0.0, strict=True),
                  x_soft=None if self.x_soft is None else _real(self.x_soft, "x_soft", "m", minimum=0.0))
        params = apply_effects(base, effects)
        check_effect_ranges(params, "SeatSuspension-v0", self.allow_out_of_range)
        self._set(params=params, randomization=Randomization(self.randomize, base, effects),
                  load_range=_as_range(self.load_kg, "load_kg"), rms_range=_as_range(self.rms_ms2, "rms_ms2"))
        if self.rms_range[0] <= 0:
            raise InputError(f"rms_ms2 must be positive, got {self.rms_ms2!r}")
        self._check_rates()
        x_soft_m = params.x_stop if self.x_soft is None else float(self.x_soft)
        if not (x_soft_m >= 0.0):
            raise InputError(f"x_soft must be a distance >= 0 in m, got {self.x_soft!r}")
        spc = self.samples_per_step
        self._set(x_soft_m=x_soft_m, normalize_wd=bool(self.normalize_wd),
                  reward=self.reward_fn if self.reward_fn is not None else WdReward(self.stop_penalty,
                                                                                    self.stroke_penalty),
                  statistics_from_sample=int(round(metrics.SKIP_S * self.control_hz)) * spc)

    @classmethod
    def for_vector(cls, **env_kwargs: Any) -> "EnvSettings":
        """Settings from the single env's keywords for a vector env: ``render_mode`` is
        dropped, ``record`` refused (the vector env records no trajectories)."""
        env_kwargs.pop("render_mode", None)
        if env_kwargs.pop("record", False):
            raise InputError("the vector env does not record trajectories (use SeatSuspensionEnv(record=True))")
        return cls(**env_kwargs)

    def _set(self, **values) -> None:
        for name, value in values.items():
            object.__setattr__(self, name, value)

    def _check_rates(self) -> None:
        for name in ("sample_hz", "control_hz", "internal_hz"):
            hz = getattr(self, name)
            if not (isinstance(hz, (int, float, np.integer, np.floating)) and math.isfinite(hz) and hz > 0):
                raise InputError(f"{name} must be a positive number of Hz, got {hz!r}")
        try:
            band = (float(self.band_hz[0]), float(self.band_hz[1]))
        except (TypeError, ValueError, IndexError):
            raise InputError(f"band_hz must be (low, high) in Hz, got {self.band_hz!r}") from None
        if not (0 < band[0] < band[1] < 0.5 * self.sample_hz):
            raise InputError(f"band_hz {self.band_hz!r} must satisfy 0 < low < high < sample_hz / 2")
        if not (self.episode_s > metrics.SKIP_S):
            raise InputError(f"episode_s must exceed {metrics.SKIP_S} s, got {self.episode_s!r}")
        sample_hz, control_hz = float(self.sample_hz), float(self.control_hz)
        spc = sample_hz / control_hz
        if not (spc >= 1 and abs(spc - round(spc)) < 1e-9):
            raise InputError(f"control_hz {self.control_hz} must divide sample_hz {self.sample_hz}")
        self._set(band_hz=band, sample_hz=sample_hz, control_hz=control_hz, samples_per_step=int(round(spc)),
                  Ts=1.0 / sample_hz, n_sub=substeps(sample_hz, self.internal_hz),
                  n_samples=int(round(self.episode_s * sample_hz)) + 1)

    # ------------------------------------------------------------------ derived
    @property
    def reward_in_kernel(self) -> bool:
        """Whether the step kernel computes the reward itself (the default :class:`WdReward`)."""
        return in_kernel(self.reward)

    @property
    def steps_per_episode(self) -> int:
        """Control steps of an episode over the whole excitation."""
        return (self.n_samples - 1) // self.samples_per_step

    def check_memory(self, record: bool) -> None:
        """Refuse an episode whose buffers would not fit the memory budget."""
        check_memory(self.n_samples * 8.0 * (4 + (RECORD.size if record else 0)),
                     f"SeatSuspension-v0: episode_s {self.episode_s:g} s at sample_hz {self.sample_hz:g} Hz",
                     "shorten episode_s or lower sample_hz")

    def new_workspace(self) -> np.ndarray:
        """A workspace (:data:`seat_env.simulate.WORKSPACE`) for these settings, its
        plant at the lowest load and its delay line long enough for any draw."""
        p = self.params
        longest = K.pack(p.replace(delay_s=self.randomization.max_delay_s(p)), self.load_range[0])
        state_len = K.new_state(longest, self.Ts).shape[-1]
        weights = (self.reward.stop_penalty, self.reward.stroke_penalty) if self.reward_in_kernel else (0.0, 0.0)
        return new_workspace(K.pack(p, self.load_range[0]), state_len, self.samples_per_step, self.Ts, self.n_sub,
                             highpass_pole(self.f_hp, self.Ts), self.x_soft_m, padded_wd_sos(self.sample_hz),
                             np.array(OBS_LIMITS, dtype=np.float32).astype(np.float64), weights,
                             self.statistics_from_sample)

    # ------------------------------------------------------------------ episodes
    def draw_episode(self, rng: np.random.Generator, options: Mapping | None) -> Episode:
        """Load, intensity and excitation seed of a new episode (``options`` fix them)."""
        options = dict(options or {})
        unknown = sorted(set(options) - set(RESET_OPTIONS))
        if unknown:
            raise InputError(f"reset: unknown option {unknown[0]!r} (known: {', '.join(RESET_OPTIONS)})")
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
            a_base = _option_signal(options, self.samples_per_step + 1)
            rms = float(np.sqrt(np.mean(a_base ** 2)))
        draws = self.randomization.draw(rng) if self.randomization else None
        return Episode(load, rms, exc_seed, a_base, draws)

    def plant_for(self, ep: Episode) -> PlantParams:
        """The plant of episode ``ep``: the settings', with the episode's draws applied."""
        return self.randomization.plant(ep.draws) if ep.draws else self.params

    def noise(self, rms_ms2, seeds, out: np.ndarray | None = None) -> np.ndarray:
        """The base excitation of episodes of these RMS values and noise seeds (rows)."""
        return white_noise_batch(rms_ms2, self.n_samples / self.sample_hz, self.sample_hz, seeds,
                                 band_hz=self.band_hz, out=out)

    def wd_scale_for(self, a_base: np.ndarray) -> float:
        """Multiplier of the reward's Wd term for an episode with this excitation."""
        if not self.normalize_wd:
            return 1.0
        rms = metrics.weighted_rms(a_base, self.sample_hz)
        if not rms > 0.0:
            raise InputError("reset: normalize_wd divides by the Wd-weighted RMS of a_base, which is zero "
                             "(a_base all zero?)")
        return 1.0 / rms ** 2

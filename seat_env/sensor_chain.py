"""The measurement chain of a test stand: what each recorded channel does to the
true signal before it reaches the file.

Per channel (``a_seat``, ``a_base``, ``x_rel``; spec ``diagnosis.md``,
"Measurement-chain components") a :class:`ChannelChain`, applied in this order::

    recorded(t) = gain * LP(HP(true(t - skew_s))) + offset + drift_per_s * t

=================  ========  ======================================================
key                unit      meaning (default: the ideal channel)
=================  ========  ======================================================
``gain``           -         sensitivity error: recorded / true (1)
``skew_s``         s         the channel's delay against the others (0; may be < 0)
``highpass_hz``    Hz        first-order high-pass: AC coupling of an IEPE sensor
                             or of a DAQ input (none)
``lowpass_hz``     Hz        Butterworth low-pass of ``lowpass_order`` 1-4: an
                             anti-alias or conditioning filter (none)
``offset``         SI        constant added (0)
``drift_per_s``    SI / s    slow linear drift added (0)
=================  ========  ======================================================

The filters are the digital Butterworth filters of the run's rate
(``scipy.signal.butter``, bilinear; at the corners of interest, far below the
Nyquist frequency, they match the analog ones), run causally from rest as the
hardware does; the skew is a Kaiser-windowed sinc fractional delay.
:func:`ChannelChain.response` is the exact frequency response of that pipeline
(the diagnosis fits in the frequency domain), :func:`ChannelChain.invert` a
regularised inverse (the model's base input is the *true* base motion).

A :class:`SensorChain` holds the three channels; :func:`read_sensors` and
:func:`write_sensors` read and write the sensors file (``docs/formats/sensor-chain.md``),
checked on read as plant files are. This module is core: it imports no tool.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from functools import lru_cache
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from .errors import InputError

CHANNELS = ("a_seat", "a_base", "x_rel")
KEYS = ("gain", "skew_s", "highpass_hz", "lowpass_hz", "lowpass_order", "offset", "drift_per_s")
SCHEMA = "seat-env/sensors/1"
#: Accepted ranges (a value outside is a typo or a unit mix-up, not a sensor).
GAIN_RANGE = (0.05, 20.0)
MAX_SKEW_S = 0.5
HIGHPASS_RANGE_HZ = (1e-4, 50.0)
LOWPASS_MIN_HZ = 0.5
LOWPASS_ORDERS = (1, 2, 3, 4)
#: Fractional delay: half-length (taps each side) and Kaiser beta of the windowed sinc.
SINC_HALF, SINC_BETA = 32, 8.0
#: Regularised inverse of the filters: 1/H where |H| >> INV_EPS, rolled off below it
#: (order INV_ORDER): the base input is not rebuilt where the channel kept nothing of it.
INV_EPS, INV_ORDER = 0.1, 4


@dataclass(frozen=True)
class ChannelChain:
    """One channel's chain (see the module's table); the default is ideal."""

    gain: float = 1.0
    skew_s: float = 0.0
    highpass_hz: float | None = None
    lowpass_hz: float | None = None
    lowpass_order: int | None = None
    offset: float = 0.0
    drift_per_s: float = 0.0

    def __post_init__(self) -> None:
        for name in ("gain", "skew_s", "offset", "drift_per_s", "highpass_hz", "lowpass_hz"):
            v = getattr(self, name)
            if v is None and name in ("highpass_hz", "lowpass_hz"):
                continue
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise InputError(f"{name}: expected a finite number, got {v!r}")
            object.__setattr__(self, name, float(v))
        if not GAIN_RANGE[0] <= self.gain <= GAIN_RANGE[1]:
            raise InputError(f"gain: {self.gain:g} is outside {GAIN_RANGE[0]:g}-{GAIN_RANGE[1]:g} "
                             "(a sensitivity error, recorded / true)")
        if abs(self.skew_s) > MAX_SKEW_S:
            raise InputError(f"skew_s: {self.skew_s:g} s is beyond +-{MAX_SKEW_S:g} s (is it in ms?)")
        if self.highpass_hz is not None and not HIGHPASS_RANGE_HZ[0] <= self.highpass_hz <= HIGHPASS_RANGE_HZ[1]:
            raise InputError(f"highpass_hz: {self.highpass_hz:g} Hz is outside {HIGHPASS_RANGE_HZ[0]:g}-"
                             f"{HIGHPASS_RANGE_HZ[1]:g} Hz")
        self._check_lowpass()

    def _check_lowpass(self) -> None:
        order = self.lowpass_order
        if self.lowpass_hz is None:
            if order is not None:
                raise InputError("lowpass_order: given without lowpass_hz")
            return
        if self.lowpass_hz < LOWPASS_MIN_HZ:
            raise InputError(f"lowpass_hz: {self.lowpass_hz:g} Hz is below {LOWPASS_MIN_HZ:g} Hz")
        if order is None:
            object.__setattr__(self, "lowpass_order", 1)
        elif isinstance(order, bool) or not isinstance(order, (int, float)) or order not in LOWPASS_ORDERS:
            raise InputError(f"lowpass_order: expected 1, 2, 3 or 4, got {order!r}")
        object.__setattr__(self, "lowpass_order", int(self.lowpass_order))

    # -- what it is -----------------------------------------------------------
    @property
    def is_ideal(self) -> bool:
        return self == _IDEAL_CHANNEL

    def to_mapping(self) -> dict[str, float | int]:
        """The keys that differ from the ideal channel (the file's form)."""
        out: dict[str, float | int] = {}
        for f in fields(self):
            v = getattr(self, f.name)
            if v != f.default:
                out[f.name] = v
        return out

    def replace(self, **changes: Any) -> "ChannelChain":
        d = {f.name: getattr(self, f.name) for f in fields(self)}
        d.update(changes)
        return ChannelChain(**d)

    # -- frequency domain -----------------------------------------------------
    def filter_sos(self, fs: float) -> list[np.ndarray]:
        """Second-order sections of the high-pass and the low-pass at rate ``fs`` (in order)."""
        out = []
        if self.highpass_hz is not None:
            _check_corner("highpass_hz", self.highpass_hz, fs)
            out.append(_butter_sos(1, self.highpass_hz, "highpass", float(fs)).copy())
        if self.lowpass_hz is not None:
            _check_corner("lowpass_hz", self.lowpass_hz, fs)
            out.append(_butter_sos(self.lowpass_order, self.lowpass_hz, "lowpass", float(fs)).copy())
        return out

    def filter_response(self, f: np.ndarray, fs: float) -> np.ndarray:
        """Complex response of the filters alone (no gain, no skew) at ``f`` Hz: the
        Butterworth prototypes at the bilinear transform's warped frequency, which is what
        :meth:`filter_sos` gives (``scipy.signal.butter`` pre-warps the corner)."""
        f = np.asarray(f, dtype=float)
        H = np.ones(f.shape, dtype=complex)
        if self.highpass_hz is not None:
            _check_corner("highpass_hz", self.highpass_hz, fs)
            jw = 1j * _warped(f, fs) / _warped(self.highpass_hz, fs)
            H = H * jw / (jw + 1.0)
        if self.lowpass_hz is not None:
            _check_corner("lowpass_hz", self.lowpass_hz, fs)
            jw = 1j * _warped(f, fs) / _warped(self.lowpass_hz, fs)
            n = self.lowpass_order
            for k in range(n):
                p = np.exp(1j * np.pi * (2 * k + n + 1) / (2 * n))
                H = H * (-p) / (jw - p)
        return H

    def response(self, f: np.ndarray, fs: float) -> np.ndarray:
        """Complex response recorded / true of the whole chain at ``f`` Hz (rate ``fs``)."""
        f = np.asarray(f, dtype=float)
        return self.gain * np.exp(-2j * np.pi * f * self.skew_s) * self.filter_response(f, fs)

    # -- time domain ----------------------------------------------------------
    def apply(self, x: np.ndarray, fs: float) -> np.ndarray:
        """The recorded signal of a true signal ``x`` sampled at ``fs`` (from rest at t = 0)."""
        from scipy.signal import sosfilt

        y = np.asarray(x, dtype=float)
        if self.skew_s != 0.0:
            y = fractional_delay(y, self.skew_s * fs)
        for sos in self.filter_sos(fs):
            y = sosfilt(sos, y)
        if self.gain != 1.0:
            y = self.gain * y
        if self.offset != 0.0 or self.drift_per_s != 0.0:
            y = y + (self.offset + self.drift_per_s * np.arange(y.size) / fs)
        return np.array(y, dtype=float, copy=True) if y is x else y

    def invert(self, y: np.ndarray, fs: float) -> np.ndarray:
        """The true signal behind a recorded ``y``: offset and drift removed, then the
        inverse response in the frequency domain (zero-padded), regularised where the
        filters kept less than :data:`INV_EPS` of the signal."""
        y = np.asarray(y, dtype=float)
        z = y - (self.offset + self.drift_per_s * np.arange(y.size) / fs)
        if self.gain == 1.0 and self.skew_s == 0.0 and self.highpass_hz is None and self.lowpass_hz is None:
            return np.array(z, dtype=float, copy=True)
        n = z.size
        pad = int(math.ceil(abs(self.skew_s) * fs)) + 4 * SINC_HALF
        nfft = 1 << int(math.ceil(math.log2(n + pad)))
        f = np.fft.rfftfreq(nfft, 1.0 / fs)
        Hf = self.filter_response(f, fs)
        mag = np.abs(Hf)
        with np.errstate(divide="ignore", invalid="ignore"):
            inv_f = np.where(mag > 0, np.conj(Hf) * mag ** (INV_ORDER - 2) / (mag ** INV_ORDER + INV_EPS ** INV_ORDER),
                             0.0)
        inv = inv_f * np.exp(2j * np.pi * f * self.skew_s) / self.gain
        return np.fft.irfft(np.fft.rfft(z, nfft) * inv, nfft)[:n]


#: The ideal channel (what :attr:`ChannelChain.is_ideal` compares with).
_IDEAL_CHANNEL = ChannelChain()


def apply_dynamics(x: np.ndarray, fs: float, *chains: ChannelChain) -> np.ndarray:
    """``x`` through the gains, skews and filters of ``chains`` one after the other
    (offsets and drifts left out: the LTI part, as the kinematic identity sees it)."""
    from scipy.signal import sosfilt

    y = np.asarray(x, dtype=float)
    skew = sum(c.skew_s for c in chains)
    if skew != 0.0:
        y = fractional_delay(y, skew * fs)
    for c in chains:
        for sos in c.filter_sos(fs):
            y = sosfilt(sos, y)
    gain = math.prod(c.gain for c in chains)
    return gain * y if gain != 1.0 else np.array(y, dtype=float, copy=True)


@lru_cache(maxsize=256)
def _butter_sos(order: int, fc: float, btype: str, fs: float) -> np.ndarray:
    """``scipy.signal.butter`` as second-order sections, designed once per corner and rate (a
    fit filters through the same few chains many times)."""
    from scipy.signal import butter

    return butter(order, fc, btype=btype, fs=fs, output="sos")


def _warped(f, fs: float):
    """The analog frequency the bilinear transform maps ``f`` Hz to (up to a common factor)."""
    return np.tan(np.pi * np.asarray(f, dtype=float) / fs)


def _check_corner(key: str, fc: float, fs: float) -> None:
    if not fc < 0.45 * fs:
        raise InputError(f"{key}: {fc:g} Hz is not below 0.45 x the run's sample rate ({fs:g} Hz)")


def fractional_delay(x: np.ndarray, d: float) -> np.ndarray:
    """``x`` delayed by ``d`` samples (any real ``d``; ``x`` is zero before its start and
    after its end): integer part by a shift, fractional part by a Kaiser-windowed sinc
    of 2 x :data:`SINC_HALF` taps normalised to unit gain at DC."""
    x = np.asarray(x, dtype=float)
    n_int = int(math.floor(d))
    frac = d - n_int
    if frac > 1e-12:
        j = np.arange(-SINC_HALF + 1, SINC_HALF + 1)
        h = np.sinc(j - frac) * np.kaiser(2 * SINC_HALF, SINC_BETA)
        h /= h.sum()
        # y[n] = sum_j h_j x[n - j] = (h * x)[n + SINC_HALF - 1] (h's first tap is j = 1 - SINC_HALF)
        x = np.convolve(x, h)[SINC_HALF - 1:SINC_HALF - 1 + x.size]
    out = np.zeros_like(x)
    if n_int >= 0:
        if n_int < x.size:
            out[n_int:] = x[:x.size - n_int]
    elif -n_int < x.size:
        out[:x.size + n_int] = x[-n_int:]
    return out


@dataclass(frozen=True)
class SensorChain:
    """The three channels' chains (ideal by default)."""

    a_seat: ChannelChain = field(default_factory=ChannelChain)
    a_base: ChannelChain = field(default_factory=ChannelChain)
    x_rel: ChannelChain = field(default_factory=ChannelChain)

    def channel(self, name: str) -> ChannelChain:
        if name not in CHANNELS:
            raise InputError(f"unknown channel {name!r} (known: {', '.join(CHANNELS)})")
        return getattr(self, name)

    @property
    def is_ideal(self) -> bool:
        return all(getattr(self, c).is_ideal for c in CHANNELS)

    def check_rate(self, fs: float, source: str) -> None:
        """Refuse, naming ``source`` and the channel, a filter corner the sample rate ``fs``
        cannot hold (a corner must lie below 0.45 fs)."""
        for c in CHANNELS:
            ch = getattr(self, c)
            for key in ("highpass_hz", "lowpass_hz"):
                fc = getattr(ch, key)
                if fc is not None and not fc < 0.45 * fs:
                    raise InputError(f"{source}: {c}.{key}: {fc:g} Hz is not below 0.45 x the run's sample "
                                     f"rate ({fs:g} Hz)")

    def faulty(self) -> list[str]:
        """Channels whose chain is not ideal, in :data:`CHANNELS` order."""
        return [c for c in CHANNELS if not getattr(self, c).is_ideal]

    def replace(self, **channels: ChannelChain) -> "SensorChain":
        d = {c: getattr(self, c) for c in CHANNELS}
        d.update(channels)
        return SensorChain(**d)

    def to_mapping(self) -> dict[str, dict]:
        return {c: getattr(self, c).to_mapping() for c in CHANNELS}

    def record_outputs(self, a_seat: np.ndarray, x_rel: np.ndarray, fs: float) -> tuple[np.ndarray, np.ndarray]:
        """A model's true seat acceleration and stroke as this stand would record them."""
        return self.a_seat.apply(a_seat, fs), self.x_rel.apply(x_rel, fs)

    def base_input(self, a_base_recorded: np.ndarray, fs: float) -> np.ndarray:
        """The true base acceleration behind the recorded one (the model's input)."""
        return self.a_base.invert(a_base_recorded, fs)


IDEAL = SensorChain()


# ------------------------------------------------------------------ the sensors file

def chain_from_mapping(data: Any, source: str = "<mapping>") -> SensorChain:
    """A :class:`SensorChain` from the sensors file's content; every refusal is one line
    naming ``source`` and the key."""
    if data is None:
        raise InputError(f"{source}: empty sensors file (expected a mapping of channels {', '.join(CHANNELS)})")
    if not isinstance(data, Mapping):
        raise InputError(f"{source}: expected a mapping of channels ({', '.join(CHANNELS)}), "
                         f"got {type(data).__name__}")
    schema = data.get("schema", SCHEMA)
    if schema != SCHEMA:
        raise InputError(f"{source}: schema: {schema!r} is not {SCHEMA!r}")
    channels = {}
    for key, value in data.items():
        if key == "schema":
            continue
        if key not in CHANNELS:
            raise InputError(f"{source}: unknown channel {str(key)!r} (known: {', '.join(CHANNELS)})")
        channels[key] = _channel_from_mapping(value, f"{source}: {key}")
    return SensorChain(**channels)


def _channel_from_mapping(value: Any, where: str) -> ChannelChain:
    if value is None:
        return ChannelChain()
    if not isinstance(value, Mapping):
        raise InputError(f"{where}: expected a mapping of {', '.join(KEYS)}, got {type(value).__name__}")
    kwargs = {}
    for k, v in value.items():
        if k not in KEYS:
            raise InputError(f"{where}: unknown key {str(k)!r} (known: {', '.join(KEYS)})")
        kwargs[k] = _number(v, f"{where}.{k}")
    try:
        return ChannelChain(**kwargs)
    except InputError as exc:
        raise InputError(f"{where}.{exc}") from None


def _number(v: Any, where: str):
    if isinstance(v, str):
        try:
            v = float(v.strip())           # YAML 1.1 reads 1e-3 (no dot) as a string
        except ValueError:
            raise InputError(f"{where}: {v!r} is not a number") from None
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise InputError(f"{where}: expected a number, got {v!r}")
    if not math.isfinite(v):
        raise InputError(f"{where}: {v!r} is not finite")
    return v


def read_sensors(path: str | Path) -> SensorChain:
    """Read and check a sensors file (YAML, safe loading)."""
    from .config import read_yaml

    p = Path(path)
    if not p.is_file():
        raise InputError(f"{p}: no such sensors file")
    return chain_from_mapping(read_yaml(p), str(p))


def _yaml_number(v: float | int) -> str:
    if isinstance(v, int):
        return str(v)
    text = repr(float(v))
    mant, e, exp = text.partition("e")
    if e and "." not in mant:
        text = f"{mant}.0e{exp}"          # a float in YAML 1.1 needs the dot
    return text


def sensors_text(chain: SensorChain, header: str = "", notes: Mapping[str, Mapping[str, str]] | None = None) -> str:
    """The sensors file of ``chain``: ``header`` lines as comments, one mapping per channel
    (``{}`` for an ideal one), ``notes[channel][key]`` as a comment beside a value."""
    lines = [f"# {ln}" if ln else "#" for ln in header.splitlines()] if header else []
    lines.append(f"schema: {SCHEMA}")
    for c in CHANNELS:
        m = getattr(chain, c).to_mapping()
        if not m:
            lines.append(f"{c}: {{}}")
            continue
        lines.append(f"{c}:")
        for k in KEYS:
            if k in m:
                note = (notes or {}).get(c, {}).get(k)
                lines.append(f"  {k}: {_yaml_number(m[k])}" + (f"  # {note}" if note else ""))
    return "\n".join(lines) + "\n"


def write_sensors(path: str | Path, chain: SensorChain, header: str = "",
                  notes: Mapping[str, Mapping[str, str]] | None = None) -> Path:
    """Write the sensors file whole or not at all; :func:`read_sensors` reads it back exactly."""
    from .atomic import write_text

    write_text(path, sensors_text(chain, header, notes))
    return Path(path)

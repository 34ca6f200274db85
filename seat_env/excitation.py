"""Base excitation: the test stand's band-limited white noise, or a recorded signal.

The noise is synthesised in the frequency domain (flat acceleration amplitude,
random phase, nothing outside the band), as a displacement so that the stand's
stroke stays bounded, then faded in over ``ramp_s`` with a quintic smooth-step so
that the stand starts at rest (displacement, velocity and acceleration all
zero at t = 0). It is finally scaled to the exact RMS acceleration asked for.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import InputError

#: The paper's band (0.5-10 Hz) and intensities (RMS acceleration, m/s^2).
PAPER_BAND_HZ = (0.5, 10.0)
PAPER_RMS = (1.02, 1.36, 1.91)


@dataclass(frozen=True)
class Excitation:
    """Base motion sampled at ``fs`` (Hz): acceleration (m/s^2), and where known
    velocity (m/s) and displacement (m) of the platform."""

    fs: float
    a_base: np.ndarray
    v_base: np.ndarray | None = None
    q_base: np.ndarray | None = None

    @property
    def t(self) -> np.ndarray:
        return np.arange(self.a_base.size) / self.fs

    @property
    def duration_s(self) -> float:
        return self.a_base.size / self.fs

    @property
    def rms(self) -> float:
        return float(np.sqrt(np.mean(self.a_base ** 2)))


def _smoothstep(t: np.ndarray, ramp_s: float):
    """Quintic fade-in w(t) and its first two derivatives."""
    if ramp_s <= 0:
        one = np.ones_like(t)
        return one, 0 * one, 0 * one
    tau = np.clip(t / ramp_s, 0.0, 1.0)
    inside = (t < ramp_s).astype(float)
    w = tau ** 3 * (10 - 15 * tau + 6 * tau ** 2)
    dw = 30 * tau ** 2 * (1 - tau) ** 2 / ramp_s * inside
    ddw = 60 * tau * (1 - tau) * (1 - 2 * tau) / ramp_s ** 2 * inside
    return w, dw, ddw


def white_noise(rms_ms2: float, duration_s: float, fs: float = 1000.0, seed: int | None = 0,
                band_hz: tuple[float, float] = PAPER_BAND_HZ, ramp_s: float = 1.0,
                max_stroke_m: float | None = None) -> Excitation:
    """Band-limited white-noise base acceleration of RMS exactly ``rms_ms2``.

    ``max_stroke_m``, when given, is the stand's displacement limit (+-): a signal
    that would exceed it is refused rather than clipped.
    """
    lo, hi = float(band_hz[0]), float(band_hz[1])
    if not (np.isfinite(rms_ms2) and rms_ms2 > 0):
        raise InputError(f"excitation: RMS must be a positive number, got {rms_ms2!r}")
    if not (np.isfinite(duration_s) and duration_s > 0):
        raise InputError(f"excitation: duration must be positive, got {duration_s!r} s")
    if not (np.isfinite(fs) and fs > 2 * hi):
        raise InputError(f"excitation: sample rate {fs!r} Hz must exceed twice the band's top {hi} Hz")
    if not (0 < lo < hi):
        raise InputError(f"excitation: band {band_hz!r} must satisfy 0 < low < high")
    n = int(round(duration_s * fs))
    if n * lo / fs < 1.0:
        raise InputError(f"excitation: {duration_s} s is too short for a band starting at {lo} Hz")
    rng = np.random.default_rng(seed)
    f = np.fft.rfftfreq(n, 1.0 / fs)
    in_band = (f >= lo) & (f <= hi)
    w = 2 * np.pi * f[in_band]
    spec_a = np.zeros(f.size, dtype=complex)
    spec_a[in_band] = np.exp(2j * np.pi * rng.random(int(in_band.sum())))
    spec_q = np.zeros_like(spec_a)
    spec_v = np.zeros_like(spec_a)
    spec_q[in_band] = -spec_a[in_band] / w ** 2
    spec_v[in_band] = spec_a[in_band] / (1j * w)
    q0, v0, a0 = (np.fft.irfft(s, n) for s in (spec_q, spec_v, spec_a))
    t = np.arange(n) / fs
    win, dwin, ddwin = _smoothstep(t, ramp_s)
    q = win * q0
    v = dwin * q0 + win * v0
    a = ddwin * q0 + 2 * dwin * v0 + win * a0
    scale = rms_ms2 / np.sqrt(np.mean(a ** 2))
    q, v, a = q * scale, v * scale, a * scale
    if max_stroke_m is not None and np.max(np.abs(q)) > max_stroke_m:
        raise InputError(f"excitation: base displacement reaches {np.max(np.abs(q)) * 1e3:.1f} mm, "
                         f"beyond the stand's +-{max_stroke_m * 1e3:.1f} mm")
    return Excitation(fs=float(fs), a_base=a, v_base=v, q_base=q)


def recorded(a_base, fs: float) -> Excitation:
    """A recorded base acceleration (e.g. a measured run's ``a_base``)."""
    a = np.asarray(a_base, dtype=float)
    if a.ndim != 1 or a.size < 2 or not np.all(np.isfinite(a)):
        raise InputError("recorded excitation: a_base must be a finite 1-D signal")
    return Excitation(fs=float(fs), a_base=a)


def from_run(path) -> Excitation:
    """The base acceleration of a measured run (``NAME.csv`` with its ``NAME.json``)."""
    from .runs import read_run

    run = read_run(path)
    return recorded(run.a_base, run.fs)

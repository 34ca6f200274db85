"""Base excitation: the test stand's band-limited white noise, or a recorded signal.

The noise is synthesised in the frequency domain (flat acceleration amplitude,
random phase, nothing outside the band), as a displacement so that the stand's
stroke stays bounded, then faded in over ``ramp_s`` with a quintic smooth-step so
that the stand starts at rest (displacement, velocity and acceleration all
zero at t = 0). It is finally scaled to the exact RMS acceleration asked for.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy import fft as sp_fft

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
    """Quintic fade-in w(t) on ``0 <= t < ramp_s`` and its first two derivatives."""
    tau = t / ramp_s
    w = tau ** 3 * (10 - 15 * tau + 6 * tau ** 2)
    dw = 30 * tau ** 2 * (1 - tau) ** 2 / ramp_s
    ddw = 60 * tau * (1 - tau) * (1 - 2 * tau) / ramp_s ** 2
    return w, dw, ddw


def _check(rms_ms2, duration_s: float, fs: float, band_hz) -> tuple[int, float, float]:
    lo, hi = float(band_hz[0]), float(band_hz[1])
    rms = np.atleast_1d(np.asarray(rms_ms2, dtype=float))
    if not (np.all(np.isfinite(rms)) and np.all(rms > 0)):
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
    return n, lo, hi


@lru_cache(maxsize=8)
def _head_basis(n_fft: int, i0: int, i1: int, m: int) -> np.ndarray:
    """``(2 / n_fft) exp(2 pi i k j / n_fft)`` for bins ``i0 <= k < i1`` and samples
    ``j < m``: the first ``m`` samples of an inverse real FFT whose spectrum is
    zero outside those bins, as one matrix product (the fade-in needs only those)."""
    k = np.arange(i0, i1)
    j = np.arange(m)
    E = (2.0 / n_fft) * np.exp(2j * np.pi * np.outer(k, j) / n_fft)
    E.flags.writeable = False
    return E


def white_noise_batch(rms_ms2, duration_s: float, fs: float, seeds, band_hz=PAPER_BAND_HZ,
                      ramp_s: float = 1.0, with_motion: bool = False):
    """Rows of :func:`white_noise` (one per seed, RMS per row) in one batched FFT.

    Returns ``a`` (B x n), or ``(a, v, q)`` with ``with_motion``; row ``b`` equals
    ``white_noise(rms_ms2[b], duration_s, fs, seeds[b], ...)`` bit for bit. The
    fade-in needs the displacement and velocity over its first ``ramp_s`` only:
    they come from a matrix product on the in-band bins, not from two more FFTs."""
    n, lo, hi = _check(rms_ms2, duration_s, fs, band_hz)
    seeds = list(seeds)
    rms = np.broadcast_to(np.asarray(rms_ms2, dtype=float), (len(seeds),))
    n_fft = sp_fft.next_fast_len(n, real=True)  # synthesised on a fast FFT length, then cut to n
    f = np.fft.rfftfreq(n_fft, 1.0 / fs)
    i0, i1 = int(np.searchsorted(f, lo, "left")), int(np.searchsorted(f, hi, "right"))  # f[i0:i1] in band
    w = 2 * np.pi * f[i0:i1]
    phases = np.stack([np.random.default_rng(s).random(i1 - i0) for s in seeds])
    band_a = np.exp(2j * np.pi * phases)
    spec_a = np.zeros((len(seeds), f.size), dtype=complex)
    spec_a[:, i0:i1] = band_a
    a = sp_fft.irfft(spec_a, n_fft, axis=-1, workers=-1)[:, :n]
    del spec_a
    band_q, band_v = -band_a / w ** 2, band_a / (1j * w)
    if with_motion:
        spec = np.zeros((len(seeds), f.size), dtype=complex)
        spec[:, i0:i1] = band_q
        q = sp_fft.irfft(spec, n_fft, axis=-1, workers=-1)[:, :n]
        spec[:, i0:i1] = band_v
        v = sp_fft.irfft(spec, n_fft, axis=-1, workers=-1)[:, :n]
        del spec
    if ramp_s > 0:
        m = min(n, int(np.ceil(ramp_s * fs)))
        E = _head_basis(n_fft, i0, i1, m)
        # row by row: the same product for every row, whatever the batch (bit for bit)
        q0 = np.stack([(row @ E).real for row in band_q])
        v0 = np.stack([(row @ E).real for row in band_v])
        t = np.arange(m) / fs
        win, dwin, ddwin = _smoothstep(t, ramp_s)
        a[:, :m] = ddwin * q0 + 2 * dwin * v0 + win * a[:, :m]
        if with_motion:
            q[:, :m] = win * q0
            v[:, :m] = dwin * q0 + win * v0
    scale = (rms / np.sqrt(np.mean(a ** 2, axis=-1)))[:, None]
    a = a * scale
    if not with_motion:
        return a
    return a, v * scale, q * scale


def white_noise(rms_ms2: float, duration_s: float, fs: float = 1000.0, seed: int | None = 0,
                band_hz: tuple[float, float] = PAPER_BAND_HZ, ramp_s: float = 1.0,
                max_stroke_m: float | None = None) -> Excitation:
    """Band-limited white-noise base acceleration of RMS exactly ``rms_ms2``.

    ``max_stroke_m``, when given, is the stand's displacement limit (+-): a signal
    that would exceed it is refused rather than clipped.
    """
    if isinstance(rms_ms2, (list, tuple, np.ndarray)):
        raise InputError("excitation: one RMS value expected (use white_noise_batch for several)")
    a, v, q = white_noise_batch([rms_ms2], duration_s, fs, [seed], band_hz, ramp_s, with_motion=True)
    if max_stroke_m is not None and np.max(np.abs(q)) > max_stroke_m:
        raise InputError(f"excitation: base displacement reaches {np.max(np.abs(q)) * 1e3:.1f} mm, "
                         f"beyond the stand's +-{max_stroke_m * 1e3:.1f} mm")
    return Excitation(fs=float(fs), a_base=a[0], v_base=v[0], q_base=q[0])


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

"""Vibration criteria: ISO 2631-1 Wd weighting, TFE, s_tx, PSD, transmissibility.

Wd (ISO 2631-1:1997, Annex A, fore-aft axes) is the product of a band limit
(2nd-order Butterworth high-pass at f1 = 0.4 Hz and low-pass at f2 = 100 Hz) and
the acceleration-velocity transition
``Ht(s) = (1 + s/w3) / (1 + s/(Q4 w4) + s^2/w4^2)`` with f3 = f4 = 2 Hz, Q4 = 0.63;
no upward step, gain 1.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy import signal

from .errors import InputError

WD_F1, WD_F2, WD_F3, WD_F4, WD_Q4 = 0.4, 100.0, 2.0, 2.0, 0.63
_Q_BAND = 1.0 / np.sqrt(2.0)

#: Seconds dropped at the start of a run before any RMS (spec: filter and plant start-up).
SKIP_S = 2.0

#: ISO 2631-1:1997 Table 3, Wd weighting factors at the nominal one-third-octave
#: frequencies 0.1-125 Hz (Hz -> factor; the seat band lies far inside). The 10 Hz
#: entry (0.212) disagrees with the standard's own filter (0.2017).
ISO_WD_TABLE = {
    0.1: 0.0624, 0.125: 0.0973, 0.16: 0.158, 0.2: 0.243, 0.25: 0.365, 0.315: 0.530,
    0.4: 0.713, 0.5: 0.853, 0.63: 0.944, 0.8: 0.992, 1.0: 1.011, 1.25: 1.008,
    1.6: 0.968, 2.0: 0.890, 2.5: 0.776, 3.15: 0.642, 4.0: 0.512, 5.0: 0.409,
    6.3: 0.323, 8.0: 0.253, 10.0: 0.212, 12.5: 0.161, 16.0: 0.125, 20.0: 0.100,
    25.0: 0.0800, 31.5: 0.0632, 40.0: 0.0494, 50.0: 0.0388, 63.0: 0.0295, 80.0: 0.0211,
    100.0: 0.0141, 125.0: 0.00863,
}


def _analog_sections(w1: float, w2: float | None, w3: float, w4: float):
    """(b, a) polynomials in s of the Wd sections for the given corner frequencies (rad/s)."""
    q = _Q_BAND
    sections = [([1.0, 0.0, 0.0], [1.0, w1 / q, w1 * w1])]                   # high-pass
    if w2 is not None:
        sections.append(([w2 * w2], [1.0, w2 / q, w2 * w2]))                 # low-pass
    sections.append(([1.0 / w3, 1.0], [1.0 / (w4 * w4), 1.0 / (WD_Q4 * w4), 1.0]))  # transition
    return sections


def wd_gain(f) -> np.ndarray:
    """|Wd(j 2 pi f)|: the analogue weighting's gain at frequencies ``f`` (Hz)."""
    f = np.asarray(f, dtype=float)
    s = 2j * np.pi * f
    h = np.ones_like(s)
    for b, a in _analog_sections(*(2 * np.pi * np.array([WD_F1, WD_F2, WD_F3, WD_F4]))):
        h = h * np.polyval(b, s) / np.polyval(a, s)
    return np.abs(h)


@lru_cache(maxsize=32)
def _wd_sos_cached(fs: float) -> np.ndarray:
    def warp(f_hz: float) -> float:
        return 2.0 * fs * np.tan(np.pi * f_hz / fs)

    w2 = warp(WD_F2) if WD_F2 < 0.45 * fs else None
    sos = []
    for b, a in _analog_sections(warp(WD_F1), w2, warp(WD_F3), warp(WD_F4)):
        bz, az = signal.bilinear(b, a, fs)
        bz = np.concatenate([np.zeros(3 - len(bz)), bz]) if len(bz) < 3 else bz
        sos.append(np.concatenate([bz / az[0], az / az[0]]))
    return np.array(sos)


def wd_sos(fs: float) -> np.ndarray:
    """Digital Wd filter at sample rate ``fs`` as second-order sections.

    Each section is mapped by the bilinear transform pre-warped at its own corner,
    so the corners sit exactly where the standard puts them. Below
    ``fs = 222 Hz`` the 100 Hz band limit cannot be represented and is left
    out; it changes the gain below 20 Hz by less than 0.2 %.
    """
    if not np.isfinite(fs) or fs <= 4 * WD_F3:
        raise InputError(f"Wd filter: sample rate {fs!r} Hz is too low")
    return _wd_sos_cached(float(fs)).copy()


def wd_filter(a, fs: float) -> np.ndarray:
    """Wd-weighted acceleration (the filter run from rest, along the last axis)."""
    return signal.sosfilt(wd_sos(fs), np.asarray(a, dtype=float))


def weighted_rms(a, fs: float, skip_s: float = SKIP_S) -> float:
    aw = wd_filter(a, fs)
    n0 = int(round(skip_s * fs))
    if n0 >= aw.size:
        raise InputError(f"run of {aw.size / fs:.2f} s is shorter than the {skip_s} s start-up skip")
    return float(np.sqrt(np.mean(aw[n0:] ** 2)))


def tfe(a_seat, a_base, fs: float, skip_s: float = SKIP_S) -> float:
    """Vibration transfer coefficient TFE_x: Wd-weighted RMS of the seat over that of the base."""
    return weighted_rms(a_seat, fs, skip_s) / weighted_rms(a_base, fs, skip_s)


def s_tx_mm(x_rel) -> float:
    """Maximum relative displacement s_tx (stroke used, max - min), in mm."""
    x = np.asarray(x_rel, dtype=float)
    return float((x.max() - x.min()) * 1e3)


def _nperseg(n: int, fs: float, seg_s: float) -> int:
    return int(min(n, max(16, round(seg_s * fs))))


def psd(a, fs: float, seg_s: float = 10.0, skip_s: float = SKIP_S):
    """One-sided Welch PSD (Hann, 50 % overlap), ``(f, Pxx)`` in units^2/Hz."""
    a = np.asarray(a, dtype=float)[int(round(skip_s * fs)):]
    return signal.welch(a, fs=fs, nperseg=_nperseg(a.size, fs, seg_s))


def transmissibility(a_base, a_seat, fs: float, seg_s: float = 10.0, skip_s: float = SKIP_S):
    """H1 estimate ``|S_base,seat / S_base,base|`` (Welch segments, Hann), ``(f, |T|)``."""
    n0 = int(round(skip_s * fs))
    ab = np.asarray(a_base, dtype=float)[n0:]
    aseat = np.asarray(a_seat, dtype=float)[n0:]
    nper = _nperseg(ab.size, fs, seg_s)
    f, pxx = signal.welch(ab, fs=fs, nperseg=nper)
    _, pxy = signal.csd(ab, aseat, fs=fs, nperseg=nper)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.abs(pxy) / pxx
    return f, t


def third_octave_centres(f_lo: float = 0.5, f_hi: float = 10.0) -> np.ndarray:
    """Exact base-10 one-third-octave centres 10^(n/10) Hz within [f_lo, f_hi]."""
    n = np.arange(np.ceil(10 * np.log10(f_lo) - 1e-9), np.floor(10 * np.log10(f_hi) + 1e-9) + 1)
    return 10.0 ** (n / 10.0)


@dataclass(frozen=True)
class Criteria:
    """The paper's criteria of one run."""

    tfe: float
    s_tx_mm: float
    rms_base: float

    def as_dict(self) -> dict[str, float]:
        return {"tfe": self.tfe, "s_tx_mm": self.s_tx_mm, "rms_ms2": self.rms_base}


def criteria(a_base, a_seat, x_rel, fs: float, skip_s: float = SKIP_S) -> Criteria:
    ab = np.asarray(a_base, dtype=float)
    return Criteria(tfe(a_seat, ab, fs, skip_s), s_tx_mm(x_rel), float(np.sqrt(np.mean(ab ** 2))))

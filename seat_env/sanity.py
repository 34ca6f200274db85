"""Physical sanity of measured runs: what the data contract's format checks cannot
see (``docs/formats/measured-runs.md``, "Physical sanity"; thresholds below).

- a **dead channel**: ``a_base``, ``a_seat`` or ``x_rel`` constant (peak to peak
  below :data:`DEAD_PTP`) -- an error;
- the **kinematic identity** ``a_seat - a_base = d^2 x_rel / dt^2``, judged
  against the record's own noise (:func:`seat_env.kinematics.check`): broken
  beyond :data:`KIN_WARN_FACTOR` times the statistic's limit, a warning (a
  fault of the measurement chain, which ``seat-env diagnose`` fits and
  reports); a gross mix-up besides (a misfit of :data:`KIN_ERROR` of the
  signal or more, with the pattern of swapped columns, accelerations in g, a
  sign or a stroke not in m: the least-squares gain of ``a_seat - a_base`` on
  ``x_rel''`` in :data:`KIN_BAND_HZ`), an error;
- **accelerations that look like g**: besides the identity's gain of ~1/9.81, a
  mean of ``a_base`` or ``a_seat`` within :data:`GRAVITY_BAND` m/s^2 of 9.81 (a
  tilted or vertical axis) -- a warning;
- ``u`` **outside the driver's range**: beyond the sidecar's ``u_min``/``u_max``
  by more than :data:`U_TOL` of the span -- an error; without them, beyond
  :data:`DRIVER_RANGE_V` -- a warning;
- a **weak excitation**: RMS of ``a_base`` (mean removed) below
  :data:`WEAK_BASE_RMS` m/s^2 (the stand barely moved; the spectra are noise) -- a warning;
- **the same run twice** (:func:`same_content_pairs`: equal length, rate and
  samples within :data:`SAME_RTOL` of each channel's spread), whatever the names.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Iterator, Sequence

import numpy as np

#: Peak-to-peak below which a channel is dead (constant), per column, SI.
DEAD_PTP = {"a_base": 1e-4, "a_seat": 1e-4, "x_rel": 1e-7}
#: Band in which the kinematic identity is compared, Hz (inside the stand's 0.5-10 Hz).
KIN_BAND_HZ = (1.0, 8.0)
#: Misfit |K - 1| (median over bands) of a gross mix-up, and the factor over the identity
#: statistic's limit (false-alarm rate kinematics.ALPHA for one band set) beyond which a run is
#: flagged: a single run's noise estimate has few degrees of freedom, so the warning is kept for
#: what no noise explains (a 1.5 % gain error of a 60 s run at 1 m/s^2 and above).
KIN_ERROR, KIN_WARN_FACTOR = 0.5, 2.0
#: Band-passed RMS of a_seat - a_base below which the identity is not judged, m/s^2.
KIN_MIN_RMS = 0.01
G = 9.81
GRAVITY_BAND = 2.0
#: The driver's range assumed when the sidecar states none, V (the paper's 0-10 V driver).
DRIVER_RANGE_V = (0.0, 10.0)
U_TOL = 0.01
WEAK_BASE_RMS = 0.05
SAME_RTOL = 1e-6


@dataclass(frozen=True)
class Problem:
    error: bool
    text: str


def check_run(run, fs: float, locate: Callable[[int], str]) -> list[Problem]:
    """Every sanity problem of ``run`` (sampled at ``fs`` Hz); errors first."""
    problems: list[Problem] = []
    for name, ptp in DEAD_PTP.items():
        col = run.column(name)
        if float(np.ptp(col)) < ptp:
            problems.append(Problem(True, f"column {name!r} is constant ({float(col[0]):.6g} throughout): "
                                          "a dead sensor or an unconnected channel"))
    if problems:
        return problems
    base_rms = float(np.std(run.a_base))
    if base_rms < WEAK_BASE_RMS:
        problems.append(Problem(False, f"column 'a_base' has an RMS of only {base_rms:.3g} m/s^2: the stand barely "
                                       "excited the seat, so its spectra are mostly sensor noise"))
    problems += _kinematics(run, fs)
    problems += _gravity(run)
    problems += _driver_range(run, locate)
    return sorted(problems, key=lambda p: not p.error)


def _bandpass(x: np.ndarray, fs: float) -> np.ndarray:
    from scipy.signal import butter, sosfiltfilt

    sos = butter(2, KIN_BAND_HZ, btype="bandpass", fs=fs, output="sos")
    return sosfiltfilt(sos, x - x.mean())


def kinematic_gain(run, fs: float) -> tuple[float, float, float]:
    """``(gain, residual, rms)``: ``a_seat - a_base ~ gain * x_rel''`` in :data:`KIN_BAND_HZ`
    (least squares), the relative residual with gain 1, and the band RMS of
    ``a_seat - a_base`` (m/s^2)."""
    d = _bandpass(run.a_seat - run.a_base, fs)
    x = _bandpass(run.x_rel, fs)
    xdd = np.empty_like(x)
    xdd[1:-1] = (x[2:] - 2.0 * x[1:-1] + x[:-2]) * fs * fs
    xdd[0], xdd[-1] = xdd[1], xdd[-2]
    trim = min(int(fs), d.size // 10)  # the filter's start and end transients
    d, xdd = d[trim:d.size - trim], xdd[trim:xdd.size - trim]
    dd = float(np.dot(d, d))
    xx = float(np.dot(xdd, xdd))
    rms = float(np.sqrt(dd / max(d.size, 1)))
    if dd == 0.0 or xx == 0.0:
        return 0.0, float("inf"), rms
    gain = float(np.dot(d, xdd)) / xx
    resid = float(np.sqrt(np.dot(d - xdd, d - xdd) / dd))
    return gain, resid, rms


def _kinematics(run, fs: float) -> list[Problem]:
    from . import kinematics

    gain, _resid, rms = kinematic_gain(run, fs)
    if rms < KIN_MIN_RMS:
        return []
    chk = kinematics.check(run.a_seat, run.a_base, run.x_rel, fs)
    if not chk.statistic > KIN_WARN_FACTOR * chk.limit:
        return []
    gross = None
    if chk.deviation > KIN_ERROR:
        if gain < -0.5:
            gross = "are a_seat and a_base swapped, or x_rel of the opposite sign?"
        elif 0.5 / G < gain < 2.0 / G:
            gross = "are the accelerations in g? (multiply by 9.81 for m/s^2)"
        elif gain > 2.0:
            gross = "is x_rel in m?"
    mag, ph = np.nanmedian(chk.band_mag_db), np.nanmedian(chk.band_phase_deg)
    text = (f"columns 'a_seat', 'a_base', 'x_rel' break the kinematic identity a_seat - a_base = "
            f"d2x_rel/dt2 beyond their noise (gap {chk.gap_db:.2f} dB against a noise floor of "
            f"{chk.floor_db:.2f} dB over 0.5-10 Hz; a_seat against a_base + d2x_rel/dt2: {mag:+.2f} dB, "
            f"{ph:+.1f} deg; at {KIN_BAND_HZ[0]:g}-{KIN_BAND_HZ[1]:g} Hz a_seat - a_base = {gain:.3g} x "
            f"d2x_rel/dt2)")
    if gross is not None:
        return [Problem(True, f"{text} ({gross})")]
    return [Problem(False, f"{text}: a fault of the measurement chain (a sensitivity, a time skew, AC coupling "
                           "or a filter on one channel), which `seat-env diagnose` fits and reports; if none "
                           "explains it, do the columns come from one stand and one test?")]


def _gravity(run) -> list[Problem]:
    out = []
    for name in ("a_base", "a_seat"):
        mean = float(np.mean(run.column(name)))
        if abs(abs(mean) - G) < GRAVITY_BAND:
            out.append(Problem(False, f"column {name!r} has a mean of {mean:.3g} m/s^2, about 1 g: a tilted "
                                      "or vertical accelerometer axis? (the contract wants fore-aft)"))
    return out


def _driver_range(run, locate: Callable[[int], str]) -> list[Problem]:
    ctrl = run.meta.get("controller", {}) if isinstance(run.meta, dict) else {}
    stated = "u_min" in ctrl and "u_max" in ctrl
    lo, hi = (float(ctrl["u_min"]), float(ctrl["u_max"])) if stated else DRIVER_RANGE_V
    tol = U_TOL * max(hi - lo, 1.0)
    u = run.u
    k = int(np.argmax(np.maximum(lo - u, u - hi)))
    if lo - tol <= u[k] <= hi + tol:
        return []
    source = "the sidecar's controller states" if stated else "the driver's default range (the sidecar states none)"
    return [Problem(stated, f"{locate(k)}: column 'u': {float(u[k]):.6g} V is outside {lo:g}-{hi:g} V, "
                            f"{source}; the driver would clip it")]


def _same(a, b) -> bool:
    if a.t.size != b.t.size or abs(a.fs - b.fs) > 1e-9 * a.fs:
        return False
    for name in ("a_seat", "a_base", "x_rel", "u"):
        x, y = a.column(name), b.column(name)
        scale = max(float(np.std(x)), 1e-12)
        if not np.allclose(x, y, rtol=0.0, atol=SAME_RTOL * scale + 1e-12):
            return False
    return True


def same_content_pairs(first: Sequence, second: Sequence) -> Iterator[tuple]:
    """Pairs ``(a, b)``, ``a`` from ``first`` and ``b`` from ``second``, holding the same
    samples. Given one list twice, each unordered pair once."""
    one_list = first is second
    for j, b in enumerate(second):
        for i, a in enumerate(first):
            if one_list and i >= j:
                break
            if _same(a, b):
                yield a, b

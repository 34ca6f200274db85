"""Phase as evidence: the transmissibility's phase (and ``x_rel / a_base``) per band
beside the magnitude gap, each with its own noise floor, and the recorded
command against the controller's law.

Per run and bin, the complex ratio of model to measurement of the cross-spectrum
with the recorded base, ``L = ln(S_b,model / S_b,measured)`` (the same Welch
segments as :mod:`.gap`): its imaginary part is the phase error of ``T``; for
``x_rel`` its whole (magnitude and phase, 8.69 dB per neper or radian) is the
``x_rel / a_base`` error. Per band: the mean ``|.|`` over the excited bins, in
dB-equivalents (8.69 dB per radian, so that a phase error and a magnitude
error of the same relative size count alike; degrees beside). Floors: a
delete-one-segment jackknife of ``L``, as expected absolute errors, as for the
magnitude gap.

A control delay changes the closed loop (magnitude and phase of ``T``); a
skew of one channel changes only the record, and breaks the kinematic
identity, which the measurement-chain stage fits first (:mod:`.sensors`):
through the fitted chain no phase is left for a delay to explain.

:func:`command_lag`: for sky-hook runs, the sidecar's law (paper eq. 6-7)
evaluated on the measured signals (``v_rel`` from ``x_rel``, ``v_abs`` from
``a_seat`` by a leaky integrator at the project's default corner) and the
recorded ``u``: the lag that best aligns them (cross-correlation of their
changes, refined to a fraction of a sample), with a block-bootstrap interval.
A command lagging the law is a delay in sensing or computing, before the
command was recorded (the replay uses the recorded command, so it is already
in the model's input); a command that follows the law without lag leaves a
delay, if any, between the command and the damper.
"""

from __future__ import annotations

import math

import numpy as np

DB = 20.0 / math.log(10.0)
_EPS = 1e-300
#: Lags searched between the recorded command and the law, s.
LAG_RANGE_S = (-0.05, 0.15)
#: Blocks of the bootstrap of the lag, s, and draws.
LAG_BLOCK_S, LAG_DRAWS, LAG_SEED = 5.0, 200, 20170379


def log_ratio(cross_model: np.ndarray, cross_meas: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per-bin ``ln(sum model / sum measured)`` over segments and its jackknife SD
    (complex: the SDs of the real and the imaginary part)."""
    sm, sx = cross_model.sum(0), cross_meas.sum(0)
    full = _clog(sm, sx)
    k = cross_model.shape[0]
    if k < 3:
        nan = np.full(sm.shape, np.nan)
        return full, nan + 1j * nan
    loo = np.array([_clog(sm - cross_model[i], sx - cross_meas[i]) for i in range(k)]) - full
    loo = loo.real + 1j * np.angle(np.exp(1j * loo.imag))
    d = loo - loo.mean(0)
    c = (k - 1) / k
    return full, np.sqrt(c * np.sum(d.real ** 2, 0)) + 1j * np.sqrt(c * np.sum(d.imag ** 2, 0))


def _clog(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    r = a / np.where(np.abs(b) > _EPS, b, _EPS)
    return np.log(np.maximum(np.abs(r), _EPS)) + 1j * np.angle(r)


def band_stats(band_bins: list, L: np.ndarray, sd: np.ndarray, part: str) -> tuple[np.ndarray, ...]:
    """Per band: mean |error| (dB-equivalent), its floor, and the mean signed phase (degrees).
    ``part``: ``phase`` (the imaginary part of ``L``) or ``complex`` (all of it)."""
    nb = len(band_bins)
    ab, fl, sg = np.full(nb, np.nan), np.full(nb, np.nan), np.full(nb, np.nan)
    if part == "phase":
        err, esd = np.abs(L.imag), sd.imag * math.sqrt(2.0 / math.pi)
    else:
        err, esd = np.abs(L), np.hypot(sd.real, sd.imag) * math.sqrt(math.pi) / 2.0
    for j, b in enumerate(band_bins):
        if b.size:
            ab[j] = DB * float(np.mean(err[b]))
            fl[j] = DB * float(np.mean(esd[b]))
            sg[j] = math.degrees(float(np.mean(L.imag[b])))
    return ab, fl, sg


def run_phase(rd, Y_seat: np.ndarray, Y_x: np.ndarray) -> dict:
    """Phase evidence of one run: the model's seat and stroke segment spectra against the
    measurement's (``rd`` a :class:`~seat_env.diagnosis.gap.RunData`)."""
    Bc = np.conj(rd.Xb)
    L_t, sd_t = log_ratio(Bc * Y_seat, Bc * rd.Ym)
    L_x, sd_x = log_ratio(Bc * Y_x, Bc * rd.Xm)
    t_abs, t_floor, t_deg = band_stats(rd.band_bins, L_t, sd_t, "phase")
    x_abs, x_floor, x_deg = band_stats(rd.band_bins, L_x, sd_x, "complex")
    return {"t_abs": t_abs, "t_floor": t_floor, "t_deg": t_deg, "x_abs": x_abs, "x_floor": x_floor, "x_deg": x_deg}


# ------------------------------------------------------------------ the recorded command against the law

def skyhook_law(a_seat: np.ndarray, a_base: np.ndarray, x_rel: np.ndarray, fs: float, ctrl: dict,
                f_hp: float | None = None) -> np.ndarray | None:
    """The sidecar's sky-hook law (eq. 6-7) on measured signals, or None when the sidecar
    does not state it."""
    from scipy.signal import butter, lfilter, sosfiltfilt

    from ..filters import highpass_pole
    from ..sensors import F_HP_DEFAULT

    if str(ctrl.get("type")) != "skyhook" or not all(k in ctrl for k in ("g_sky", "u_min", "u_max")):
        return None
    fc = min(30.0, 0.3 * fs)
    lp = butter(2, fc, fs=fs, output="sos")
    v_rel = np.gradient(sosfiltfilt(lp, x_rel), 1.0 / fs)
    # the absolute velocity as the controller estimates it: the seat's inertial velocity through
    # a first-order high-pass (integrated from the seat accelerometer)
    pole = highpass_pole(F_HP_DEFAULT if f_hp is None else f_hp, 1.0 / fs)
    v = np.cumsum(sosfiltfilt(lp, a_seat - np.mean(a_seat))) / fs
    # y[k] = p (y[k-1] + v[k] - v[k-1]) from y[0] = 0 (filters.highpass_step)
    v_abs = lfilter([pole, -pole], [1.0, -pole], v, zi=[-pole * v[0]])[0]
    g, lo, hi = float(ctrl["g_sky"]), float(ctrl["u_min"]), float(ctrl["u_max"])
    u = np.where(v_abs * v_rel >= 0.0, g * np.abs(v_abs), lo)
    return np.clip(u, lo, hi)


def command_lag(u: np.ndarray, law: np.ndarray, fs: float, skip_s: float = 2.0) -> dict | None:
    """Lag (s, > 0: the command lags the law) that best aligns the recorded command with the
    law, by the correlation of their mean-removed values, with a 90 % block-bootstrap interval."""
    n0 = int(round(skip_s * fs))
    a = np.asarray(u[n0:], dtype=float) - np.mean(u[n0:])
    b = np.asarray(law[n0:], dtype=float) - np.mean(law[n0:])
    if a.size < int(4 * LAG_BLOCK_S * fs) + 2 * int(0.2 * fs) or np.std(a) == 0.0 or np.std(b) == 0.0:
        return None
    lags = np.arange(int(math.floor(LAG_RANGE_S[0] * fs)), int(math.ceil(LAG_RANGE_S[1] * fs)) + 1)
    trim = int(np.max(np.abs(lags)))
    blk = int(LAG_BLOCK_S * fs)
    nblk = (a.size - 2 * trim) // blk
    # per block (inside the lags' reach of both ends, so every lag sees the same samples), the
    # cross-correlation at every lag: the command at t against the law at t - lag
    cc = np.array([[float(a[trim + i * blk:trim + (i + 1) * blk] @ b[trim + i * blk - lag:trim + (i + 1) * blk - lag])
                    for lag in lags] for i in range(nblk)])
    best = _peak(cc.sum(0), lags, fs)
    rng = np.random.default_rng(LAG_SEED)
    draws = [_peak(cc[rng.integers(0, nblk, nblk)].sum(0), lags, fs) for _ in range(LAG_DRAWS)]
    used = slice(trim, trim + nblk * blk)
    corr = float(np.max(cc.sum(0)) / (np.linalg.norm(a[used]) * np.linalg.norm(b[used])))
    return {"lag_s": best, "interval_s": [float(np.quantile(draws, 0.05)), float(np.quantile(draws, 0.95))],
            "correlation": corr}


def _peak(c: np.ndarray, lags: np.ndarray, fs: float) -> float:
    """The lag of the correlation's peak, refined by a parabola through its neighbours, s."""
    k = int(np.argmax(c))
    frac = 0.0
    if 0 < k < c.size - 1:
        den = c[k - 1] - 2.0 * c[k] + c[k + 1]
        frac = 0.5 * (c[k - 1] - c[k + 1]) / den if den < 0 else 0.0
    return float((lags[k] + frac) / fs)


#: A command lag is a control delay when its 90 % interval lies above this (s), at least two samples.
LAG_MIN_S = 0.003


def run_lag(rd) -> dict | None:
    """The command-against-law lag of one run (``rd`` a RunData, through its chain: the law is
    evaluated on the true signals behind the recorded ones); None without a stated sky-hook law."""
    ctrl = rd.meta.get("controller", {}) if isinstance(rd.meta, dict) else {}
    ch = rd.chain
    law = skyhook_law(ch.a_seat.invert(rd.a_seat, rd.fs), rd.base_input, ch.x_rel.invert(rd.x_rel, rd.fs),
                      rd.fs, ctrl)
    if law is None:
        return None
    out = command_lag(rd.u, law, rd.fs)
    if out is not None:
        out["run"] = rd.name
    return out


def pooled_lag(items: list) -> dict | None:
    """Inverse-variance mean of per-run lags (SD from each 90 % interval) and its 90 % interval."""
    items = [x for x in items if x is not None]
    if not items:
        return None
    sd = np.array([max((x["interval_s"][1] - x["interval_s"][0]) / 3.29, 1e-5) for x in items])
    lag = np.array([x["lag_s"] for x in items])
    w = 1.0 / sd ** 2
    m = float(np.sum(w * lag) / np.sum(w))
    se = float(1.0 / math.sqrt(np.sum(w)))
    # runs that disagree beyond their own scatter widen the interval (a random-effects spread)
    spread = float(np.std(lag, ddof=1)) / math.sqrt(lag.size) if lag.size > 1 else 0.0
    se = max(se, spread)
    return {"lag_s": m, "interval_s": [m - 1.645 * se, m + 1.645 * se], "runs": [x["run"] for x in items]}


def command_evidence(fit_rds: list, held_rds: list) -> dict:
    """The recorded command against the sidecar's law, on the fit and the held-out runs, and
    whether it shows a delay before the command was recorded (both lags' intervals above
    :data:`LAG_MIN_S`)."""
    fit = pooled_lag([run_lag(rd) for rd in fit_rds])
    held = pooled_lag([run_lag(rd) for rd in held_rds])
    delayed = bool(fit and held and fit["interval_s"][0] > LAG_MIN_S and held["interval_s"][0] > LAG_MIN_S)
    return {"fit_runs": fit, "holdout": held, "delay_before_command": delayed,
            "rule": "sky-hook runs only: the law (eq. 6-7, the sidecar's g_sky, u_min, u_max) evaluated on the "
                    "measured signals through the fitted chain; lag of the recorded command behind it by "
                    "cross-correlation (5 s block bootstrap, 90 %); a delay before the command when the fit and "
                    f"held-out intervals both lie above {1e3 * LAG_MIN_S:g} ms"}

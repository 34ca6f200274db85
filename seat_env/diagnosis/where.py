"""Where the nominal model's gap is: band, runs, controller, time.

* ``band_hz``: the contiguous run of one-third-octave bands around the band of
  largest *excess* gap (mean over runs of the band's gap minus its noise
  floor), extended while neighbours keep at least :data:`BAND_SHARE` of that
  excess; reported as the nominal centres of its first and last band.
* ``runs``: the runs whose excess gap is at least :data:`RUN_SHARE` of the
  largest (at most three, largest first).
* ``controller``: a controller group (``constant``, ``skyhook``) *shows* the
  gap when its mean gap exceeds :data:`GROUP_FLOOR_MULTIPLE` times its noise
  floor and its excess is at least :data:`GROUP_SHARE` of the largest group's;
  the group's name when exactly one shows it (also when it is the only group
  in the runs), else ``all``.
* ``time_s``: each run is cut into overlapping windows; if the mean window
  gap rises steadily (Spearman rho >= :data:`TREND_RHO`) by more than three
  window noise floors and a quarter of its mean, the stretch where it grows
  ``[start, end]`` in seconds from the run's start; else ``None``.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from . import gap

BAND_SHARE = 0.5
RUN_SHARE = 0.7
MAX_RUNS = 3
GROUP_FLOOR_MULTIPLE = 2.0
GROUP_SHARE = 0.2
TREND_RHO = 0.8
N_WINDOWS = 6
MIN_WINDOW_S = 10.0


def band_profile(band_abs: np.ndarray, band_floor: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    with np.errstate(all="ignore"):
        return np.nanmean(band_abs, axis=0), np.nanmean(band_floor, axis=0)


def locate_band(profile: np.ndarray, floor: np.ndarray) -> tuple[int, int]:
    excess = np.where(np.isfinite(profile), profile - np.nan_to_num(floor), -np.inf)
    if not np.any(excess > 0):
        excess = np.where(np.isfinite(profile), profile, -np.inf)
    j = int(np.argmax(excess))
    top = excess[j]
    lo = hi = j
    while lo - 1 >= 0 and excess[lo - 1] >= BAND_SHARE * top:
        lo -= 1
    while hi + 1 < excess.size and excess[hi + 1] >= BAND_SHARE * top:
        hi += 1
    return lo, hi


def band_regions(profile: np.ndarray, floor: np.ndarray) -> list[tuple[int, int]]:
    """Every contiguous run of bands whose excess gap is at least BAND_SHARE of the largest,
    largest first (the first is :func:`locate_band`'s)."""
    excess = np.where(np.isfinite(profile), profile - np.nan_to_num(floor), -np.inf)
    if not np.any(excess > 0):
        return [locate_band(profile, floor)]
    top = float(np.max(excess))
    on = excess >= BAND_SHARE * top
    regions, j = [], 0
    while j < on.size:
        if on[j]:
            k = j
            while k + 1 < on.size and on[k + 1]:
                k += 1
            regions.append((j, k))
            j = k + 1
        else:
            j += 1
    return sorted(regions, key=lambda r: -float(np.max(excess[r[0]:r[1] + 1])))


def locate_runs(names: Sequence[str], run_gap: np.ndarray, run_floor: np.ndarray) -> list[str]:
    excess = run_gap - np.nan_to_num(run_floor)
    top = float(np.max(excess)) if excess.size else 0.0
    if top <= 0:
        excess, top = run_gap, float(np.max(run_gap))
    order = np.argsort(-excess)
    return [names[i] for i in order if excess[i] >= RUN_SHARE * top][:MAX_RUNS]


def locate_controller(controllers: Sequence[str], run_gap: np.ndarray, run_floor: np.ndarray) -> tuple[str, dict]:
    groups = {}
    for kind in ("constant", "skyhook"):
        idx = [i for i, c in enumerate(controllers) if c == kind]
        if idx:
            g = float(np.mean(run_gap[idx]))
            f = float(np.nanmean(run_floor[idx]))
            groups[kind] = {"gap_db": g, "floor_db": f, "runs": len(idx)}
    if not groups:
        return "all", groups
    top = max(v["gap_db"] - v["floor_db"] for v in groups.values())
    for v in groups.values():
        v["shows"] = bool(v["gap_db"] > GROUP_FLOOR_MULTIPLE * v["floor_db"]
                          and v["gap_db"] - v["floor_db"] >= GROUP_SHARE * top and top > 0)
    showing = [k for k, v in groups.items() if v["shows"]]
    if len(showing) == 1:          # one of two groups, or the only group tested
        return showing[0], groups
    return "all", groups


# ------------------------------------------------------------------ time

def window_gaps(rd: gap.RunData, a_model: np.ndarray) -> list[tuple[float, float, float, float]]:
    """``(t_start, t_end, gap, floor)`` of overlapping windows of one run."""
    n0 = int(round(gap.SKIP_S * rd.fs))
    avail = rd.n - n0
    L = int(2 * avail / (N_WINDOWS + 1))
    if L < MIN_WINDOW_S * rd.fs:
        return []
    step = L // 2
    out = []
    for w in range(N_WINDOWS):
        s = n0 + w * step
        e = s + L
        if e > rd.n:
            break
        sub = gap.prepare_arrays(rd.name, rd.fs, rd.load_kg, rd.controller, rd.a_base[s:e], rd.u[s:e],
                                 rd.a_seat[s:e], rd.x_rel[s:e], seg_s=L / rd.fs / 3.0, skip_s=0.0)
        Y = sub.seat_fft(a_model[s:e])
        T = sub.transmissibility(Y)
        db = gap.DB * (np.log(np.maximum(T, 1e-300)) - np.log(np.maximum(sub.Tm, 1e-300)))
        out.append((s / rd.fs, e / rd.fs, gap.rms_bands(gap.band_abs(sub, db)),
                    gap.rms_bands(gap.band_floor(sub, Y))))
    return out


def _spearman(y: np.ndarray) -> float:
    from scipy.stats import spearmanr

    if y.size < 3 or np.allclose(y, y[0]):
        return 0.0
    return float(spearmanr(np.arange(y.size), y).statistic)


def locate_time(rds: Sequence[gap.RunData], a_models: Sequence[np.ndarray]) -> tuple[list | None, dict]:
    per_run = [window_gaps(rd, a) for rd, a in zip(rds, a_models)]
    per_run = [w for w in per_run if len(w) >= 4]
    info: dict = {"windows": N_WINDOWS, "runs_used": len(per_run)}
    if not per_run:
        info["reason"] = "runs too short for windows of at least 10 s"
        return None, info
    m = min(len(w) for w in per_run)
    g = np.array([[w[k][2] for k in range(m)] for w in per_run])
    fl = np.array([[w[k][3] for k in range(m)] for w in per_run])
    t0 = np.array([[w[k][0] for k in range(m)] for w in per_run]).mean(0)
    t1 = np.array([[w[k][1] for k in range(m)] for w in per_run]).mean(0)
    gm = np.nanmean(g, axis=0)
    fm = np.nanmean(fl, axis=0)
    rho = _spearman(gm)
    growth = float(np.mean(gm[-2:]) - np.mean(gm[:2]))
    noise = 3.0 * float(np.nanmean(fm)) / math.sqrt(len(per_run))
    info.update({"window_gap_db": [round(float(v), 4) for v in gm], "window_start_s": [round(float(v), 2) for v in t0],
                 "spearman_rho": round(rho, 3), "growth_db": round(growth, 4), "noise_db": round(noise, 4)})
    if rho >= TREND_RHO and growth > noise and growth > 0.25 * float(np.mean(gm)):
        k = int(np.argmax(gm > gm[0] + 0.25 * growth))
        return [round(float(t0[max(k - 1, 0)]), 1), round(float(t1[-1]), 1)], info
    return None, info

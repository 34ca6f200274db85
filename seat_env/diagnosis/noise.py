"""How much of a gap measurement noise explains.

The noise floor of a set of runs is the gap a model would still show if it
were exact but for the measurement's noise and the finite record
(:func:`seat_env.diagnosis.gap.band_floor`: a delete-one-segment jackknife of
the paired per-bin error). A wrong model inflates that spread (its error
changes from segment to segment), so the floor of a run and band is the
smallest over every model tried: nominal and each fitted candidate. With the
right candidate among them this is the noise alone; without, it errs high
(a conservative verdict).

Verdict rule (:func:`verdict_threshold`): the best candidate must lower the
held-out gap by more than ``FLOOR_SHARE`` (one half) of the held-out noise
floor (and at least :data:`ABS_MIN_DB`). Under the null (the nominal model is
right but for noise) every candidate sees the same noise as the nominal model
on the same held-out segments, so its held-out gap can fall below the
nominal's only by the chance fluctuation of a gap built from hundreds of
bins, which is a small fraction of the floor itself.

:func:`gap_difference_se` (a jackknife of the held-out gap difference over
Welch segments) is reported for information only: when a model's error
changes from segment to segment (a delay in sky-hook switching) it is
heavy-tailed and says more about that variability than about noise.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from . import gap

#: Share of the noise floor a candidate must shrink the held-out gap by (see verdict_threshold).
FLOOR_SHARE = 0.5
#: Below this (dB) a difference is numerical, whatever the noise (0.01 dB = 0.1 %).
ABS_MIN_DB = 0.01


def floor_matrix(comparisons: Sequence[gap.Comparison]) -> np.ndarray:
    """(runs, bands) floor: the smallest band floor over the models compared."""
    stack = np.array([c.band_floor for c in comparisons])
    with np.errstate(all="ignore"):
        return np.nanmin(stack, axis=0)


def aggregate_floor(band_floor: np.ndarray) -> tuple[np.ndarray, float]:
    """Per-run floor (RMS over bands) and the set's floor (mean over runs)."""
    runs = np.array([gap.rms_bands(b) for b in band_floor])
    return runs, float(np.nanmean(runs)) if runs.size else float("nan")


def gap_difference_se(rds: Sequence[gap.RunData], a_first: Sequence[np.ndarray],
                      a_second: Sequence[np.ndarray]) -> float:
    """Jackknife (delete one Welch segment per run) standard error of
    ``gap(first) - gap(second)`` on ``rds``."""
    var = 0.0
    for rd, a1, a2 in zip(rds, a_first, a_second):
        Kseg = rd.Xb.shape[0]
        if Kseg < 3:
            continue
        Y1, Y2 = rd.seat_fft(a1), rd.seat_fft(a2)
        c1, c2, cm = np.conj(rd.Xb) * Y1, np.conj(rd.Xb) * Y2, np.conj(rd.Xb) * rd.Ym
        s1, s2, sm = c1.sum(0), c2.sum(0), cm.sum(0)
        d = []
        for k in range(Kseg):
            tm = np.abs(sm - cm[k])
            db1 = gap.DB * (np.log(np.abs(s1 - c1[k]) + 1e-300) - np.log(tm + 1e-300))
            db2 = gap.DB * (np.log(np.abs(s2 - c2[k]) + 1e-300) - np.log(tm + 1e-300))
            d.append(gap.rms_bands(gap.band_abs(rd, db1)) - gap.rms_bands(gap.band_abs(rd, db2)))
        d = np.array(d)
        var += (Kseg - 1) / Kseg * float(np.sum((d - d.mean()) ** 2))
    n = len(rds)
    return math.sqrt(var) / n if n else float("nan")


def verdict_threshold(floor_db: float) -> float:
    """Smallest held-out gap reduction that noise does not explain:
    ``max(FLOOR_SHARE * floor, ABS_MIN_DB)``."""
    vals = [ABS_MIN_DB]
    if np.isfinite(floor_db):
        vals.append(FLOOR_SHARE * floor_db)
    return float(max(vals))

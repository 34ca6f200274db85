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

The same threshold decides every later component of a compound model
(:mod:`.search`); the criteria have a floor of their own (:mod:`.criteria`).
"""

from __future__ import annotations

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


def verdict_threshold(floor_db: float) -> float:
    """Smallest held-out gap reduction that noise does not explain:
    ``max(FLOOR_SHARE * floor, ABS_MIN_DB)``."""
    vals = [ABS_MIN_DB]
    if np.isfinite(floor_db):
        vals.append(FLOOR_SHARE * floor_db)
    return float(max(vals))

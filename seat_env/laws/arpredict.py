"""Predicting the base input from its past: an autoregressive model of the base
acceleration at the control rate, fitted offline by least squares.

The fit uses a long excitation of the stand's kind (band-limited white noise in
the env's band) drawn with a seed of its own (``AR_FIT_SEED``, used for nothing
else): the predictor knows the excitation's spectrum, never its realisation. An AR
model is linear, so one fit serves every intensity. The law predicts by iterating
the model on its own outputs (the conditional mean given the past).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from numba import njit

from ..excitation import PAPER_BAND_HZ, white_noise_batch

AR_FIT_SEED = 70001
AR_FIT_S = 600.0


@lru_cache(maxsize=16)
def _fit(order: int, control_hz: float, band_hz: tuple[float, float], fs: float) -> tuple[float, ...]:
    a = white_noise_batch([1.0], AR_FIT_S, fs, [AR_FIT_SEED], band_hz=band_hz)[0]
    step = int(round(fs / control_hz))
    y = a[::step]
    rows = np.lib.stride_tricks.sliding_window_view(y[:-1], order)[:, ::-1]   # newest first
    target = y[order:]
    coef, *_ = np.linalg.lstsq(rows, target, rcond=None)
    return tuple(float(c) for c in coef)


def fit_ar(order: int, control_hz: float = 100.0, band_hz=PAPER_BAND_HZ, fs: float = 1000.0) -> np.ndarray:
    """AR coefficients ``phi`` (newest first): ``a[k+1] ~ sum_j phi[j] a[k-j]``, on the
    base acceleration sampled at ``control_hz``."""
    if not 1 <= int(order) <= 64:
        raise ValueError(f"AR order must be 1..64, got {order!r}")
    return np.array(_fit(int(order), float(control_hz), (float(band_hz[0]), float(band_hz[1])), float(fs)))


@njit(cache=True)
def ar_predict(phi, hist, out):
    """The next ``out.size`` values of the AR model from its history ``hist`` (newest
    first, at least ``phi.size`` long); ``hist`` is left as it was."""
    p = phi.size
    H = out.size
    for k in range(H):
        s = 0.0
        for j in range(p):
            q = k - 1 - j          # index into the predictions made so far (newest = k-1)
            s += phi[j] * (out[q] if q >= 0 else hist[-q - 1])
        out[k] = s

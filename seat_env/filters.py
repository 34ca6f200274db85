"""Per-sample digital filters for the jitted loops (the same coefficients that
:mod:`seat_env.metrics` designs with scipy, run one sample at a time)."""

from __future__ import annotations

import math

from numba import njit


@njit(cache=True, inline="always")
def sos_step(sos, zi, x):
    """One sample through a cascade of biquads (transposed direct form II, as
    ``scipy.signal.sosfilt``); ``zi`` (2 per section) is updated in place."""
    for s in range(sos.shape[0]):
        b0, b1, b2, a1, a2 = sos[s, 0], sos[s, 1], sos[s, 2], sos[s, 4], sos[s, 5]
        y = b0 * x + zi[2 * s]
        zi[2 * s] = b1 * x - a1 * y + zi[2 * s + 1]
        zi[2 * s + 1] = b2 * x - a2 * y
        x = y
    return x


def highpass_pole(f_hz: float, Ts: float) -> float:
    """Pole of a first-order high-pass at ``f_hz`` sampled at ``Ts`` (1 = no filtering)."""
    return math.exp(-2.0 * math.pi * f_hz * Ts) if f_hz > 0 else 1.0


@njit(cache=True, inline="always")
def highpass_step(y_prev, x, x_prev, pole):
    """First-order high-pass, one sample: ``y = pole * (y_prev + x - x_prev)``."""
    return pole * (y_prev + x - x_prev)

"""Per-sample digital filters for the jitted loops (the same coefficients that
:mod:`seat_env.metrics` designs with scipy, run one sample at a time)."""

from __future__ import annotations

import math

from numba import njit


@njit(cache=True, inline="always")
def biquad(c, x, z0, z1):
    """One sample through one biquad ``c = (b0, b1, b2, 1, a1, a2)`` (a row of a
    scipy ``sos``) in transposed direct form II, as ``scipy.signal.sosfilt``, with
    its state ``(z0, z1)`` passed and returned: ``(y, z0', z1')``."""
    y = c[0] * x + z0
    return y, c[1] * x - c[4] * y + z1, c[2] * x - c[5] * y


def highpass_pole(f_hz: float, Ts: float) -> float:
    """Pole of a first-order high-pass at ``f_hz`` sampled at ``Ts`` (1 = no filtering)."""
    return math.exp(-2.0 * math.pi * f_hz * Ts) if f_hz > 0 else 1.0


@njit(cache=True, inline="always")
def highpass_step(y_prev, x, x_prev, pole):
    """First-order high-pass, one sample: ``y = pole * (y_prev + x - x_prev)``."""
    return pole * (y_prev + x - x_prev)

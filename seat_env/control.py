"""Classical damper control laws, jitted, acting on the sensor observation only.

These are the laws; ``agents/`` wraps them as policies. Every law reads the
observation vector of :mod:`seat_env.sensors` (never the plant's true state) and
returns the commanded voltage before the driver's limits (eq. 7 is applied by
the plant, and again here so the command itself stays in range).

Law parameter vector ``L``: ``[code, u_const, g_sky, u_min, u_max, x_guard, guard_base]``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .sensors import O_V_ABS, O_V_REL, O_X_REL

LAW_CONSTANT, LAW_SKYHOOK, LAW_GUARD = 0, 1, 2
L_CODE, L_U, L_G_SKY, L_U_MIN, L_U_MAX, L_X_GUARD, L_GUARD_BASE = range(7)
NL = 7


@njit(cache=True)
def saturate(u, u_min, u_max):
    """Eq. (7)."""
    if u < u_min:
        return u_min
    if u >= u_max:
        return u_max
    return u


@njit(cache=True)
def skyhook_u(v_abs, v_rel, g_sky, u_min, u_max):
    """Eqs. (6)-(7): ``g_sky |v_abs|`` while the damper can push against the
    absolute velocity (``v_abs * v_rel >= 0``), else ``u_min``."""
    if v_abs * v_rel >= 0.0:
        u = g_sky * abs(v_abs)
    else:
        u = u_min
    return saturate(u, u_min, u_max)


@njit(cache=True)
def guard_u(x_rel, v_rel, x_guard, base_u, u_max):
    """Stroke guard: full voltage while moving outward beyond ``|x| > x_guard``,
    otherwise the base law's voltage."""
    if abs(x_rel) > x_guard and x_rel * v_rel > 0.0:
        return u_max
    return base_u


@njit(cache=True)
def law_u(L, obs):
    """Voltage of the law described by ``L`` for observation ``obs``."""
    code = int(L[L_CODE])
    u_min = L[L_U_MIN]
    u_max = L[L_U_MAX]
    if code == LAW_CONSTANT:
        return saturate(L[L_U], u_min, u_max)
    sky = skyhook_u(obs[O_V_ABS], obs[O_V_REL], L[L_G_SKY], u_min, u_max)
    if code == LAW_SKYHOOK:
        return sky
    base = sky if L[L_GUARD_BASE] > 0.0 else u_min
    return guard_u(obs[O_X_REL], obs[O_V_REL], L[L_X_GUARD], base, u_max)


def law_vector(kind: str, *, u: float = 0.0, g_sky: float = 0.0, u_min: float = 0.0,
               u_max: float = 10.0, x_guard: float = 0.01, guard_on_skyhook: bool = False) -> np.ndarray:
    """Pack a law's settings. ``kind``: ``constant``, ``skyhook`` or ``guard``."""
    codes = {"constant": LAW_CONSTANT, "skyhook": LAW_SKYHOOK, "guard": LAW_GUARD}
    if kind not in codes:
        raise ValueError(f"unknown control law {kind!r} (known: {', '.join(codes)})")
    L = np.zeros(NL)
    L[L_CODE] = codes[kind]
    L[L_U], L[L_G_SKY], L[L_U_MIN], L[L_U_MAX] = u, g_sky, u_min, u_max
    L[L_X_GUARD], L[L_GUARD_BASE] = x_guard, float(guard_on_skyhook)
    return L

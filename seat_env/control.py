"""Classical damper control laws, jitted, acting on the sensor observation only.

These are the laws; ``agents/`` wraps them as policies. Every law reads the
observation vector of :mod:`seat_env.sensors` (never the plant's true state) and
returns the commanded voltage before the driver's limits (eq. 7 is applied by
the plant, and again here so the command itself stays in range).

A law is two per-plant vectors: its parameters ``L`` (:data:`LAW`, packed by
:func:`law_vector`) and its own state ``X`` (``law_state``), which the law may
read and update at every decision; a batch stacks both with one row per plant.
The laws here are stateless (their state has :func:`law_state_size` 0 slots);
a law that carries a state (an observer, a predictor) declares its slots, the
closed loop keeps them (:data:`seat_env.simulate.step.LOOP_STATE`'s ``law_state``
tail, zeroed at the run's start), :func:`law_start` initialises them from the
first observation and :func:`law_u` updates them at every decision.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .layout import Layout
from .sensors import OBS

#: Codes of the laws (slot ``code`` of :data:`LAW`).
LAW_CONSTANT, LAW_SKYHOOK, LAW_GUARD = 0, 1, 2
LAW_CODES = {"constant": LAW_CONSTANT, "skyhook": LAW_SKYHOOK, "guard": LAW_GUARD}

#: A law's parameter vector.
LAW = Layout(
    "law parameters",
    ("code", "which law (LAW_CODES)"),
    ("u_const", "the constant law's voltage, V"),
    ("g_sky", "sky-hook gain, V s/m (eq. 6)"),
    ("u_min", "lowest command, V (eq. 7)"),
    ("u_max", "highest command, V (eq. 7)"),
    ("x_guard", "stroke guard's threshold, m"),
    ("guard_on_skyhook", "1: the guard acts on top of sky-hook, 0: of u_min"),
    tail=("law_specific", "parameters of a law beyond these (gains, observer matrices); a batch pads its rows"),
)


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
def law_start(L, obs, X):
    """A law's state ``X`` at the run's start, from the first observation ``obs``
    (``X`` arrives zeroed; the laws here keep none)."""
    return


@njit(cache=True)
def law_u(L, obs, X):
    """Voltage of the law described by ``L`` for observation ``obs``; ``X`` is the
    law's state (:func:`law_state_size` slots, updated in place by a law that has one)."""
    code = int(L[LAW.code])
    u_min = L[LAW.u_min]
    u_max = L[LAW.u_max]
    if code == LAW_CONSTANT:
        return saturate(L[LAW.u_const], u_min, u_max)
    sky = skyhook_u(obs[OBS.v_abs], obs[OBS.v_rel], L[LAW.g_sky], u_min, u_max)
    if code == LAW_SKYHOOK:
        return sky
    base = sky if L[LAW.guard_on_skyhook] > 0.0 else u_min
    return guard_u(obs[OBS.x_rel], obs[OBS.v_rel], L[LAW.x_guard], base, u_max)


def law_state_size(kind: str) -> int:
    """Slots of the state a law of ``kind`` carries between decisions."""
    if kind not in LAW_CODES:
        raise ValueError(f"unknown control law {kind!r} (known: {', '.join(LAW_CODES)})")
    return 0


def law_vector(kind: str, *, u: float = 0.0, g_sky: float = 0.0, u_min: float = 0.0,
               u_max: float = 10.0, x_guard: float = 0.01, guard_on_skyhook: bool = False) -> np.ndarray:
    """Pack a law's settings. ``kind``: ``constant``, ``skyhook`` or ``guard``."""
    if kind not in LAW_CODES:
        raise ValueError(f"unknown control law {kind!r} (known: {', '.join(LAW_CODES)})")
    L = np.zeros(LAW.size)
    L[LAW.code] = LAW_CODES[kind]
    L[LAW.u_const], L[LAW.g_sky], L[LAW.u_min], L[LAW.u_max] = u, g_sky, u_min, u_max
    L[LAW.x_guard], L[LAW.guard_on_skyhook] = x_guard, float(guard_on_skyhook)
    return L

"""Damper control laws, jitted, acting on the sensor observation only: the one
law dispatch of the closed loop.

These are the laws; :mod:`seat_env.agents` wraps them as policies. Every law reads
the observation vector of :mod:`seat_env.sensors` (never the plant's true state)
and returns the commanded voltage before the driver's limits (eq. 7 is applied by
the plant, and again here so the command itself stays in range).

A law is two per-plant vectors: its parameters ``L`` (:data:`LAW`, packed by
:func:`law_vector` for the paper's laws, by :func:`seat_env.laws.spec.make_law`
for the others) and its own state ``X`` (``law_state``), which the law may read
and update at every decision; a batch stacks both with one row per plant. The
paper's laws (constant, sky-hook, stroke guard) and the comfort laws are
stateless (:func:`law_state_size` 0 slots); the clipped-optimal law and the MPC
of :mod:`seat_env.laws` carry observers and a predictor: the closed loop keeps
their slots (:data:`seat_env.simulate.step.LOOP_STATE`'s ``law_state`` tail,
zeroed at the run's start), :func:`law_start` initialises them from the first
observation and :func:`law_u` updates them at every decision.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .laws import comfort, lqg, mpc
from .laws.layout import (LAW, LAW_ADD, LAW_CONSTANT, LAW_GUARD, LAW_HYBRID, LAW_LQG, LAW_MPC, LAW_SH_ADD,
                          LAW_SKYHOOK, saturate)
from .sensors import OBS

#: Codes of the paper's laws (slot ``code`` of :data:`LAW`; :func:`law_vector` packs them).
LAW_CODES = {"constant": LAW_CONSTANT, "skyhook": LAW_SKYHOOK, "guard": LAW_GUARD}
#: Every law's state slots by kind (the stateful laws of :mod:`seat_env.laws`, whose
#: vectors :func:`seat_env.laws.spec.make_law` packs, after the paper's).
LAW_STATE_SIZES = {"constant": 0, "skyhook": 0, "guard": 0, "add": 0, "sh-add": 0, "groundhook": 0, "hybrid": 0,
                   "lqg": lqg.NS_LQG, "mpc": mpc.NS_MPC}

__all__ = ["LAW", "LAW_CODES", "LAW_STATE_SIZES", "guard_u", "law_start", "law_state_size", "law_u", "law_vector",
           "saturate", "skyhook_u"]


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
    (``X`` arrives zeroed; of the laws here, the observers of the clipped-optimal
    law and the MPC start from it)."""
    code = int(L[LAW.code])
    if code == LAW_LQG:
        lqg.lqg_reset(L, X, obs)
    elif code == LAW_MPC:
        mpc.mpc_reset(L, X, obs)


@njit(cache=True)
def law_u(L, obs, X):
    """Voltage of the law described by ``L`` for observation ``obs``; ``X`` is the
    law's state (:func:`law_state_size` slots, updated in place by a law that has one)."""
    code = int(L[LAW.code])
    u_min = L[LAW.u_min]
    u_max = L[LAW.u_max]
    if code == LAW_CONSTANT:
        return saturate(L[LAW.u_const], u_min, u_max)
    if code > LAW_GUARD:
        return _stateful_u(code, L, obs, X)
    sky = skyhook_u(obs[OBS.v_abs], obs[OBS.v_rel], L[LAW.g_sky], u_min, u_max)
    if code == LAW_SKYHOOK:
        return sky
    base = sky if L[LAW.guard_on_skyhook] > 0.0 else u_min
    return guard_u(obs[OBS.x_rel], obs[OBS.v_rel], L[LAW.x_guard], base, u_max)


@njit(cache=True)
def _stateful_u(code, L, obs, X):
    """The laws of :mod:`seat_env.laws` (settings in ``L``'s ``law_specific`` tail)."""
    if code == LAW_ADD:
        return comfort.add_u(L, X, obs)
    if code == LAW_SH_ADD:
        return comfort.sh_add_u(L, X, obs)
    if code == LAW_HYBRID:
        return comfort.hybrid_u(L, X, obs)
    if code == LAW_LQG:
        return lqg.lqg_u(L, X, obs)
    if code == LAW_MPC:
        return mpc.mpc_u(L, X, obs)
    return L[LAW.u_min]


def law_state_size(kind: str) -> int:
    """Slots of the state a law of ``kind`` carries between decisions."""
    if kind not in LAW_STATE_SIZES:
        raise ValueError(f"unknown control law {kind!r} (known: {', '.join(LAW_STATE_SIZES)})")
    return LAW_STATE_SIZES[kind]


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

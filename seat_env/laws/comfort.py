"""The semi-active comfort laws of the literature, on the observation only.

All are two-state (on/off) or proportional voltage laws clipped to the driver's
range (eq. 7). Signs: ``a_seat`` and ``v_abs`` are the seat's absolute acceleration
and velocity (estimate), ``v_rel = x'`` the suspension's relative velocity, and the
damper's force on the seat is ``-F_mr`` with ``F_mr`` rising with ``v_rel`` (eq. 2).

- **ADD**, acceleration-driven damping (Savaresi et al. 2005, ASME JDSMC 127(2)):
  damping on while ``a_seat * v_rel > 0``, i.e. while more damping lowers ``|a_seat|``.
- **mixed SH-ADD** (Savaresi & Spelta 2007, ASME JDSMC 129(4)): sky-hook's switching
  where ``a_seat^2 <= alpha^2 v_abs^2`` (the motion is slower than the crossover
  ``alpha``), ADD's elsewhere.
- **hybrid sky/groundhook** (Ahmadian 1999; groundhook: Valasek et al. 1997):
  ``u = g (alpha_h s_sky + (1 - alpha_h) s_gnd)`` with ``s_sky = |v_abs|`` while
  ``v_abs v_rel >= 0`` and ``s_gnd = |v_b|`` while ``-v_b v_rel >= 0``. On a seat the
  "ground" body is the base (the cab floor): ``v_b = v_abs - v_rel`` is its inertial
  velocity, and groundhook (``alpha_h = 0``) asks the damper for the force on the
  base that an ideal damper between the base and the inertial frame would give. The
  base's motion is imposed by the cab, so unlike a car's wheel it cannot be
  calmed: on the seat the law adds damping when the seat lags behind the base's
  motion, which limits the stroke. ``alpha_h = 1`` is the paper's sky-hook (eq. 6).
"""

from __future__ import annotations

from numba import njit

from ..sensors import OBS
from .layout import LP_BODY, LP_U_MAX, LP_U_MIN, saturate

#: ADD: on-voltage of the two-state form (V) and gain of the proportional form
#: ``u = g_add |a_seat|`` (V s^2/m; used when > 0)
ADD_U_ON, ADD_GAIN = LP_BODY, LP_BODY + 1
#: mixed SH-ADD: on-voltage (V) and crossover ``alpha`` (rad/s)
SHADD_U_ON, SHADD_ALPHA = LP_BODY, LP_BODY + 1
#: hybrid: gain ``g`` (V s/m) and the sky-hook share ``alpha_h`` (0 = groundhook)
HYB_GAIN, HYB_ALPHA = LP_BODY, LP_BODY + 1
NP_COMFORT = LP_BODY + 2


@njit(cache=True)
def add_u(Lp, Ls, obs):
    """ADD: ``u_on`` (or ``g_add |a_seat|``) while ``a_seat v_rel > 0``, else ``u_min``."""
    a = obs[OBS.a_seat]
    lo, hi = Lp[LP_U_MIN], Lp[LP_U_MAX]
    if a * obs[OBS.v_rel] > 0.0:
        u = Lp[ADD_GAIN] * abs(a) if Lp[ADD_GAIN] > 0.0 else Lp[ADD_U_ON]
    else:
        u = lo
    return saturate(u, lo, hi)


@njit(cache=True)
def sh_add_u(Lp, Ls, obs):
    """Mixed SH-ADD, two-state: ``u_on`` when the selected law asks for damping."""
    a, v_abs, v_rel = obs[OBS.a_seat], obs[OBS.v_abs], obs[OBS.v_rel]
    alpha = Lp[SHADD_ALPHA]
    if a * a - alpha * alpha * v_abs * v_abs <= 0.0:
        on = v_abs * v_rel > 0.0
    else:
        on = a * v_rel > 0.0
    lo, hi = Lp[LP_U_MIN], Lp[LP_U_MAX]
    return saturate(Lp[SHADD_U_ON] if on else lo, lo, hi)


@njit(cache=True)
def hybrid_u(Lp, Ls, obs):
    """Hybrid sky/groundhook (groundhook at ``alpha_h = 0``); ``u_min`` when neither
    part asks for damping."""
    v_abs, v_rel = obs[OBS.v_abs], obs[OBS.v_rel]
    v_b = v_abs - v_rel
    s_sky = abs(v_abs) if v_abs * v_rel >= 0.0 else 0.0
    s_gnd = abs(v_b) if -v_b * v_rel >= 0.0 else 0.0
    w = Lp[HYB_ALPHA]
    lo, hi = Lp[LP_U_MIN], Lp[LP_U_MAX]
    demand = Lp[HYB_GAIN] * (w * s_sky + (1.0 - w) * s_gnd)
    return saturate(demand if demand > lo else lo, lo, hi)

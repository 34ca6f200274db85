"""A causal model-predictive controller on the nominal model (sampled MPC).

At every control step (no preview of the excitation):

1. the damper's ``z`` and ``i`` are estimated (:mod:`seat_env.laws.damper_observer`),
   the seat's mass is estimated online (the controller is not told the load:
   least squares with forgetting of ``m a_seat = F(x, v, z, i)``, the model's force
   on the seat against the measured acceleration, from the design load on), and
   the base acceleration over the horizon is predicted from its past by the AR
   model (:mod:`seat_env.laws.arpredict`), linear between the control instants;
2. every candidate voltage plan is simulated over the horizon ``H`` from the
   measured ``x_rel``, ``v_rel`` and the estimated ``z``, ``i`` with the project's
   own kernel (``kernel.rk4_step`` on the preset's parameters at the estimated mass,
   ``n_sub`` RK4 steps per control step, the stops included). A plan holds a voltage
   ``u_a`` from the candidate levels for the first ``n_first`` control steps, then
   either keeps it or brakes at ``u_max``;
3. each plan is scored ``J = sum h a_seat^2 + w_x sum h max(0, |x| - x_bound)^2``
   (the predicted seat acceleration and the soft stroke constraint ``|x| <= x_bound``)
   and the first voltage of the best plan is applied.

Plans are scored in a fixed order and a plan's simulation stops once its running
cost (which only grows) passes the best so far: the same choice as a full
evaluation, for a fraction of the work.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..plant import kernel as K
from ..sensors import OBS
from . import damper_observer as DO
from .arpredict import ar_predict
from .layout import LP_BODY, LP_U_MAX

MAX_LEVELS = 8
MAX_AR = 64
MAX_H = 100
#: settings: horizon (control steps), RK4 steps per control step, control steps
#: of the first block, stroke bound (m), its weight, number of levels, the levels (V),
#: AR order and coefficients (newest first), control period (s), the mass
#: estimate's forgetting factor per control step and prior weight ((m/s^2)^2)
(M_H, M_NSUB, M_NFIRST, M_XB, M_WX, M_NLEV) = range(LP_BODY, LP_BODY + 6)
M_LEV = LP_BODY + 6
M_TC = M_LEV + MAX_LEVELS
M_NAR = M_TC + 1
M_AR = M_NAR + 1
M_FORGET = M_AR + MAX_AR
M_PRIOR = M_FORGET + 1
M_OBS = M_PRIOR + 1
NP_MPC = M_OBS + DO.NOP
#: state: damper observer, base-acceleration history (newest first), prediction scratch,
#: the mass estimate's sums and the kernel parameters at the estimated mass
MS_OBS = 0
MS_HIST = DO.NOS
MS_PRED = MS_HIST + MAX_AR
MS_SUM_AA = MS_PRED + MAX_H + 1
MS_SUM_AF = MS_SUM_AA + 1
MS_P = MS_SUM_AF + 1
NS_MPC = MS_P + K.PARAM.size
#: time constant of the mass estimate's forgetting, s
MASS_MEMORY_S = 20.0


def pack(params, design_load_kg: float, horizon: int, n_sub: int, n_first: int, x_bound: float,
         w_x: float, levels, ar_coef: np.ndarray, control_dt: float) -> np.ndarray:
    """The MPC's parameter vector (the head is filled by :mod:`seat_env.laws.spec`)."""
    levels = np.asarray(levels, dtype=float)
    if not (1 <= horizon <= MAX_H and n_sub >= 1 and 1 <= n_first <= horizon and x_bound > 0 and w_x >= 0
            and 1 <= levels.size <= MAX_LEVELS and 1 <= ar_coef.size <= MAX_AR):
        raise ValueError("MPC settings out of range (horizon 1..100, levels 1..8, AR order 1..64, x_bound > 0)")
    Lp = np.zeros(NP_MPC)
    Lp[M_H], Lp[M_NSUB], Lp[M_NFIRST], Lp[M_XB], Lp[M_WX] = horizon, n_sub, n_first, x_bound, w_x
    Lp[M_NLEV] = levels.size
    Lp[M_LEV:M_LEV + levels.size] = levels
    Lp[M_TC] = control_dt
    Lp[M_NAR] = ar_coef.size
    Lp[M_AR:M_AR + ar_coef.size] = ar_coef
    Lp[M_FORGET] = math.exp(-control_dt / MASS_MEMORY_S)
    Lp[M_PRIOR] = 1.0
    Lp[M_OBS:] = DO.pack(params, design_load_kg, control_dt)
    return Lp


@njit(cache=True)
def mpc_reset(Lp, Ls, obs):
    DO.observer_reset(Lp, M_OBS, Ls, MS_OBS, obs)
    for j in range(MAX_AR):
        Ls[MS_HIST + j] = obs[OBS.a_base]
    P = DO.kernel_params(Lp, M_OBS)
    for j in range(K.PARAM.size):
        Ls[MS_P + j] = P[j]
    Ls[MS_SUM_AA] = Lp[M_PRIOR]
    Ls[MS_SUM_AF] = Lp[M_PRIOR]


@njit(cache=True, inline="always")
def _update_mass(Lp, Ls, obs):
    """Least squares with forgetting: the mass that makes the model's force (at the
    design mass ``m_d``, as an acceleration ``a_model = F / m_d``) match the measured
    ``a_seat``: ``m = m_d sum(a_model a_seat) / sum(a_seat^2)``, the prior as one
    sample of 1 m/s^2 at the design mass. Kept within 0.5-2 times the design mass."""
    P = DO.kernel_params(Lp, M_OBS)
    y = (obs[OBS.x_rel], obs[OBS.v_rel], Ls[MS_OBS + DO.OS_Z], Ls[MS_OBS + DO.OS_I], 0.0, 0.0, 0.0, 0.0, 0.0)
    _, a_model, _ = K.deriv_apart(y, obs[OBS.a_base], 0.0, P)
    a = obs[OBS.a_seat]
    lam = Lp[M_FORGET]
    Ls[MS_SUM_AA] = lam * Ls[MS_SUM_AA] + a * a
    Ls[MS_SUM_AF] = lam * Ls[MS_SUM_AF] + a_model * a
    ratio = min(2.0, max(0.5, Ls[MS_SUM_AF] / Ls[MS_SUM_AA]))
    m_design = P[K.PARAM.m_seat]
    Ls[MS_P + K.PARAM.m_seat] = ratio * m_design
    Ls[MS_P + K.PARAM.inv_m_seat] = 1.0 / (ratio * m_design)


@njit(cache=True, inline="always")
def plan_cost(y0, Pt, pred, ua, ub, n_first, H, n_sub, h, x_b, w_x, bound):
    """Cost of holding ``ua`` for ``n_first`` control steps, then ``ub``, over ``H``
    control steps; stops early (returning a value >= ``bound``) once it exceeds ``bound``."""
    y = y0
    k1, _, _ = K.deriv_apart(y, pred[0], ua, Pt)
    J = 0.0
    for c in range(H):
        u = ua if c < n_first else ub
        if c == n_first and ub != ua:
            k1, _, _ = K.deriv_apart(y, pred[c], u, Pt)
        a0, a1 = pred[c], pred[c + 1]
        for j in range(n_sub):
            ta = a0 + (a1 - a0) * j / n_sub
            te = a0 + (a1 - a0) * (j + 1) / n_sub
            y, k1, a_seat, _ = K.rk4_step(y, k1, 0.5 * (ta + te), te, u, h, Pt)
            over = abs(y[K.STATE.x]) - x_b
            J += h * a_seat * a_seat
            if over > 0.0:
                J += h * w_x * over * over
        if J >= bound:
            return J
    return J


@njit(cache=True)
def mpc_u(Lp, Ls, obs):
    """The first voltage of the best plan (module docstring)."""
    DO.observer_update(Lp, M_OBS, Ls, MS_OBS, obs)
    _update_mass(Lp, Ls, obs)
    p = int(Lp[M_NAR])
    for j in range(p - 1, 0, -1):
        Ls[MS_HIST + j] = Ls[MS_HIST + j - 1]
    Ls[MS_HIST] = obs[OBS.a_base]
    H = int(Lp[M_H])
    pred = Ls[MS_PRED:MS_PRED + H + 1]
    pred[0] = obs[OBS.a_base]
    ar_predict(Lp[M_AR:M_AR + p], Ls[MS_HIST:MS_HIST + p], pred[1:])
    Pt = K.p_tuple(Ls[MS_P:MS_P + K.PARAM.size])
    y0 = (obs[OBS.x_rel], obs[OBS.v_rel], Ls[MS_OBS + DO.OS_Z], Ls[MS_OBS + DO.OS_I], 0.0, 0.0, 0.0, 0.0, 0.0)
    n_sub = int(Lp[M_NSUB])
    h = Lp[M_TC] / n_sub
    n_first = int(Lp[M_NFIRST])
    x_b, w_x = Lp[M_XB], Lp[M_WX]
    u_max = Lp[LP_U_MAX]
    best = math.inf
    best_u = u_max
    for q in range(int(Lp[M_NLEV])):
        ua = Lp[M_LEV + q]
        for brake in range(2):
            if brake == 1 and ua >= u_max:
                continue
            ub = u_max if brake == 1 else ua
            J = plan_cost(y0, Pt, pred, ua, ub, n_first, H, n_sub, h, x_b, w_x, best)
            if J < best:
                best = J
                best_u = ua
    return best_u

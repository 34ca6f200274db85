"""Clipped-optimal control (Dyke, Spencer, Sain & Carlson 1996, Smart Mater. Struct. 5):
an optimal (LQG/H2) force on the linearised seat, realised by the semi-active
damper with the clipping rule.

Design model (the model preset at the design load ``m = m_frame + load``): the seat
without its damper, ``m a_seat = -k_spring x - c_friction v - f`` in relative
coordinates (``x' = v``, ``v' = a_seat - a_base``), the damper force ``f`` the control
input (Coulomb and Bouc-Wen friction left out of the linear model); the ISO Wd filter
on ``a_seat`` (4 states at the control rate); the base acceleration as band-pass
filtered white noise (the band's centre and width, 2 states). All discretised
(zero-order hold) at the control rate. The gain ``K`` minimises
``E[a_w^2 + q_x (x / x_stop)^2 + r_f (f / 100 N)^2]`` (discrete Riccati equation with
the cross term of the Wd filter's feedthrough, ``scipy.linalg.solve_discrete_are``).

Observer: ``x`` and ``v`` are measured; the Wd states are the filter run on the
measured ``a_seat``; the base model's states come from a steady-state Kalman filter
on the measured ``a_base``. The desired force is ``f_c = -K xi_hat``.

Clipping (Dyke's rule): ``u = u_max`` while ``(f_c - f_hat) f_hat > 0`` (the damper
should push harder in the direction it already pushes), else ``u_min``. ``f_hat`` is
eq. (2) with the estimated ``z`` and ``i`` (:mod:`seat_env.laws.damper_observer`): the
seat has no force sensor.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from scipy import linalg, signal

from ..metrics import wd_sos
from ..sensors import OBS
from . import damper_observer as DO
from .layout import LP_BODY, LP_U_MAX, LP_U_MIN

NW, ND = 4, 2                       # Wd states at the control rate, base-model states
NXI = 2 + NW + ND
#: parameters: the gain K (on [x, v, w, d]), the Wd filter (A_w, B_w), the base model
#: (A_d, C_d) and its Kalman gain L, then the damper observer
G_K = LP_BODY
G_AW = G_K + NXI
G_BW = G_AW + NW * NW
G_AD = G_BW + NW
G_CD = G_AD + ND * ND
G_L = G_CD + ND
G_OBS = G_L + ND
NP_LQG = G_OBS + DO.NOP
#: state: damper observer, Wd states, predicted base-model states
GS_OBS = 0
GS_W = DO.NOS
GS_D = GS_W + NW
NS_LQG = GS_D + ND
F_REF = 100.0


def _wd_state_space(fs: float):
    z, p, k = signal.sos2zpk(wd_sos(fs))
    A, B, C, D = signal.zpk2ss(z, p, k)
    if A.shape[0] != NW:
        raise ValueError(f"Wd filter at {fs} Hz has {A.shape[0]} states, expected {NW}")
    return A, B[:, 0], C[0], float(D[0, 0])


def _base_model(band_hz, dt: float):
    """Band-pass (centre sqrt(lo hi), bandwidth hi - lo) driven by unit white noise, discretised."""
    lo, hi = 2 * np.pi * np.asarray(band_hz, dtype=float)
    w0, bw = np.sqrt(lo * hi), hi - lo
    Ac = np.array([[0.0, 1.0], [-w0 * w0, -bw]])
    Bc = np.array([[0.0], [1.0]])
    Cc = np.array([[0.0, bw]])
    Ad, Bd, Cd, _, _ = signal.cont2discrete((Ac, Bc, Cc, np.zeros((1, 1))), dt, method="zoh")
    return Ad, Bd, Cd[0]


def design(params, design_load_kg: float, q_x: float, r_f: float = 1e-3, control_dt: float = 0.01,
           band_hz=(0.5, 10.0)) -> dict[str, np.ndarray]:
    """The LQG's matrices: gain ``K``, Wd filter, base model and its Kalman gain."""
    m = params.m_frame + design_load_kg
    k, c = params.k_spring, params.c_friction
    Ac = np.array([[0.0, 1.0], [-k / m, -c / m]])
    Bc = np.array([[0.0, 0.0], [-1.0 / m, -1.0]])              # inputs: f, a_base
    Ap, Bp, _, _, _ = signal.cont2discrete((Ac, Bc, np.eye(2), np.zeros((2, 2))), control_dt, method="zoh")
    Ca, Da = np.array([-k / m, -c / m]), -1.0 / m               # a_seat = Ca s + Da f
    Aw, Bw, Cw, Dw = _wd_state_space(1.0 / control_dt)
    Ad, Bd, Cd = _base_model(band_hz, control_dt)
    A = np.zeros((NXI, NXI))
    B = np.zeros((NXI, 1))
    A[:2, :2] = Ap
    A[:2, 2 + NW:] = np.outer(Bp[:, 1], Cd)
    B[:2, 0] = Bp[:, 0]
    A[2:2 + NW, :2] = np.outer(Bw, Ca)
    A[2:2 + NW, 2:2 + NW] = Aw
    B[2:2 + NW, 0] = Bw * Da
    A[2 + NW:, 2 + NW:] = Ad
    Hrow = np.concatenate([Dw * Ca, Cw, np.zeros(ND)])          # a_w = H xi + Dh f
    Dh = Dw * Da
    Q = np.outer(Hrow, Hrow)
    Q[0, 0] += q_x / params.x_stop ** 2
    R = np.array([[Dh * Dh + r_f / F_REF ** 2]])
    N = (Hrow * Dh)[:, None]
    P = linalg.solve_discrete_are(A, B, Q, R, s=N)
    K = np.linalg.solve(R + B.T @ P @ B, B.T @ P @ A + N.T)[0]
    var_d = linalg.solve_discrete_lyapunov(Ad, Bd @ Bd.T)
    noise = 1e-4 * float(Cd @ var_d @ Cd)                       # the a_base sensor: nearly exact
    S = linalg.solve_discrete_are(Ad.T, Cd[:, None], Bd @ Bd.T, np.array([[noise]]))
    L = S @ Cd / (Cd @ S @ Cd + noise)
    return {"K": K, "Aw": Aw, "Bw": Bw, "Ad": Ad, "Cd": Cd, "L": L}


def pack(params, design_load_kg: float, q_x: float, r_f: float, control_dt: float, band_hz) -> np.ndarray:
    d = design(params, design_load_kg, q_x, r_f, control_dt, band_hz)
    Lp = np.zeros(NP_LQG)
    Lp[G_K:G_K + NXI] = d["K"]
    Lp[G_AW:G_AW + NW * NW] = d["Aw"].ravel()
    Lp[G_BW:G_BW + NW] = d["Bw"]
    Lp[G_AD:G_AD + ND * ND] = d["Ad"].ravel()
    Lp[G_CD:G_CD + ND] = d["Cd"]
    Lp[G_L:G_L + ND] = d["L"]
    Lp[G_OBS:] = DO.pack(params, design_load_kg, control_dt)
    return Lp


@njit(cache=True)
def lqg_reset(Lp, Ls, obs):
    DO.observer_reset(Lp, G_OBS, Ls, GS_OBS, obs)


@njit(cache=True)
def lqg_u(Lp, Ls, obs):
    """Dyke's clipped-optimal voltage (module docstring)."""
    DO.observer_update(Lp, G_OBS, Ls, GS_OBS, obs)
    # Kalman update of the base model on the measured a_base
    innov = obs[OBS.a_base]
    for j in range(ND):
        innov -= Lp[G_CD + j] * Ls[GS_D + j]
    d0 = Ls[GS_D] + Lp[G_L] * innov
    d1 = Ls[GS_D + 1] + Lp[G_L + 1] * innov
    # the Wd filter consumes the newest a_seat
    a = obs[OBS.a_seat]
    w = np.empty(NW)
    for r in range(NW):
        s = Lp[G_BW + r] * a
        for q in range(NW):
            s += Lp[G_AW + r * NW + q] * Ls[GS_W + q]
        w[r] = s
    f_c = -(Lp[G_K] * obs[OBS.x_rel] + Lp[G_K + 1] * obs[OBS.v_rel])
    for r in range(NW):
        Ls[GS_W + r] = w[r]
        f_c -= Lp[G_K + 2 + r] * w[r]
    f_c -= Lp[G_K + 2 + NW] * d0 + Lp[G_K + 3 + NW] * d1
    # predict the base model to the next step
    Ls[GS_D] = Lp[G_AD] * d0 + Lp[G_AD + 1] * d1
    Ls[GS_D + 1] = Lp[G_AD + 2] * d0 + Lp[G_AD + 3] * d1
    f_hat = DO.damper_force_estimate(Lp, G_OBS, Ls, GS_OBS, obs)
    return Lp[LP_U_MAX] if (f_c - f_hat) * f_hat > 0.0 else Lp[LP_U_MIN]

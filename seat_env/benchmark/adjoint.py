"""A differentiable copy of the kernel for the rigid nominal plant: the run's
trajectory for a voltage sequence, and the gradient of a cost on it with respect
to every voltage (the discrete adjoint of the RK4 steps).

The copy has the kernel's forms (spec ``plant-model.md``: eqs. 1-5, springs,
stops, friction) and its integration (RK4, one step per sample, the base
acceleration linear between samples, each voltage held over ``spc`` samples, from
rest), with one change that makes the run a continuous, piecewise smooth function
of the voltages -- what a gradient method needs:

the stops' damping ``c_stop v`` switches on over the first ``STOP_RAMP_M`` of
penetration (a cubic smooth step) instead of at contact, and no step is split at
a crossing (the kernel splits it: its trajectory jumps with a crossing's timing,
a gradient would not see that jump). Friction uses the kernel's own ``tanh``
(:func:`seat_env.plant.kernel.tanh_fast`), differentiated exactly.

So the copy is a model for the optimiser only: whoever optimises through it
re-runs the result through the kernel (:func:`seat_env.simulate.replay_arrays`).
The backward pass is hand-derived (the Jacobian of the right-hand side, and the
vector-Jacobian product of each RK4 step, on the stage states the forward pass
kept), tested against finite differences.

Effects (body modes, delay, series elements, stiction) are not in this copy:
:func:`check_rigid` refuses a plant that has one.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..errors import InputError
from ..plant.kernel import TANH_P, TANH_Q, tanh_fast

#: Penetration over which the stops' damping switches on in this copy, m.
STOP_RAMP_M = 2e-4

# ---- the copy's parameter vector (model_params) ----
(M_INV_M, M_K, M_C_VISC, M_F_C, M_INV_V_F, M_X_STOP, M_K_STOP, M_C_STOP, M_C, M_F0, M_DELTA, M_BETA,
 M_GAMMA, M_A1, M_A0, M_B2, M_B1, M_B0, M_INV_T_MR, M_K_MR) = range(20)
NM = 20
#: states of the rigid plant that move: x, v, z, i
NSTATE = 4
#: stage states kept per sample by forward: stages 2-4 of RK4, 4 states each
NSTAGE = 12


def check_rigid(params) -> None:
    """The copy covers the rigid plant of the spec only."""
    on = [name for name, value in (("human_body", params.body_mass_ratio + params.body2_mass_ratio),
                                   ("control_delay", params.delay_s + params.driver_tau_s),
                                   ("stiction", params.f_stiction), ("free_play", params.free_play_m))
          if value > 0.0]
    if math.isfinite(params.k_mount):
        on.append("mount_compliance")
    if on:
        raise InputError(f"the clairvoyant limit covers the rigid nominal plant only; this plant has {', '.join(on)}")


def model_params(params, load_kg: float) -> np.ndarray:
    """The copy's parameters for the rigid plant ``params`` carrying ``load_kg``."""
    check_rigid(params)
    p = params
    M = np.zeros(NM)
    M[M_INV_M] = 1.0 / (p.m_frame + load_kg)
    M[M_K], M[M_C_VISC], M[M_F_C], M[M_INV_V_F] = p.k_spring, p.c_friction, p.f_coulomb, 1.0 / p.v_friction
    M[M_X_STOP], M[M_K_STOP], M[M_C_STOP] = p.x_stop, p.k_stop, p.c_stop
    M[M_C], M[M_F0], M[M_DELTA], M[M_BETA], M[M_GAMMA] = p.c, p.f0, p.delta, p.beta, p.gamma
    M[M_A1], M[M_A0], M[M_B2], M[M_B1], M[M_B0] = p.a1, p.a0, p.b2, p.b1, p.b0
    M[M_INV_T_MR], M[M_K_MR] = 1.0 / p.t_mr, p.k_mr
    return M


@njit(cache=True, inline="always")
def _ramp(d):
    """Cubic smooth step over ``[0, STOP_RAMP_M]`` and its derivative."""
    if d <= 0.0:
        return 0.0, 0.0
    if d >= STOP_RAMP_M:
        return 1.0, 0.0
    t = d / STOP_RAMP_M
    return t * t * (3.0 - 2.0 * t), 6.0 * t * (1.0 - t) / STOP_RAMP_M


# the kernel's rational tanh: tanh_fast(x) = x P(x^2) / Q(x^2) on |x| < 9.5
_TP, _TQ = TANH_P, TANH_Q


@njit(cache=True, inline="always")
def _tanh_slope(x):
    """d/dx of :func:`seat_env.plant.kernel.tanh_fast` (its rational, exactly)."""
    if x >= 9.5 or x <= -9.5:
        return 0.0
    s = x * x
    p = _TP[0] + s * (_TP[1] + s * (_TP[2] + s * (_TP[3] + s * _TP[4])))
    dp = _TP[1] + s * (2.0 * _TP[2] + s * (3.0 * _TP[3] + s * 4.0 * _TP[4]))
    q = 1.0 + s * (_TQ[0] + s * (_TQ[1] + s * (_TQ[2] + s * _TQ[3])))
    dq = _TQ[0] + s * (2.0 * _TQ[1] + s * (3.0 * _TQ[2] + s * 4.0 * _TQ[3]))
    r = x * p / q
    if r >= 1.0 or r <= -1.0:
        return 0.0
    return p / q + 2.0 * s * (dp * q - p * dq) / (q * q)


@njit(cache=True, inline="always")
def rhs(x, v, z, i, ab, u, M):
    """Right-hand side ``(x', v', z', i')`` and ``a_seat`` (eqs. 1-5)."""
    d = M[M_A1] * i + M[M_A0]
    alpha = (M[M_B2] * i + M[M_B1]) * i + M[M_B0]
    F = -M[M_K] * x - M[M_F_C] * tanh_fast(v * M[M_INV_V_F]) - M[M_C_VISC] * v
    F -= d * v + M[M_C] * x + alpha * z + M[M_F0]
    pen = abs(x) - M[M_X_STOP]
    if pen > 0.0:
        s, _ = _ramp(pen)
        F -= M[M_K_STOP] * pen * (1.0 if x > 0.0 else -1.0) + s * M[M_C_STOP] * v
    a_seat = F * M[M_INV_M]
    dz = M[M_DELTA] * v - M[M_BETA] * v * abs(z) - M[M_GAMMA] * z * abs(v)
    di = (M[M_K_MR] * u - i) * M[M_INV_T_MR]
    return v, a_seat - ab, dz, di, a_seat


@njit(cache=True, inline="always")
def _force_partials(x, v, z, i, M):
    """Partials of the seat's total force ``F = m a_seat`` with respect to x, v, z, i."""
    d = M[M_A1] * i + M[M_A0]
    alpha = (M[M_B2] * i + M[M_B1]) * i + M[M_B0]
    Fx = -M[M_K] - M[M_C]
    Fv = -M[M_F_C] * _tanh_slope(v * M[M_INV_V_F]) * M[M_INV_V_F] - M[M_C_VISC] - d
    pen = abs(x) - M[M_X_STOP]
    if pen > 0.0:
        sgn = 1.0 if x > 0.0 else -1.0
        s, ds = _ramp(pen)
        Fx -= M[M_K_STOP] + ds * sgn * M[M_C_STOP] * v
        Fv -= s * M[M_C_STOP]
    return Fx, Fv, -alpha, -(M[M_A1] * v + (2.0 * M[M_B2] * i + M[M_B1]) * z)


@njit(cache=True, inline="always")
def _jt(x, v, z, i, kb0, kb1, kb2, kb3, M):
    """``J^T kbar`` for the Jacobian J of :func:`rhs` at ``(x, v, z, i)``."""
    Fx, Fv, Fz, Fi = _force_partials(x, v, z, i, M)
    im = M[M_INV_M]
    sv = 1.0 if v > 0.0 else (-1.0 if v < 0.0 else 0.0)
    sz = 1.0 if z > 0.0 else (-1.0 if z < 0.0 else 0.0)
    dzv = M[M_DELTA] - M[M_BETA] * abs(z) - M[M_GAMMA] * z * sv
    dzz = -M[M_BETA] * v * sz - M[M_GAMMA] * abs(v)
    return (kb1 * Fx * im, kb0 + kb1 * Fv * im + kb2 * dzv, kb1 * Fz * im + kb2 * dzz,
            kb1 * Fi * im - kb3 * M[M_INV_T_MR])


@njit(cache=True, inline="always")
def _stages(x, v, z, i, a0, a1, u, h, M):
    """The RK4 stages of one sample: the four stage states and derivatives."""
    am = a0 + 0.5 * (a1 - a0)
    p0, p1, p2, p3, _ = rhs(x, v, z, i, a0, u, M)
    x2, v2, z2, i2 = x + 0.5 * h * p0, v + 0.5 * h * p1, z + 0.5 * h * p2, i + 0.5 * h * p3
    q0, q1, q2, q3, _ = rhs(x2, v2, z2, i2, am, u, M)
    x3, v3, z3, i3 = x + 0.5 * h * q0, v + 0.5 * h * q1, z + 0.5 * h * q2, i + 0.5 * h * q3
    r0, r1, r2, r3, _ = rhs(x3, v3, z3, i3, am, u, M)
    x4, v4, z4, i4 = x + h * r0, v + h * r1, z + h * r2, i + h * r3
    s0, s1, s2, s3, _ = rhs(x4, v4, z4, i4, a1, u, M)
    return ((x2, v2, z2, i2), (x3, v3, z3, i3), (x4, v4, z4, i4),
            (p0, p1, p2, p3), (q0, q1, q2, q3), (r0, r1, r2, r3), (s0, s1, s2, s3))


@njit(cache=True, nogil=True)
def forward(u, a_base, spc, Ts, M, Y, a_seat, Z):
    """Trajectory from rest: ``Y`` (N x 4) gets x, v, z, i at every sample, ``a_seat``
    (N) the seat acceleration there, ``Z`` (N x 12) the RK4 stage states 2-4 of the
    step from each sample (for :func:`backward`); voltage ``u[j]`` is held over samples
    ``j spc .. (j + 1) spc - 1``."""
    N = a_base.shape[0]
    x = v = z = i = 0.0
    Y[0, 0] = Y[0, 1] = Y[0, 2] = Y[0, 3] = 0.0
    a_seat[0] = rhs(x, v, z, i, a_base[0], u[0], M)[4]
    h = Ts
    c = h / 6.0
    for k in range(N - 1):
        uk = u[min(k // spc, u.shape[0] - 1)]
        y2, y3, y4, k1, k2, k3, k4 = _stages(x, v, z, i, a_base[k], a_base[k + 1], uk, h, M)
        for q in range(4):
            Z[k, q], Z[k, 4 + q], Z[k, 8 + q] = y2[q], y3[q], y4[q]
        x += c * (k1[0] + 2.0 * (k2[0] + k3[0]) + k4[0])
        v += c * (k1[1] + 2.0 * (k2[1] + k3[1]) + k4[1])
        z += c * (k1[2] + 2.0 * (k2[2] + k3[2]) + k4[2])
        i += c * (k1[3] + 2.0 * (k2[3] + k3[3]) + k4[3])
        Y[k + 1, 0], Y[k + 1, 1], Y[k + 1, 2], Y[k + 1, 3] = x, v, z, i
        a_seat[k + 1] = rhs(x, v, z, i, a_base[k + 1], uk, M)[4]


@njit(cache=True, nogil=True)
def backward(u, a_base, spc, Ts, M, Y, Z, g_seat, g_x, grad_u):
    """Gradient of ``sum_k g_seat[k] a_seat[k] + g_x[k] x[k]`` -- the first-order
    change of any cost whose derivatives with respect to ``a_seat`` and ``x`` at
    every sample are ``g_seat`` and ``g_x`` -- with respect to ``u``, into ``grad_u``."""
    N = a_base.shape[0]
    h = Ts
    c = h / 6.0
    grad_u[:] = 0.0
    du = M[M_K_MR] * M[M_INV_T_MR]                  # d(di/dt)/du
    im = M[M_INV_M]
    l0 = l1 = l2 = l3 = 0.0                         # adjoint of the state at sample k + 1
    for k in range(N - 1, -1, -1):
        x, v, z, i = Y[k, 0], Y[k, 1], Y[k, 2], Y[k, 3]
        Fx, Fv, Fz, Fi = _force_partials(x, v, z, i, M)
        g = g_seat[k] * im
        c0, c1, c2, c3 = g * Fx + g_x[k], g * Fv, g * Fz, g * Fi    # the cost's own dependence on sample k
        if k == N - 1:
            l0, l1, l2, l3 = c0, c1, c2, c3
            continue
        j = min(k // spc, u.shape[0] - 1)
        b = _jt(Z[k, 8], Z[k, 9], Z[k, 10], Z[k, 11], c * l0, c * l1, c * l2, c * l3, M)
        gu = c * l3
        s0, s1, s2, s3 = b
        kb0, kb1, kb2, kb3 = 2 * c * l0 + h * b[0], 2 * c * l1 + h * b[1], 2 * c * l2 + h * b[2], 2 * c * l3 + h * b[3]
        b = _jt(Z[k, 4], Z[k, 5], Z[k, 6], Z[k, 7], kb0, kb1, kb2, kb3, M)
        gu += kb3
        s0, s1, s2, s3 = s0 + b[0], s1 + b[1], s2 + b[2], s3 + b[3]
        kb0, kb1 = 2 * c * l0 + 0.5 * h * b[0], 2 * c * l1 + 0.5 * h * b[1]
        kb2, kb3 = 2 * c * l2 + 0.5 * h * b[2], 2 * c * l3 + 0.5 * h * b[3]
        b = _jt(Z[k, 0], Z[k, 1], Z[k, 2], Z[k, 3], kb0, kb1, kb2, kb3, M)
        gu += kb3
        s0, s1, s2, s3 = s0 + b[0], s1 + b[1], s2 + b[2], s3 + b[3]
        kb0, kb1 = c * l0 + 0.5 * h * b[0], c * l1 + 0.5 * h * b[1]
        kb2, kb3 = c * l2 + 0.5 * h * b[2], c * l3 + 0.5 * h * b[3]
        b = _jt(x, v, z, i, kb0, kb1, kb2, kb3, M)
        gu += kb3
        s0, s1, s2, s3 = s0 + b[0], s1 + b[1], s2 + b[2], s3 + b[3]
        grad_u[j] += gu * du
        l0, l1, l2, l3 = l0 + s0 + c0, l1 + s1 + c1, l2 + s2 + c2, l3 + s3 + c3

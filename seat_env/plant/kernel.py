"""The jitted plant: paper eqs. (1)-(5) with springs, limit stops, friction and
the optional effects of :mod:`seat_env.plant.effects`. Nothing else integrates
the plant.

Coordinates are relative to the base (spec ``plant-model.md``): ``x = q_1 - q_s``,
``v = x'``; the base acceleration ``a_base = q_s''`` drives the plant and
``a_seat = q_1'' = v' + a_base`` is what the seat accelerometer reads.

Integration: fixed-step RK4 with ``n_sub`` sub-steps per input sample of
period ``Ts``; ``a_base`` is interpolated linearly between samples, the
commanded voltage ``u`` is held over each sample (zero-order hold), delayed
(control_delay) and clipped to ``[u_min, u_max]`` (eq. 7). The derivative at
the end of a sub-step is the next sub-step's first stage (only eq. 5 sees the
new ``u``), so recording ``a_seat`` at every sample costs no extra evaluation.

The vectors' slots are declared once (:mod:`seat_env.layout`): a plant's
parameters :data:`PARAM` (packed by :func:`pack`), its state :data:`STATE`
(integrated states, base velocity, the driver's lag, the command delay line)
and the columns of a recorded trajectory :data:`TRAJECTORY`. Batched kernels
take ``S`` and ``P`` with one row per plant.
"""

from __future__ import annotations

import math
import os

import numba
import numpy as np
from numba import njit, prange

from ..layout import Layout

# The batched kernels launch threads at every env step. OpenMP's workers spin
# briefly before they sleep, so a launch does not wait for a sleeping core to
# wake; numba's workqueue always sleeps, and on a virtual machine the wake-up
# costs about as much as a step's work (docs/performance-notes.md). A short spin
# keeps a loaded machine from losing cores to idle spinners. Users' own settings win.
os.environ.setdefault("GOMP_SPINCOUNT", "10000")
if "NUMBA_THREADING_LAYER" not in os.environ and numba.config.THREADING_LAYER == "default":
    numba.config.THREADING_LAYER_PRIORITY = ["omp", "tbb", "workqueue"]

# Strict IEEE arithmetic (no fused multiply-add, no reassociation): the same
# inputs give the same bits whichever caller the kernel is inlined into, so the
# vector env equals N single envs bit for bit. The reciprocals are packed in P.
_FM = False
_HOT = dict(cache=True, fastmath=_FM)
_INLINE = dict(cache=True, fastmath=_FM, inline="always")

#: The parameter vector of one plant (:func:`pack`; SI units, eq. numbers of the paper).
PARAM = Layout(
    "plant parameters",
    ("inv_m_seat", "1 / m_seat, 1/kg (eq. 1)"),
    ("k_spring", "suspension spring stiffness, N/m"),
    ("x_stop", "half stroke to the limit stops, m"),
    ("k_stop", "stiffness of the limit stops, N/m"),
    ("c_stop", "damping of the limit stops, N s/m"),
    ("f_coulomb", "Coulomb friction force, N"),
    ("inv_v_friction", "1 / the friction's tanh velocity scale, s/m"),
    ("c_friction", "viscous friction, N s/m"),
    ("u_min", "lowest driver voltage, V (eq. 7)"),
    ("u_max", "highest driver voltage, V (eq. 7)"),
    ("c", "damper stiffness term c, N/m (eq. 2)"),
    ("f0", "damper force offset f0, N (eq. 2)"),
    ("delta", "Bouc-Wen delta, 1/m (eq. 3)"),
    ("beta", "Bouc-Wen beta, 1/m (eq. 3)"),
    ("gamma", "Bouc-Wen gamma, 1/m (eq. 3)"),
    ("a1", "damping d = a1 i + a0: a1, N s/(m A) (eq. 4)"),
    ("a0", "damping d = a1 i + a0: a0, N s/m (eq. 4)"),
    ("b2", "alpha = b2 i^2 + b1 i + b0: b2, N/A^2 (eq. 4)"),
    ("b1", "alpha: b1, N/A (eq. 4)"),
    ("b0", "alpha: b0, N (eq. 4)"),
    ("inv_t_mr", "1 / the coil's time constant, 1/s (eq. 5)"),
    ("k_mr", "coil current per volt, A/V (eq. 5)"),
    ("inv_m_body1", "1 / the first body mass, 1/kg (0: no body mass)"),
    ("k_body1", "first body mass's stiffness, N/m"),
    ("c_body1", "first body mass's damping, N s/m"),
    ("inv_m_body2", "1 / the second body mass, 1/kg (0: none)"),
    ("k_body2", "second body mass's stiffness, N/m"),
    ("c_body2", "second body mass's damping, N s/m"),
    ("delay_s", "command dead time, s"),
    ("f_stiction", "Stribeck breakaway force above Coulomb, N"),
    ("inv_v_stribeck", "1 / the Stribeck velocity, s/m"),
    ("half_free_play", "half the damper's free play, m"),
    ("k_mount", "damper mount stiffness, N/m"),
    ("c_mount", "damper mount damping, N s/m"),
    ("series_mount", "1: the damper sits behind a free play or compliant mount"),
    ("g_sky", "the plant's sky-hook gain, V s/m (eq. 6)"),
    ("m_seat", "seat mass with the load's rigid share, kg"),
    ("free_play_hold", "1: the piston is held inside its free play (backlash)"),
    ("driver_tau_s", "the driver's first-order lag, s"),
    ("min_internal_hz", "the lowest internal RK4 rate the plant needs, Hz"),
)

#: The state vector of one plant (:func:`new_state`).
STATE = Layout(
    "plant state",
    ("x", "relative displacement q_1 - q_s, m"),
    ("v", "relative velocity, m/s"),
    ("z", "Bouc-Wen hysteresis variable (eq. 3)"),
    ("i", "coil current, A (eq. 5)"),
    ("x_piston", "damper piston behind a free play or compliant mount, m"),
    ("x_body1", "first body mass relative to the base, m"),
    ("v_body1", "its velocity, m/s"),
    ("x_body2", "second body mass relative to the base, m"),
    ("v_body2", "its velocity, m/s"),
    ("v_base", "base velocity, m/s"),
    ("samples_integrated", "input samples integrated so far"),
    ("u_lagged", "the driver's lagged command, V"),
    tail=("delay_line", "commanded voltages, one entry per sample (control_delay)"),
)
#: States the RK4 integrates (``x`` ... ``v_body2``).
N_INTEGRATED = STATE.v_body2 + 1

#: The columns of a recorded trajectory (named as a measured run's columns).
TRAJECTORY = Layout(
    "trajectory columns",
    ("a_seat", "seat acceleration q_1'', m/s^2"),
    ("x_rel", "relative displacement, m"),
    ("v_rel", "relative velocity, m/s"),
    ("i", "coil current, A"),
    ("f_damper", "damper force F_mr, N"),
    ("v_abs", "absolute seat velocity (true), m/s"),
)

#: Contact stiffness of a free play whose mount is otherwise rigid, N/m.
K_CONTACT = 1.0e6


def pack(params, load_kg: float) -> np.ndarray:
    """The kernel's parameter vector for one plant carrying ``load_kg`` (kg)."""
    p = params
    if not (math.isfinite(load_kg) and load_kg >= 0.0):
        raise ValueError(f"load must be a non-negative number of kg, got {load_kg!r}")
    P = np.zeros(PARAM.size)
    r1, r2 = p.body_mass_ratio, p.body2_mass_ratio
    m_seat = p.m_frame + load_kg * (1.0 - r1 - r2)
    P[PARAM.m_seat] = m_seat
    P[PARAM.inv_m_seat] = 1.0 / m_seat
    P[PARAM.k_spring], P[PARAM.x_stop], P[PARAM.k_stop], P[PARAM.c_stop] = p.k_spring, p.x_stop, p.k_stop, p.c_stop
    P[PARAM.f_coulomb], P[PARAM.inv_v_friction], P[PARAM.c_friction] = p.f_coulomb, 1.0 / p.v_friction, p.c_friction
    P[PARAM.u_min], P[PARAM.u_max] = p.u_min, p.u_max
    P[PARAM.c], P[PARAM.f0], P[PARAM.delta], P[PARAM.beta], P[PARAM.gamma] = p.c, p.f0, p.delta, p.beta, p.gamma
    P[PARAM.a1], P[PARAM.a0], P[PARAM.b2], P[PARAM.b1], P[PARAM.b0] = p.a1, p.a0, p.b2, p.b1, p.b0
    P[PARAM.inv_t_mr], P[PARAM.k_mr] = 1.0 / p.t_mr, p.k_mr
    for (im, ik, ic), ratio, f_hz, zeta in (
        ((PARAM.inv_m_body1, PARAM.k_body1, PARAM.c_body1), r1, p.body_f_hz, p.body_zeta),
        ((PARAM.inv_m_body2, PARAM.k_body2, PARAM.c_body2), r2, p.body2_f_hz, p.body2_zeta),
    ):
        m_b = load_kg * ratio
        if m_b > 0.0:
            w = 2.0 * math.pi * f_hz
            P[im], P[ik], P[ic] = 1.0 / m_b, m_b * w * w, 2.0 * zeta * m_b * w
    P[PARAM.delay_s] = p.delay_s
    P[PARAM.f_stiction], P[PARAM.inv_v_stribeck] = p.f_stiction, 1.0 / p.v_stribeck
    P[PARAM.half_free_play] = 0.5 * p.free_play_m
    P[PARAM.free_play_hold] = p.free_play_hold
    P[PARAM.driver_tau_s] = p.driver_tau_s
    series = p.free_play_m > 0.0 or math.isfinite(p.k_mount)
    P[PARAM.series_mount] = 1.0 if series else 0.0
    P[PARAM.k_mount] = p.k_mount if math.isfinite(p.k_mount) else K_CONTACT
    P[PARAM.c_mount] = p.c_mount if math.isfinite(p.k_mount) else 0.0
    P[PARAM.g_sky] = p.g_sky
    P[PARAM.min_internal_hz] = min_internal_hz(p)
    return P


#: Internal rates, Hz, below which a plant's TFE or s_tx moves by more than 1e-4
#: (``seat-env benchmark accuracy``). The rigid plant meets it at one RK4 step per
#: 1 kHz sample, every effect at the ends of its range included; a damper behind a
#: series element (free play, a compliant mount) does not: its piston's velocity
#: switches with the contact, and RK4 converges at first order across it.
SERIES_MIN_HZ = 2000.0
#: A piston held inside its clearance slides along the contact boundary; finer
#: steps shrink its error but no affordable rate brings it below 1e-4.
HELD_PISTON_MIN_HZ = 4000.0


def min_internal_hz(params) -> float:
    """The lowest internal RK4 rate, Hz, that plant ``params`` needs (0: any)."""
    if params.free_play_m > 0.0 and params.free_play_hold > 0.0:
        return HELD_PISTON_MIN_HZ
    if params.free_play_m > 0.0 or math.isfinite(params.k_mount):
        return SERIES_MIN_HZ
    return 0.0


@njit(**_INLINE)
def plant_substeps(P, Ts, n_sub):
    """RK4 sub-steps per sample of period ``Ts`` for the plant ``P``: at least
    ``n_sub`` and at least its own minimum rate (``PARAM.min_internal_hz``)."""
    return max(n_sub, int(math.ceil(P[PARAM.min_internal_hz] * Ts - 1e-9)))


def substeps_for(P: np.ndarray, Ts: float, n_sub: int) -> int:
    """:func:`plant_substeps` of the most demanding row of ``P``."""
    rows = np.atleast_2d(P)
    return max(plant_substeps(row, float(Ts), int(n_sub)) for row in rows)


@njit(**_INLINE)
def p_tuple(P):
    """The parameter vector as a tuple of scalars: the sample loops read it from
    registers, not from ``P``, which may share its buffer with the state (the env's
    workspace) and would be reloaded after every store to the state."""
    return (P[0], P[1], P[2], P[3], P[4], P[5], P[6], P[7], P[8], P[9],
            P[10], P[11], P[12], P[13], P[14], P[15], P[16], P[17], P[18], P[19],
            P[20], P[21], P[22], P[23], P[24], P[25], P[26], P[27], P[28], P[29],
            P[30], P[31], P[32], P[33], P[34], P[35], P[36], P[37], P[38], P[39])


assert PARAM.size == 40, "p_tuple lists every entry of the parameter vector"


def ring_length(delay_s: float, Ts: float) -> int:
    """Delay-line entries needed for a delay of ``delay_s`` at sample period ``Ts``."""
    return int(math.ceil(delay_s / Ts)) + 3 if delay_s > 0.0 else 1


def new_state(P: np.ndarray, Ts: float) -> np.ndarray:
    """Plants at rest (all zeros), one row per row of ``P``, with delay lines long enough."""
    d = float(np.max(P[..., PARAM.delay_s]))
    return np.zeros(P.shape[:-1] + (STATE.delay_line + ring_length(d, Ts),))


#: tanh on |x| < 9.5 as a [9/8] rational, ``x P(x^2) / Q(x^2)`` (|error| < 3.1e-8, i.e. < 2e-6 N
#: of friction force), in place of libm's tanh inside the derivative: the numerator's and the
#: denominator's coefficients (``Q`` without its leading 1); the adjoint differentiates the same.
TANH_P = (0.9999998471888644, 0.13339043478426998, 0.0034463317073422867,
       1.9822810937261346e-05, 1.2312376447611757e-08)
TANH_Q = (0.4667231894028693, 0.025688036169656377, 0.00032061228284570575,
       7.339873912720377e-07)


@njit(**_INLINE)
def tanh_fast(x):
    if x >= 9.5:
        return 1.0
    if x <= -9.5:
        return -1.0
    s = x * x
    s2 = s * s
    # Estrin's scheme: shorter dependency chains than Horner's (the kernel is latency-bound)
    num = (TANH_P[0] + s * TANH_P[1]) + s2 * ((TANH_P[2] + s * TANH_P[3]) + s2 * TANH_P[4])
    den = (1.0 + s * TANH_Q[0]) + s2 * ((TANH_Q[1] + s * TANH_Q[2]) + s2 * TANH_Q[3])
    r = x * num / den
    return min(1.0, max(-1.0, r))


@njit(**_INLINE)
def damper_force(x, v, z, i, P):
    """Eqs. (2)-(4) at piston displacement ``x``, velocity ``v``: ``(F_mr, z')``."""
    d = P[PARAM.a1] * i + P[PARAM.a0]
    alpha = (P[PARAM.b2] * i + P[PARAM.b1]) * i + P[PARAM.b0]
    f_mr = d * v + P[PARAM.c] * x + alpha * z + P[PARAM.f0]
    dz = P[PARAM.delta] * v - P[PARAM.beta] * v * abs(z) - P[PARAM.gamma] * z * abs(v)
    return f_mr, dz


@njit(**_HOT)
def series_mount_force(x, v, z, i, xd, P):
    """The damper behind a mount spring k_m (|| c_m) with clearance +-gap: ``(F_mr, z', x_d')``.

    The piston is massless, so its velocity ``x_d'`` follows from force balance.
    Not inlined: only plants with a series mount call it, and the nominal plant's
    derivative stays small for the compiler."""
    d = P[PARAM.a1] * i + P[PARAM.a0]
    alpha = (P[PARAM.b2] * i + P[PARAM.b1]) * i + P[PARAM.b0]
    e = x - xd
    g = P[PARAM.half_free_play]
    rest = P[PARAM.c] * xd + alpha * z + P[PARAM.f0]
    if g == 0.0 or e > g or e < -g:
        ee = e - g if e > g else (e + g if e < -g else e)
        km = P[PARAM.k_mount]
        cm = P[PARAM.c_mount]
        vp = (km * ee + cm * v - rest) / (d + cm)
        f_mr = km * ee + cm * (v - vp)
    else:
        # inside the clearance the piston relaxes under its own force, or is
        # held by its seal (free_play_hold = 1: a pure backlash)
        vp = -rest / d * (1.0 - P[PARAM.free_play_hold])
        f_mr = 0.0
    dz = P[PARAM.delta] * vp - P[PARAM.beta] * vp * abs(z) - P[PARAM.gamma] * z * abs(vp)
    return f_mr, dz, vp


@njit(**_HOT)
def body_mass_force(k, c, inv_m, xb, vb, x, v, ab):
    """A body mass on the seat (spring ``k``, damper ``c``): ``(force on the seat, v_b')``.
    Not inlined, like :func:`series_mount_force`."""
    fb = k * (xb - x) + c * (vb - v)
    return fb, -fb * inv_m - ab


@njit(**_INLINE)
def deriv(y, ab, u, P):
    """Right-hand side at state ``y`` (the integrated slots of :data:`STATE`, ``x`` ... ``v_body2``),
    base acceleration ``ab`` and applied voltage ``u``.

    Returns ``(dy, a_seat, F_mr)`` with ``dy`` a 9-tuple."""
    x, v, z, i, xd, xb1, vb1, xb2, vb2 = y
    di = (P[PARAM.k_mr] * u - i) * P[PARAM.inv_t_mr]              # eq. (5)
    if P[PARAM.series_mount] > 0.0:
        f_mr, dz, dxd = series_mount_force(x, v, z, i, xd, P)
    else:
        f_mr, dz = damper_force(x, v, z, i, P)                    # eqs. (2)-(4)
        dxd = 0.0
    f_slide = P[PARAM.f_coulomb]
    if P[PARAM.f_stiction] > 0.0:
        r = v * P[PARAM.inv_v_stribeck]
        f_slide += P[PARAM.f_stiction] * math.exp(-r * r)          # Stribeck breakaway
    f = -P[PARAM.k_spring] * x - f_slide * tanh_fast(v * P[PARAM.inv_v_friction]) - P[PARAM.c_friction] * v - f_mr
    xs = P[PARAM.x_stop]
    if x > xs:
        f -= P[PARAM.k_stop] * (x - xs) + P[PARAM.c_stop] * v
    elif x < -xs:
        f -= P[PARAM.k_stop] * (x + xs) + P[PARAM.c_stop] * v
    dvb1 = 0.0
    dvb2 = 0.0
    if P[PARAM.inv_m_body1] > 0.0:
        fb, dvb1 = body_mass_force(P[PARAM.k_body1], P[PARAM.c_body1], P[PARAM.inv_m_body1], xb1, vb1, x, v, ab)
        f += fb
    if P[PARAM.inv_m_body2] > 0.0:
        fb, dvb2 = body_mass_force(P[PARAM.k_body2], P[PARAM.c_body2], P[PARAM.inv_m_body2], xb2, vb2, x, v, ab)
        f += fb
    a_seat = f * P[PARAM.inv_m_seat]                              # eq. (1)
    return (v, a_seat - ab, dz, di, dxd, vb1, dvb1, vb2, dvb2), a_seat, f_mr


@njit(**_INLINE)
def _axpy(y, c, k):
    return (y[0] + c * k[0], y[1] + c * k[1], y[2] + c * k[2], y[3] + c * k[3],
            y[4] + c * k[4], y[5] + c * k[5], y[6] + c * k[6], y[7] + c * k[7],
            y[8] + c * k[8])


@njit(**_INLINE)
def _with_di(k, y, u, P):
    """``k`` with its current derivative recomputed for voltage ``u`` (FSAL reuse)."""
    return (k[0], k[1], k[2], (P[PARAM.k_mr] * u - y[3]) * P[PARAM.inv_t_mr], k[4], k[5], k[6],
            k[7], k[8])


@njit(**_INLINE)
def rk4_step(y, k1, ab_mid, ab_end, u, h, P):
    """One RK4 step from ``y`` whose derivative is ``k1``; returns the new state
    and the derivative, a_seat and F_mr there."""
    k2, _, _ = deriv(_axpy(y, 0.5 * h, k1), ab_mid, u, P)
    k3, _, _ = deriv(_axpy(y, 0.5 * h, k2), ab_mid, u, P)
    k4, _, _ = deriv(_axpy(y, h, k3), ab_end, u, P)
    c = h / 6.0
    yn = (y[0] + c * (k1[0] + 2.0 * (k2[0] + k3[0]) + k4[0]),
          y[1] + c * (k1[1] + 2.0 * (k2[1] + k3[1]) + k4[1]),
          y[2] + c * (k1[2] + 2.0 * (k2[2] + k3[2]) + k4[2]),
          y[3] + c * (k1[3] + 2.0 * (k2[3] + k3[3]) + k4[3]),
          y[4] + c * (k1[4] + 2.0 * (k2[4] + k3[4]) + k4[4]),
          y[5] + c * (k1[5] + 2.0 * (k2[5] + k3[5]) + k4[5]),
          y[6] + c * (k1[6] + 2.0 * (k2[6] + k3[6]) + k4[6]),
          y[7] + c * (k1[7] + 2.0 * (k2[7] + k3[7]) + k4[7]),
          y[8] + c * (k1[8] + 2.0 * (k2[8] + k3[8]) + k4[8]))
    kn, a_seat, f_mr = deriv(yn, ab_end, u, P)
    return yn, kn, a_seat, f_mr


@njit(**_INLINE)
def clip_u(u, P):
    """Eq. (7): the driver's voltage limits (NaN falls to u_min)."""
    if u >= P[PARAM.u_max]:
        return P[PARAM.u_max]
    if u >= P[PARAM.u_min]:
        return u
    return P[PARAM.u_min]


@njit(**_HOT)
def _delayed_u(S, P, k, j, n_sub, Ts):
    """Mean over sub-step ``j`` of sample ``k`` of the held command delayed by
    ``delay_s`` (exact for a zero-order-hold signal, continuous in the delay)."""
    H = S.shape[0] - STATE.delay_line
    s0 = k + j / n_sub - P[PARAM.delay_s] / Ts
    m = math.floor(s0)
    w0 = min(m + 1.0 - s0, 1.0 / n_sub)
    mi = int(m)
    u_rest = clip_u(0.0, P)
    u0 = S[STATE.delay_line + mi % H] if mi >= 0 else u_rest
    u1 = S[STATE.delay_line + (mi + 1) % H] if mi + 1 >= 0 else u_rest
    return (w0 * u0 + (1.0 / n_sub - w0) * u1) * n_sub


@njit(**_INLINE)
def load_y(S):
    return (S[0], S[1], S[2], S[3], S[4], S[5], S[6], S[7], S[8])


@njit(**_INLINE)
def store_y(S, y):
    for q in range(N_INTEGRATED):
        S[q] = y[q]


@njit(**_HOT)
def start(S, P, ab, u):
    """Derivative (and a_seat, F_mr) at the current state: the first RK4 stage."""
    return deriv(load_y(S), ab, clip_u(u, P), P)


@njit(**_INLINE)
def _boundary(y, P, stop):
    """Signed distance to the limit stops (``stop``) or into the free play's contact."""
    if stop:
        return abs(y[0]) - P[PARAM.x_stop]
    return abs(y[0] - y[4]) - P[PARAM.half_free_play]


#: :func:`deriv` compiled on its own, for callers that need it once per plan or
#: control step (the MPC's planner and its mass estimate), not in an RK4 step.
deriv_apart = njit(**_HOT)(deriv.py_func)

#: :func:`rk4_step` compiled on its own, for the split sub-steps: called there
#: (a contact crossing is rare), so that :func:`_split_step` does not inline two
#: copies of four derivatives.
rk4_step_apart = njit(**_HOT)(rk4_step.py_func)


@njit(**_HOT)
def _split_step(y, k1, y_end, ta, da, u, h, P, stop):
    """The RK4 sub-step from ``y`` (derivative ``k1``) that ended at ``y_end`` on the
    other side of a contact boundary, redone as two steps meeting at the crossing
    (secant on the boundary's distance); returns its end state, derivative, a_seat, F_mr."""
    g0 = _boundary(y, P, stop)
    g1 = _boundary(y_end, P, stop)
    th = min(1.0, max(0.0, g0 / (g0 - g1))) if g0 != g1 else 0.5
    ym, km, _, _ = rk4_step_apart(y, k1, ta + 0.5 * th * da, ta + th * da, u, th * h, P)
    return rk4_step_apart(ym, km, ta + 0.5 * (1.0 + th) * da, ta + da, u, (1.0 - th) * h, P)


@njit(**_INLINE)
def advance_sample(S, P, y, k1, a0, a1, u_cmd, Ts, n_sub):
    """Integrate one sample period (``a_base`` from ``a0`` to ``a1``, command
    ``u_cmd`` held) from the state in ``S`` whose derivative is ``k1``, in the
    plant's ``n_sub`` RK4 sub-steps (:func:`plant_substeps`, which the caller
    takes once per run of samples). Returns ``(y, k1_next, a_seat, F_mr)`` at the
    end of the sample.

    A sub-step that crosses a contact boundary (where the stop's damping switches
    on, a jump that costs fixed-step RK4 its order) is split where the crossing
    lies, so that no RK4 stage straddles the jump. One function, not a sample step
    around a sub-step loop: each level of inlining copies the RK4 step's code again
    at compile time (docs/performance-notes.md)."""
    k = int(S[STATE.samples_integrated])
    u_now = clip_u(u_cmd, P)
    if P[PARAM.driver_tau_s] > 0.0:
        # the driver's first-order lag on the held command, exact per sample for a
        # held input (the lagged value is then held), from steady state at the start
        if k == 0:
            S[STATE.u_lagged] = u_now
        a = math.exp(-Ts / P[PARAM.driver_tau_s])
        S[STATE.u_lagged] = a * S[STATE.u_lagged] + (1.0 - a) * u_now
        u_now = S[STATE.u_lagged]
    delayed = P[PARAM.delay_s] > 0.0
    if delayed:
        S[STATE.delay_line + k % (S.shape[0] - STATE.delay_line)] = u_now
    h = Ts / n_sub
    a_seat = 0.0
    f_mr = 0.0
    da = a1 - a0 if n_sub == 1 else (a1 - a0) / n_sub  # the same bits, without a division per sample
    xs = P[PARAM.x_stop]
    g = P[PARAM.half_free_play]
    gap = g > 0.0 and P[PARAM.series_mount] > 0.0
    on_stop = abs(y[0]) > xs
    in_contact = gap and abs(y[0] - y[4]) > g
    for j in range(n_sub):
        u = _delayed_u(S, P, k, j, n_sub, Ts) if delayed else u_now
        k1 = _with_di(k1, y, u, P)
        ta = a0 + da * j
        yn, k1n, a_seat, f_mr = rk4_step(y, k1, ta + 0.5 * da, ta + da, u, h, P)
        stop_n = abs(yn[0]) > xs
        contact_n = gap and abs(yn[0] - yn[4]) > g
        if stop_n != on_stop or contact_n != in_contact:
            yn, k1n, a_seat, f_mr = _split_step(y, k1, yn, ta, da, u, h, P, stop_n != on_stop)
            stop_n = abs(yn[0]) > xs
            contact_n = gap and abs(yn[0] - yn[4]) > g
        y, k1, on_stop, in_contact = yn, k1n, stop_n, contact_n
    S[STATE.v_base] += 0.5 * (a0 + a1) * Ts
    S[STATE.samples_integrated] = k + 1
    return y, k1, a_seat, f_mr


@njit(**_INLINE)
def record_sample(S, y, a_seat, f_mr, rec, k):
    """Row ``k`` of ``rec`` for the state ``y`` (base velocity from ``S``)."""
    rec[k, TRAJECTORY.a_seat] = a_seat
    rec[k, TRAJECTORY.x_rel] = y[0]
    rec[k, TRAJECTORY.v_rel] = y[1]
    rec[k, TRAJECTORY.i] = y[3]
    rec[k, TRAJECTORY.f_damper] = f_mr
    rec[k, TRAJECTORY.v_abs] = y[1] + S[STATE.v_base]


@njit(**_HOT)
def integrate(S, P, a_base, u, Ts, n_sub, rec):
    """Open loop from the current state over the samples of ``a_base`` (length N)
    with per-sample held commands ``u``; ``rec`` (N x TRAJECTORY.size) receives a_seat, x, v,
    i, F_mr and v_abs at every sample time, row 0 being the current state."""
    N = a_base.shape[0]
    Pt = p_tuple(P)
    k1, a_seat, f_mr = start(S, Pt, a_base[0], u[0])
    y = load_y(S)
    record_sample(S, y, a_seat, f_mr, rec, 0)
    n_sub = plant_substeps(Pt, Ts, n_sub)
    for k in range(N - 1):
        y, k1, a_seat, f_mr = advance_sample(S, Pt, y, k1, a_base[k], a_base[k + 1], u[k], Ts, n_sub)
        record_sample(S, y, a_seat, f_mr, rec, k + 1)
    store_y(S, y)


@njit(cache=True, fastmath=_FM, parallel=True)
def integrate_batch(S, P, a_base, u, Ts, n_sub, rec):
    """:func:`integrate` for a batch: ``S`` (B x ns), ``P`` (B x PARAM.size), ``a_base`` and
    ``u`` (B x N), ``rec`` (B x N x TRAJECTORY.size); plants run in parallel threads."""
    for b in prange(S.shape[0]):
        integrate(S[b], P[b], a_base[b], u[b], Ts, n_sub, rec[b])


@njit(**_HOT)
def rk4_steps(S, P, ab, u, h, n):
    """``n`` bare RK4 steps of size ``h`` at constant inputs: the speed reference."""
    y = load_y(S)
    k1, _, _ = deriv(y, ab, u, P)
    for _ in range(n):
        y, k1, _, _ = rk4_step(y, k1, ab, ab, u, h, P)
    store_y(S, y)


@njit(cache=True, fastmath=_FM, parallel=True)
def rk4_steps_batch(S, P, ab, u, h, n):
    """:func:`rk4_steps` for every row of ``S`` and ``P`` in parallel threads."""
    for b in prange(S.shape[0]):
        rk4_steps(S[b], P[b], ab, u, h, n)

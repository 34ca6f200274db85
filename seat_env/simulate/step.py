"""The closed-loop control step, shared by the env, the vector env and the rollouts.

A control step holds one commanded voltage over ``n`` input samples, integrates
the plant (:mod:`seat_env.plant.kernel`), runs the sensors
(:mod:`seat_env.sensors`) and the Wd filter of the reward at every sample, and
leaves the observation at the step's end in ``obs`` and the step's statistics
(:data:`seat_env.rewards.STEP_STATS`) in ``stats``. The state of the loop beside
the plant's own is :data:`LOOP_STATE`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .. import metrics
from ..filters import biquad, highpass_step
from ..layout import Layout
from ..plant import kernel as K
from ..plant.kernel import PARAM, STATE, advance_sample, clip_u, load_y, start, store_y
from ..rewards import STEP_STATS
from ..sensors import OBS

#: Lowest internal integration rate, Hz (sub-steps per sample = ceil(rate / fs));
#: a plant that needs more gets more (:func:`seat_env.plant.kernel.min_internal_hz`).
INTERNAL_HZ = 1000.0

#: Slots of the Wd filter's sections (three biquads, ``scipy`` ``sos`` rows, flattened).
WD_SECTIONS = 18

#: The closed loop's state beside the plant's (``E``).
LOOP_STATE = Layout(
    "loop state",
    ("v_abs", "the v_abs estimate (high-pass of the inertial velocity), m/s"),
    ("v_abs_inertial", "the seat's inertial velocity at the last sample, m/s"),
    ("u_prev", "voltage applied over the last control step, V"),
    ("a_seat", "seat acceleration at the last sample, m/s^2"),
    ("wd_filter", 6, "states of the reward's three Wd biquads"),
    ("k1", K.N_INTEGRATED, "the plant's derivative at the last step's end (the next step's first RK4 stage)"),
    ("k1_valid", "1 once k1 holds a derivative"),
    tail=("law_state", "the control law's own state (seat_env.control.law_state_size)"),
)

#: The columns of a closed-loop record: the trajectory's and the command.
RECORD = K.TRAJECTORY.extended("closed-loop record", ("u", "commanded voltage, held from this sample, V"))

_HOT = dict(cache=True)  # strict IEEE, as the kernel (see plant/kernel.py)
_INLINE = dict(cache=True, inline="always")


def substeps(fs: float, internal_hz: float = INTERNAL_HZ) -> int:
    """RK4 sub-steps per sample at sample rate ``fs`` for the rate ``internal_hz``."""
    return max(1, int(math.ceil(internal_hz / fs - 1e-9)))


def padded_wd_sos(fs: float) -> np.ndarray:
    """The Wd filter's sections at ``fs``, padded with pass-through sections to three."""
    sos = metrics.wd_sos(fs)
    if sos.shape[0] < 3:
        sos = np.vstack([sos, np.tile([1.0, 0, 0, 1.0, 0, 0], (3 - sos.shape[0], 1))])
    return sos


@njit(**_HOT)
def observe(S, E, a_base_now, obs):
    obs[OBS.a_seat] = E[LOOP_STATE.a_seat]
    obs[OBS.a_base] = a_base_now
    obs[OBS.x_rel] = S[STATE.x]
    obs[OBS.v_rel] = S[STATE.v]
    obs[OBS.v_abs] = E[LOOP_STATE.v_abs]
    obs[OBS.u_prev] = E[LOOP_STATE.u_prev]


@njit(**_HOT)
def reset_observer(S, E, P, a_base0, obs):
    """Sensors at rest for the plant in ``S`` (called once at t = 0)."""
    E[:] = 0.0
    E[LOOP_STATE.u_prev] = clip_u(0.0, P)
    E[LOOP_STATE.v_abs_inertial] = S[STATE.v] + S[STATE.v_base]
    _, a_seat, _ = start(S, K.p_tuple(P), a_base0, 0.0)
    E[LOOP_STATE.a_seat] = a_seat
    observe(S, E, a_base0, obs)


@njit(**_INLINE)
def _load_k1(E):
    k = LOOP_STATE.k1
    return (E[k], E[k + 1], E[k + 2], E[k + 3], E[k + 4], E[k + 5], E[k + 6], E[k + 7], E[k + 8])


@njit(**_INLINE)
def _sections(sos):
    """The three Wd sections of ``sos`` (3 x 6, flattened to 18) as tuples
    (registers, as ``p_tuple``)."""
    return ((sos[0], sos[1], sos[2], sos[3], sos[4], sos[5]),
            (sos[6], sos[7], sos[8], sos[9], sos[10], sos[11]),
            (sos[12], sos[13], sos[14], sos[15], sos[16], sos[17]))


@njit(**_HOT)
def control_step(S, E, P, a_base, k0, n, u_cmd, Ts, n_sub, sos, pole, x_soft, stats, obs, rec):
    """Hold ``u_cmd`` over samples ``k0 .. k0+n`` of ``a_base``; statistics of the
    ``n`` new samples go to ``stats`` (:data:`~seat_env.rewards.STEP_STATS`), the
    observation at their end to ``obs``.
    When ``rec`` has rows, rows ``k0+1 .. k0+n`` get the trajectory and rows
    ``k0 .. k0+n-1`` the command (held from each sample, as the data contract says);
    without a record it is empty, so that the env step and both rollouts call one
    compiled step rather than each inlining a copy (docs/performance-notes.md).
    The first RK4 stage is the derivative the last step ended with
    (``LOOP_STATE.k1``), so that control steps integrate as one continuous run: a
    replay of the commands gives the same trajectory bit for bit."""
    Pt = K.p_tuple(P)
    if E[LOOP_STATE.k1_valid] > 0.0:
        k1 = _load_k1(E)
        a_seat, f_mr = E[LOOP_STATE.a_seat], 0.0
    else:
        k1, a_seat, f_mr = start(S, Pt, a_base[k0], u_cmd)
    x_stop = Pt[PARAM.x_stop]
    sum_aw2 = 0.0
    contact = 0.0
    depth2 = 0.0
    soft2 = 0.0
    x_max = -np.inf
    x_min = np.inf
    recording = rec.shape[0] > 0
    y = load_y(S)
    n_sub = K.plant_substeps(Pt, Ts, n_sub)
    s0, s1, s2 = _sections(sos)
    # the sensors' and the Wd filter's states stay in registers over the step
    # (E is a view of the workspace that S lives in: stores to it would be reloaded)
    wd = LOOP_STATE.wd_filter
    v_hp, v_raw = E[LOOP_STATE.v_abs], E[LOOP_STATE.v_abs_inertial]
    z0, z1, z2, z3, z4, z5 = E[wd], E[wd + 1], E[wd + 2], E[wd + 3], E[wd + 4], E[wd + 5]
    aw = 0.0
    for j in range(n):
        k = k0 + j
        y, k1, a_seat, f_mr = advance_sample(S, Pt, y, k1, a_base[k], a_base[k + 1], u_cmd, Ts, n_sub)
        v_abs = y[STATE.v] + S[STATE.v_base]
        v_hp = highpass_step(v_hp, v_abs, v_raw, pole)
        v_raw = v_abs
        aw, z0, z1 = biquad(s0, a_seat, z0, z1)
        aw, z2, z3 = biquad(s1, aw, z2, z3)
        aw, z4, z5 = biquad(s2, aw, z4, z5)
        sum_aw2 += aw * aw
        x = y[STATE.x]
        depth = abs(x) - x_stop
        if depth > 0.0:
            contact += 1.0
            depth2 += depth * depth
        beyond = abs(x) - x_soft
        if beyond > 0.0:
            soft2 += beyond * beyond
        x_max = max(x_max, x)
        x_min = min(x_min, x)
        if recording:
            K.record_sample(S, y, a_seat, f_mr, rec, k + 1)
            rec[k, RECORD.u] = u_cmd
    store_y(S, y)
    E[LOOP_STATE.v_abs], E[LOOP_STATE.v_abs_inertial] = v_hp, v_raw
    E[wd], E[wd + 1], E[wd + 2], E[wd + 3], E[wd + 4], E[wd + 5] = z0, z1, z2, z3, z4, z5
    for q in range(K.N_INTEGRATED):
        E[LOOP_STATE.k1 + q] = k1[q]
    E[LOOP_STATE.k1_valid] = 1.0
    u_applied = clip_u(u_cmd, Pt)
    E[LOOP_STATE.a_seat] = a_seat
    E[LOOP_STATE.u_prev] = u_applied
    stats[STEP_STATS.sum_aw2] = sum_aw2
    stats[STEP_STATS.samples] = n
    stats[STEP_STATS.stop_contact_samples] = contact
    stats[STEP_STATS.sum_stop_depth2] = depth2
    stats[STEP_STATS.x_max] = x_max
    stats[STEP_STATS.x_min] = x_min
    stats[STEP_STATS.u_applied] = u_applied
    stats[STEP_STATS.sum_soft_excess2] = soft2
    stats[STEP_STATS.last_aw2] = aw * aw
    observe(S, E, a_base[k0 + n], obs)

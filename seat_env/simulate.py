"""Making runs from the kernel: the closed-loop control step (shared by the env,
the vector env and the benchmarks), whole-run rollouts, and replay of measured runs.

A control step holds one commanded voltage over ``n`` input samples, integrates
the plant (:mod:`seat_env.plant.kernel`), runs the sensors
(:mod:`seat_env.sensors`) and the Wd filter of the reward at every sample, and
leaves the observation at the step's end in ``obs``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Sequence

import numba
import numpy as np
from numba import njit, prange
from numba.core import cgutils, types
from numba.extending import intrinsic

from . import metrics
from .control import law_u, law_vector
from .errors import InputError
from .excitation import Excitation
from .filters import biquad, highpass_pole, highpass_step
from .params import PlantParams
from .plant import kernel as K
from .plant.kernel import P_X_STOP, S_V, S_VS, S_X, advance_sample, clip_u, load_y, start, store_y
from .runs import MeasuredRun
from .sensors import F_HP_DEFAULT, NO, O_A_BASE, O_A_SEAT, O_U_PREV, O_V_ABS, O_V_REL, O_X_REL

#: Lowest internal integration rate, Hz (sub-steps per sample = ceil(rate / fs));
#: a plant that needs more gets more (:func:`seat_env.plant.kernel.min_internal_hz`).
INTERNAL_HZ = 1000.0

# ---- controller-side state E (sensors and the reward's Wd filter) ----
E_VABS, E_VABS_RAW, E_U_PREV, E_A_SEAT, E_WD = 0, 1, 2, 3, 4
#: the plant's derivative at the end of the last control step (its first RK4 stage
#: in the next: only eq. 5 sees the new command) and whether it is set
E_K1 = E_WD + 2 * 3
E_K1_SET = E_K1 + K.NY
NE = E_K1_SET + 1
# ---- per-step statistics ----
ST_SUM_AW2, ST_N, ST_CONTACT, ST_DEPTH2, ST_X_MAX, ST_X_MIN, ST_U, ST_SOFT2 = range(8)
NST = 8
# ---- extra recorded columns beside kernel.R_* ----
R_U = K.NR
NREC = K.NR + 1

_HOT = dict(cache=True)  # strict IEEE, as the kernel (see plant/kernel.py)
_INLINE = dict(cache=True, inline="always")


def substeps(fs: float, internal_hz: float = INTERNAL_HZ) -> int:
    return max(1, int(math.ceil(internal_hz / fs - 1e-9)))


@njit(**_HOT)
def observe(S, E, a_base_now, obs):
    obs[O_A_SEAT] = E[E_A_SEAT]
    obs[O_A_BASE] = a_base_now
    obs[O_X_REL] = S[S_X]
    obs[O_V_REL] = S[S_V]
    obs[O_V_ABS] = E[E_VABS]
    obs[O_U_PREV] = E[E_U_PREV]


@njit(**_HOT)
def reset_observer(S, E, P, a_base0, obs):
    """Sensors at rest for the plant in ``S`` (called once at t = 0)."""
    E[:] = 0.0
    E[E_U_PREV] = clip_u(0.0, P)
    E[E_VABS_RAW] = S[S_V] + S[S_VS]
    _, a_seat, _ = start(S, P, a_base0, 0.0)
    E[E_A_SEAT] = a_seat
    observe(S, E, a_base0, obs)


@njit(**_INLINE)
def _load_k1(E):
    return (E[E_K1], E[E_K1 + 1], E[E_K1 + 2], E[E_K1 + 3], E[E_K1 + 4], E[E_K1 + 5], E[E_K1 + 6],
            E[E_K1 + 7], E[E_K1 + 8])


@njit(**_INLINE)
def control_step(S, E, P, a_base, k0, n, u_cmd, Ts, n_sub, sos, pole, x_soft, stats, obs, rec):
    """Hold ``u_cmd`` over samples ``k0 .. k0+n`` of ``a_base``; statistics of the
    ``n`` new samples go to ``stats`` (sums of a_w^2, of the squared penetration
    into the stops and beyond ``+-x_soft``, contact samples, x range, the applied
    voltage), the observation at their end to ``obs``.
    When ``rec`` has rows, rows ``k0+1 .. k0+n`` get the trajectory and rows
    ``k0 .. k0+n-1`` the command (held from each sample, as the data contract says).
    The first RK4 stage is the derivative the last step ended with (``E_K1``), so
    that control steps integrate as one continuous run: a replay of the commands
    gives the same trajectory bit for bit."""
    Pt = K.p_tuple(P)
    if E[E_K1_SET] > 0.0:
        k1 = _load_k1(E)
        a_seat, f_mr = E[E_A_SEAT], 0.0
    else:
        k1, a_seat, f_mr = start(S, Pt, a_base[k0], u_cmd)
    x_stop = Pt[P_X_STOP]
    sum_aw2 = 0.0
    contact = 0.0
    depth2 = 0.0
    soft2 = 0.0
    x_max = -np.inf
    x_min = np.inf
    recording = rec is not None and rec.shape[0] > 0
    y = load_y(S)
    n_sub = K.plant_substeps(Pt, Ts, n_sub)
    s0, s1, s2 = _sections(sos)
    # the sensors' and the Wd filter's states stay in registers over the step
    # (E is a view of the workspace that S lives in: stores to it would be reloaded)
    v_hp, v_raw = E[E_VABS], E[E_VABS_RAW]
    z0, z1, z2, z3, z4, z5 = E[E_WD], E[E_WD + 1], E[E_WD + 2], E[E_WD + 3], E[E_WD + 4], E[E_WD + 5]
    for j in range(n):
        k = k0 + j
        y, k1, a_seat, f_mr = advance_sample(S, Pt, y, k1, a_base[k], a_base[k + 1], u_cmd, Ts, n_sub)
        v_abs = y[1] + S[S_VS]
        v_hp = highpass_step(v_hp, v_abs, v_raw, pole)
        v_raw = v_abs
        aw, z0, z1 = biquad(s0, a_seat, z0, z1)
        aw, z2, z3 = biquad(s1, aw, z2, z3)
        aw, z4, z5 = biquad(s2, aw, z4, z5)
        sum_aw2 += aw * aw
        x = y[0]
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
            K._record(S, y, a_seat, f_mr, rec, k + 1)
            rec[k, R_U] = u_cmd
    store_y(S, y)
    E[E_VABS], E[E_VABS_RAW] = v_hp, v_raw
    E[E_WD], E[E_WD + 1], E[E_WD + 2], E[E_WD + 3], E[E_WD + 4], E[E_WD + 5] = z0, z1, z2, z3, z4, z5
    for q in range(K.NY):
        E[E_K1 + q] = k1[q]
    E[E_K1_SET] = 1.0
    u_applied = clip_u(u_cmd, Pt)
    E[E_A_SEAT] = a_seat
    E[E_U_PREV] = u_applied
    stats[ST_SUM_AW2] = sum_aw2
    stats[ST_N] = n
    stats[ST_CONTACT] = contact
    stats[ST_DEPTH2] = depth2
    stats[ST_X_MAX] = x_max
    stats[ST_X_MIN] = x_min
    stats[ST_U] = u_applied
    stats[ST_SOFT2] = soft2
    observe(S, E, a_base[k0 + n], obs)


@njit(**_INLINE)
def _sections(sos):
    """The three Wd sections of ``sos`` (3 x 6, flattened to 18) as tuples
    (registers, as ``p_tuple``)."""
    return ((sos[0], sos[1], sos[2], sos[3], sos[4], sos[5]),
            (sos[6], sos[7], sos[8], sos[9], sos[10], sos[11]),
            (sos[12], sos[13], sos[14], sos[15], sos[16], sos[17]))


# ---- the env's workspace: every array of one plant's control step in one buffer,
# so that a Python-side env step crosses into numba with four arguments ----
W_K, W_SPC, W_TS, W_NSUB, W_POLE, W_XSOFT = 0, 1, 2, 3, 4, 5
#: the default reward's weights (rewards.WdReward) and the episode's x range so far
W_WD_SCALE, W_STOP_PEN, W_STROKE_PEN, W_X_MAX, W_X_MIN = 6, 7, 8, 9, 10
W_HEAD = 12
W_P = W_HEAD
W_SOS = W_P + K.NP
W_E = W_SOS + 18
W_ST = W_E + NE
W_OBS = W_ST + NST
W_HI = W_OBS + NO
W_S = W_HI + NO


def workspace_size(state_len: int) -> int:
    return W_S + state_len


def workspace_views(W: np.ndarray, state_len: int) -> dict[str, np.ndarray]:
    """Named numpy views into a workspace row (P, sos, E, stats, obs, obs_hi, S)."""
    return {"P": W[..., W_P:W_SOS], "sos": W[..., W_SOS:W_E].reshape(W.shape[:-1] + (3, 6)),
            "E": W[..., W_E:W_ST], "stats": W[..., W_ST:W_OBS], "obs": W[..., W_OBS:W_HI],
            "obs_hi": W[..., W_HI:W_S], "S": W[..., W_S:W_S + state_len]}


@njit(**_INLINE)
def _views(W):
    return (W[W_P:W_SOS], W[W_SOS:W_E], W[W_E:W_ST], W[W_ST:W_OBS],
            W[W_OBS:W_HI], W[W_HI:W_S], W[W_S:])


@njit(**_INLINE)
def _export_obs(obs, hi, out):
    for q in range(NO):
        out[q] = min(hi[q], max(-hi[q], obs[q]))


@njit(**_INLINE)
def wd_reward(stats, wd_scale, stop_penalty, stroke_penalty):
    """:class:`seat_env.rewards.WdReward` of one step's ``stats``: ``(r, r_wd, r_stop)``."""
    n = stats[ST_N]
    r_wd = -stats[ST_SUM_AW2] / n * wd_scale
    r_stop = -(stop_penalty * stats[ST_DEPTH2] + stroke_penalty * stats[ST_SOFT2]) * 1e6 / n
    return r_wd + r_stop, r_wd, r_stop


@njit(**_HOT)
def env_step_record(W, a_base, out, u, rec):
    """One env step on workspace ``W``: hold ``u`` over the next ``W[W_SPC]`` samples,
    advance the sample index, write the clipped observation to ``out`` (float32)
    and, if ``rec`` is an array with rows (not None), the trajectory of the step's samples. Returns the
    default reward's terms and the step's books: ``(r, r_wd, r_stop, u_applied,
    stop_contact, s_tx_mm)``, s_tx over the episode so far."""
    W, a_base, out = _borrowed(W), _borrowed(a_base), _borrowed(out)
    P, sos, E, stats, obs, hi, S = _views(W)
    k0 = int(W[W_K])
    n = int(W[W_SPC])
    control_step(S, E, P, a_base, k0, n, u, W[W_TS], int(W[W_NSUB]), sos, W[W_POLE], W[W_XSOFT], stats, obs,
                 rec)
    W[W_K] = k0 + n
    _export_obs(obs, hi, out)
    W[W_X_MAX] = max(W[W_X_MAX], stats[ST_X_MAX])
    W[W_X_MIN] = min(W[W_X_MIN], stats[ST_X_MIN])
    r, r_wd, r_stop = wd_reward(stats, W[W_WD_SCALE], W[W_STOP_PEN], W[W_STROKE_PEN])
    return r, r_wd, r_stop, stats[ST_U], stats[ST_CONTACT] > 0.0, (W[W_X_MAX] - W[W_X_MIN]) * 1e3


@njit(**_HOT)
def env_step(W, a_base, out, u):
    """:func:`env_step_record` without a trajectory."""
    return env_step_record(W, a_base, out, u, None)


@intrinsic
def _borrowed(typingctx, arr):
    """``arr`` without its memory's reference count: views taken of it cost no
    atomic increments and decrements (a quarter of a 10-sample env step, and a cache
    line that two threads fought over). Only for arrays that outlive every use of
    the result: the caller's own arguments, within the call. Not for a 1-D array
    that a ``prange`` body writes to: numba's parallel lowering loses those writes."""
    if not isinstance(arr, types.Array):
        return None

    def codegen(context, builder, sig, args):
        src = context.make_array(sig.args[0])(context, builder, args[0])
        dst = context.make_array(sig.return_type)(context, builder)
        for field in ("nitems", "itemsize", "data", "shape", "strides"):
            setattr(dst, field, getattr(src, field))
        dst.meminfo = cgutils.get_null_value(dst.meminfo.type)
        dst.parent = cgutils.get_null_value(dst.parent.type)
        return dst._getvalue()

    return arr(arr), codegen


@intrinsic
def _fetch_add(typingctx, arr, index, value):
    """Atomically ``arr[index] += value`` (1-D int64 ``arr``, relaxed order);
    returns the value before."""
    if not (isinstance(arr, types.Array) and arr.dtype == types.int64 and arr.ndim == 1):
        return None
    sig = types.int64(arr, types.intp, types.int64)

    def codegen(context, builder, sig, args):
        ary = context.make_array(sig.args[0])(context, builder, args[0])
        ptr = cgutils.get_item_pointer(context, builder, sig.args[0], ary, [args[1]])
        return builder.atomic_rmw("add", ptr, args[2], "monotonic")

    return sig, codegen


def compiled_for(dispatcher, *args):
    """The compiled version of the jitted ``dispatcher`` for exactly the types of
    ``args``, callable without numba's per-call type resolution (a third of the
    call's cost on a 2 us env step). Only for arguments of those very types (the
    caller's own buffers): it does not check them. The dispatcher itself where
    numba does not expose that version."""
    try:
        entry = dispatcher.compile(tuple(numba.typeof(a) for a in args))
    except (AttributeError, TypeError, ValueError, NotImplementedError):
        return dispatcher
    return entry if callable(entry) else dispatcher


@njit(**_HOT)
def env_reset(W, a_base, out, rec):
    """Plant and sensors at rest at sample 0; row 0 of ``rec`` (if any) gets t = 0."""
    P, sos, E, stats, obs, hi, S = _views(W)
    S[:] = 0.0
    W[W_K] = 0.0
    W[W_X_MAX] = 0.0
    W[W_X_MIN] = 0.0
    reset_observer(S, E, P, a_base[0], obs)
    _export_obs(obs, hi, out)
    if rec.shape[0] > 0:
        k1, a_seat, f_mr = start(S, P, a_base[0], 0.0)
        K._record(S, load_y(S), a_seat, f_mr, rec, 0)
        rec[0, R_U] = 0.0


#: Rows of the batched step's results: the reward's terms, the applied voltage, s_tx (mm).
RES_R, RES_R_WD, RES_R_STOP, RES_U, RES_S_TX = range(5)
NRES = 5
#: Rows of the batched step's flags.
FL_CLIPPED, FL_CONTACT, FL_TRUNCATED, FL_TERMINATED = range(4)
NFL = 4


@njit(**_INLINE)
def _vector_row(W, a_base, out, u, pending, steps_left, next_step, res, flags, b):
    """Sub-env ``b`` of :func:`vector_step`."""
    if pending[b]:
        for q in range(NRES):
            res[q, b] = 0.0
        for q in range(NFL):
            flags[q, b] = False
        return
    r, r_wd, r_stop, u_applied, contact, s_tx = env_step_record(W[b], a_base[b], out[b], u[b], None)
    res[RES_R, b], res[RES_R_WD, b], res[RES_R_STOP, b] = r, r_wd, r_stop
    res[RES_U, b], res[RES_S_TX, b] = u_applied, s_tx
    steps_left[b] -= 1
    ended = steps_left[b] <= 0
    flags[FL_CLIPPED, b] = u_applied != u[b]
    flags[FL_CONTACT, b] = contact
    flags[FL_TRUNCATED, b] = ended
    flags[FL_TERMINATED, b] = False
    if next_step:
        pending[b] = ended


@njit(**_INLINE)
def _first_nan(u):
    for b in range(u.shape[0]):
        if math.isnan(u[b]):
            return b
    return -1


@njit(**_INLINE)
def _ends(flags):
    """Episodes that ended in the step whose flags these are."""
    ends = 0
    for b in range(flags.shape[1]):
        ends += flags[FL_TRUNCATED, b]
    return ends


#: Sub-envs handed out at a time by :func:`vector_step`'s work sharing.
STEAL_CHUNK = 4


def steal_counters() -> np.ndarray:
    """The scratch of :func:`vector_step`: chunks taken of each thread's block, at
    ``[8 h]`` (a cache line each), for numba's current number of threads."""
    return np.zeros(8 * max(1, numba.get_num_threads()), dtype=np.int64)


@njit(cache=True, parallel=True)
def vector_step(W, a_base, out, u, pending, steps_left, next_step, res, flags, taken):
    """One step of every sub-env (rows of ``W``, ``a_base``, ``out``; voltages ``u``)
    in threads, with the vector env's books: a sub-env whose reset is ``pending``
    (NEXT_STEP autoreset) is not stepped and gets zeros; the others count down
    ``steps_left`` and, with ``next_step``, become pending when it reaches zero.
    Column ``b`` of ``res`` (NRES x N) and ``flags`` (NFL x N) gets sub-env ``b``'s
    results. Returns ``(b, ends)``: the first sub-env whose voltage is NaN (then
    nothing was stepped) or -1, and how many episodes ended.

    Each thread owns a block of sub-envs (their rows stay in its core's cache) and
    takes them ``STEAL_CHUNK`` at a time; a thread done with its block takes what
    is left of the others'. A step ends with its slowest thread, and on a shared
    machine a core often runs slow for a moment: fixed halves lost 5-15 % to that.
    ``taken`` (:func:`steal_counters`) is the scratch of that sharing; its length
    sets the threads used. Which thread steps a sub-env does not change its bits."""
    bad = _first_nan(u)
    if bad >= 0:
        return bad, 0
    W, a_base, out = _borrowed(W), _borrowed(a_base), _borrowed(out)
    N = W.shape[0]
    T = max(1, min(taken.shape[0] // 8, N))
    block = (N + T - 1) // T
    taken[:] = 0
    for t in prange(T):
        for s in range(T):
            h = (t + s) % T
            lo = h * block
            hi = min(N, lo + block)
            while True:
                b0 = lo + STEAL_CHUNK * _fetch_add(taken, 8 * h, 1)
                if b0 >= hi:
                    break
                for b in range(b0, min(hi, b0 + STEAL_CHUNK)):
                    _vector_row(W, a_base, out, u, pending, steps_left, next_step, res, flags, b)
    return -1, _ends(flags)


@njit(**_HOT)
def vector_step_serial(W, a_base, out, u, pending, steps_left, next_step, res, flags, taken):
    """:func:`vector_step` on the calling thread (cheaper for small batches; ``taken``
    is not used)."""
    bad = _first_nan(u)
    if bad >= 0:
        return bad, 0
    W, a_base, out, u, pending = _borrowed(W), _borrowed(a_base), _borrowed(out), _borrowed(u), _borrowed(pending)
    steps_left, res, flags = _borrowed(steps_left), _borrowed(res), _borrowed(flags)
    for b in range(W.shape[0]):
        _vector_row(W, a_base, out, u, pending, steps_left, next_step, res, flags, b)
    return -1, _ends(flags)


@njit(**_HOT)
def rollout(S, E, P, a_base, Ts, n_sub, spc, L, sos, pole, rec):
    """Closed loop over all of ``a_base`` with the jitted law ``L`` deciding every
    ``spc`` samples; ``rec`` (N x NREC) receives the whole trajectory."""
    N = a_base.shape[0]
    obs = np.empty(NO)
    stats = np.empty(NST)
    reset_observer(S, E, P, a_base[0], obs)
    k1, a_seat, f_mr = start(S, P, a_base[0], 0.0)
    K._record(S, load_y(S), a_seat, f_mr, rec, 0)
    k = 0
    u = 0.0
    sections = sos.reshape(18)
    while k < N - 1:
        n = min(spc, N - 1 - k)
        u = law_u(L, obs)
        control_step(S, E, P, a_base, k, n, u, Ts, n_sub, sections, pole, np.inf, stats, obs, rec)
        k += n
    rec[N - 1, R_U] = u


@njit(cache=True, parallel=True)
def rollout_batch(S, E, P, a_base, Ts, n_sub, spc, L, sos, pole, rec):
    """:func:`rollout` over a batch (rows of S, E, P, a_base, L, rec) in parallel."""
    for b in prange(S.shape[0]):
        rollout(S[b], E[b], P[b], a_base[b], Ts, n_sub, spc, L[b], sos, pole, rec[b])


# --------------------------------------------------------------------------- API

@dataclass(frozen=True)
class Controller:
    """A classical controller: ``constant`` (passive, ``u`` V), ``skyhook`` (eqs. 6-7,
    gain ``g_sky`` V s/m) or ``guard`` (stroke guard at ``x_guard`` m, optionally on
    top of sky-hook). ``u_min``/``u_max`` default to the plant's limits."""

    kind: str
    u: float = 0.0
    g_sky: float | None = None
    x_guard: float = 0.01
    guard_on_skyhook: bool = False
    u_min: float | None = None
    u_max: float | None = None

    def limits(self, params: PlantParams) -> tuple[float, float]:
        lo = params.u_min if self.u_min is None else self.u_min
        hi = params.u_max if self.u_max is None else self.u_max
        return lo, hi

    def law(self, params: PlantParams) -> np.ndarray:
        lo, hi = self.limits(params)
        g = params.g_sky if self.g_sky is None else self.g_sky
        return law_vector(self.kind, u=self.u, g_sky=g, u_min=lo, u_max=hi, x_guard=self.x_guard,
                          guard_on_skyhook=self.guard_on_skyhook)

    def meta(self, params: PlantParams) -> dict[str, Any]:
        """The sidecar's ``controller`` object (spec ``measured-runs.md``)."""
        lo, hi = self.limits(params)
        if self.kind == "constant":
            return {"type": "constant", "u": self.u}
        g = params.g_sky if self.g_sky is None else self.g_sky
        if self.kind == "skyhook":
            return {"type": "skyhook", "g_sky": g, "u_min": lo, "u_max": hi}
        return {"type": "other", "name": "stroke-guard", "x_guard": self.x_guard,
                "on_skyhook": self.guard_on_skyhook, "g_sky": g, "u_min": lo, "u_max": hi}


@dataclass
class Setup:
    """Everything fixed about how a run is simulated."""

    fs: float = 1000.0
    control_hz: float | None = None          # None: the controller decides at every sample
    internal_hz: float = INTERNAL_HZ
    f_hp: float = F_HP_DEFAULT                 # absolute-velocity estimator's corner, Hz

    @property
    def Ts(self) -> float:
        return 1.0 / self.fs

    @property
    def samples_per_control(self) -> int:
        if self.control_hz is None:
            return 1
        spc = self.fs / self.control_hz
        if abs(spc - round(spc)) > 1e-6 or round(spc) < 1:
            raise InputError(f"control rate {self.control_hz} Hz must divide the sample rate {self.fs} Hz")
        return int(round(spc))


def padded_wd_sos(fs: float) -> np.ndarray:
    """The Wd filter's sections at ``fs``, padded with pass-through sections to three."""
    sos = metrics.wd_sos(fs)
    if sos.shape[0] < 3:
        sos = np.vstack([sos, np.tile([1.0, 0, 0, 1.0, 0, 0], (3 - sos.shape[0], 1))])
    return sos


def _pack(params: PlantParams, load_kg: float) -> np.ndarray:
    try:
        P = K.pack(params, load_kg)
    except ValueError as exc:
        raise InputError(str(exc)) from None
    return P


def simulate(params: PlantParams, load_kg: float, excitation: Excitation, controller: Controller,
             setup: Setup | None = None, name: str = "sim", notes: str = "") -> MeasuredRun:
    """One closed-loop run of the model, as a measured run of the data contract."""
    setup = setup or Setup(fs=excitation.fs)
    if abs(setup.fs - excitation.fs) > 1e-9:
        raise InputError(f"excitation sampled at {excitation.fs} Hz, setup at {setup.fs} Hz")
    rec = _rollout_many(params, [load_kg], [excitation.a_base], [controller], setup)[0]
    meta: dict[str, Any] = {"load_kg": float(load_kg), "controller": controller.meta(params),
                            "excitation": {"kind": "white-noise" if excitation.q_base is not None
                                           else "recorded", "rms_ms2": round(excitation.rms, 6)},
                            "notes": notes or "simulated by seat-env"}
    return _run_from_rec(name, excitation.a_base, rec, rec[:, R_U], setup.fs, meta)


def _rollout_many(params: PlantParams | Sequence[PlantParams], loads: Sequence[float],
                  a_bases: Sequence[np.ndarray], controllers: Sequence[Controller],
                  setup: Setup) -> np.ndarray:
    """Batch of closed-loop rollouts (equal lengths); returns (B, N, NREC)."""
    B = len(loads)
    plist = list(params) if isinstance(params, (list, tuple)) else [params] * B
    P = np.stack([_pack(p, m) for p, m in zip(plist, loads)])
    L = np.stack([c.law(p) for c, p in zip(controllers, plist)])
    A = np.ascontiguousarray(np.stack(a_bases), dtype=float)
    S = K.new_state(P, setup.Ts)
    E = np.zeros((B, NE))
    rec = np.zeros((B, A.shape[1], NREC))
    sos = padded_wd_sos(setup.fs)
    rollout_batch(S, E, P, A, setup.Ts, substeps(setup.fs, setup.internal_hz), setup.samples_per_control,
                  L, sos, highpass_pole(setup.f_hp, setup.Ts), rec)
    return rec


def rollout_criteria(params, loads, a_bases, controllers, setup: Setup) -> list[metrics.Criteria]:
    """TFE and s_tx of a batch of closed-loop runs (used by benchmarks and calibration)."""
    rec = _rollout_many(params, loads, a_bases, controllers, setup)
    return [metrics.criteria(a, r[:, K.R_A_SEAT], r[:, K.R_X], setup.fs) for a, r in zip(a_bases, rec)]


def _run_from_rec(name: str, a_base: np.ndarray, rec: np.ndarray, u: np.ndarray, fs: float,
                  meta: dict, t: np.ndarray | None = None) -> MeasuredRun:
    """A measured run whose columns are views of ``rec`` (N x >= NR; no copies)."""
    t = np.arange(a_base.size) / fs if t is None else t
    return MeasuredRun(name=name, t=t, a_base=np.array(a_base, dtype=float), a_seat=rec[:, K.R_A_SEAT],
                       x_rel=rec[:, K.R_X], u=np.array(u, dtype=float), meta=meta,
                       extra={"i": rec[:, K.R_I], "f_damper": rec[:, K.R_F_MR], "v_rel": rec[:, K.R_V],
                              "v_abs": rec[:, K.R_V_ABS]})


def replay_arrays(params: PlantParams, load_kg: float, a_base: np.ndarray, u: np.ndarray, fs: float,
                  internal_hz: float = INTERNAL_HZ) -> np.ndarray:
    """Open-loop trajectory (N x kernel.NR) of the model driven by ``a_base`` and ``u``."""
    P = _pack(params, load_kg)
    S = K.new_state(P, 1.0 / fs)
    rec = np.empty((a_base.size, K.NR))
    K.integrate(S, P, np.ascontiguousarray(a_base, dtype=float), np.ascontiguousarray(u, dtype=float),
                1.0 / fs, substeps(fs, internal_hz), rec)
    return rec


def replay(params: PlantParams, run: MeasuredRun, internal_hz: float = INTERNAL_HZ) -> MeasuredRun:
    """The model's run for a measured one: its ``a_base`` and its recorded ``u``
    drive the model open loop from rest; same name, same sidecar (noted)."""
    rec = replay_arrays(params, run.load_kg, run.a_base, run.u, run.fs, internal_hz)
    meta = dict(run.meta)
    meta["notes"] = (f"seat-env replay of {run.name} through the model; " + str(run.meta.get("notes", ""))).strip()
    return _run_from_rec(run.name, run.a_base, rec, run.u, run.fs, meta, t=run.t.copy())

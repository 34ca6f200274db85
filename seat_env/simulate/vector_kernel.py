"""The vector env's step kernel: one env step of every sub-env, in threads that
share the sub-envs, with the vector env's books (autoreset, step counts)."""

from __future__ import annotations

import math

import numba
import numpy as np
from numba import njit, prange

from ..layout import Layout
from .intrinsics import borrowed, fetch_add
from .step import RECORD
from .workspace import env_step_record

#: Rows of the batched step's results (one column per sub-env).
VECTOR_RESULT = Layout(
    "vector step results",
    ("reward", "the default reward"),
    ("reward_wd", "its Wd term"),
    ("reward_stop", "its stroke terms"),
    ("u_applied", "voltage applied over the step, V"),
    ("s_tx_mm", "stroke used over the episode so far, mm"),
)
#: Rows of the batched step's flags (one column per sub-env).
VECTOR_FLAG = Layout(
    "vector step flags",
    ("u_clipped", "the action was outside the driver's limits"),
    ("stop_contact", "the seat touched a limit stop"),
    ("truncated", "the episode ended"),
    ("terminated", "never set: the env does not terminate"),
)

#: Sub-envs handed out at a time by :func:`vector_step`'s work sharing.
STEAL_CHUNK = 4

_HOT = dict(cache=True)  # strict IEEE, as the kernel (see plant/kernel.py)
_INLINE = dict(cache=True, inline="always")


@njit(**_INLINE)
def _vector_row(W, a_base, out, u, pending, steps_left, next_step, res, flags, b, no_record):
    """Sub-env ``b`` of :func:`vector_step` (``no_record``: an empty record, see :func:`.workspace.env_step`)."""
    if pending[b]:
        for q in range(VECTOR_RESULT.size):
            res[q, b] = 0.0
        for q in range(VECTOR_FLAG.size):
            flags[q, b] = False
        return
    r, r_wd, r_stop, u_applied, contact, s_tx = env_step_record(W[b], a_base[b], out[b], u[b], no_record)
    res[VECTOR_RESULT.reward, b], res[VECTOR_RESULT.reward_wd, b], res[VECTOR_RESULT.reward_stop, b] = \
        r, r_wd, r_stop
    res[VECTOR_RESULT.u_applied, b], res[VECTOR_RESULT.s_tx_mm, b] = u_applied, s_tx
    steps_left[b] -= 1
    ended = steps_left[b] <= 0
    flags[VECTOR_FLAG.u_clipped, b] = u_applied != u[b]
    flags[VECTOR_FLAG.stop_contact, b] = contact
    flags[VECTOR_FLAG.truncated, b] = ended
    flags[VECTOR_FLAG.terminated, b] = False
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
        ends += flags[VECTOR_FLAG.truncated, b]
    return ends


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
    Column ``b`` of ``res`` (:data:`VECTOR_RESULT`) and ``flags``
    (:data:`VECTOR_FLAG`) gets sub-env ``b``'s results. Returns ``(b, ends)``: the
    first sub-env whose voltage is NaN (then nothing was stepped) or -1, and how
    many episodes ended.

    Each thread owns a block of sub-envs (their rows stay in its core's cache) and
    takes them ``STEAL_CHUNK`` at a time; a thread done with its block takes what
    is left of the others'. A step ends with its slowest thread, and on a shared
    machine a core often runs slow for a moment: the sharing keeps the others busy
    meanwhile. ``taken`` (:func:`steal_counters`) is the scratch of that sharing;
    its length sets the threads used. Which thread steps a sub-env does not change
    its bits."""
    bad = _first_nan(u)
    if bad >= 0:
        return bad, 0
    W, a_base, out = borrowed(W), borrowed(a_base), borrowed(out)
    no_record = borrowed(np.empty((0, RECORD.size)))  # empty: its memory is never read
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
                b0 = lo + STEAL_CHUNK * fetch_add(taken, 8 * h, 1)
                if b0 >= hi:
                    break
                for b in range(b0, min(hi, b0 + STEAL_CHUNK)):
                    _vector_row(W, a_base, out, u, pending, steps_left, next_step, res, flags, b, no_record)
    return -1, _ends(flags)


@njit(**_HOT)
def vector_step_serial(W, a_base, out, u, pending, steps_left, next_step, res, flags, taken):
    """:func:`vector_step` on the calling thread (cheaper for small batches; ``taken``
    is not used)."""
    bad = _first_nan(u)
    if bad >= 0:
        return bad, 0
    W, a_base, out, u, pending = borrowed(W), borrowed(a_base), borrowed(out), borrowed(u), borrowed(pending)
    steps_left, res, flags = borrowed(steps_left), borrowed(res), borrowed(flags)
    no_record = borrowed(np.empty((0, RECORD.size)))
    for b in range(W.shape[0]):
        _vector_row(W, a_base, out, u, pending, steps_left, next_step, res, flags, b, no_record)
    return -1, _ends(flags)

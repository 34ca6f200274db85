"""Closed-loop runs of any law (:mod:`seat_env.laws.dispatch`), batched, with the
run's criteria accumulated in the loop instead of a recorded trajectory.

The plant, the sensors and the Wd filter are those of the env and the benchmarks
(:func:`seat_env.simulate.control_step`), bit for bit; the law decides every
``spc`` samples. Per run the loop keeps the sum of the squared Wd-weighted seat
acceleration from sample ``skip`` on (the control step that straddles it is
integrated in two parts with the same voltage, which changes no bit of the
trajectory), the stroke's range (from t = 0), the samples in stop contact and the
applied voltage's sum: TFE and s_tx equal :func:`seat_env.metrics.criteria` of the
recorded run to rounding (tested), without 50 bytes per sample of memory.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
from numba import njit, prange

from .. import metrics
from ..errors import InputError
from ..filters import highpass_pole
from ..params import PlantParams
from ..plant import kernel as K
from ..sensors import NO
from ..simulate import (NE, NST, ST_CONTACT, ST_N, ST_SUM_AW2, ST_U, ST_X_MAX, ST_X_MIN, Setup, control_step,
                        padded_wd_sos, reset_observer, substeps)
from .dispatch import law_reset, law_step
from .spec import LawSpec

#: columns of a run's books
RB_SUM_AW2, RB_N_AW, RB_X_MAX, RB_X_MIN, RB_CONTACT, RB_U_SUM, RB_N = range(7)
NRB = 7


@njit(cache=True)
def _books(stats, books, count_aw):
    if count_aw:
        books[RB_SUM_AW2] += stats[ST_SUM_AW2]
        books[RB_N_AW] += stats[ST_N]
    books[RB_X_MAX] = max(books[RB_X_MAX], stats[ST_X_MAX])
    books[RB_X_MIN] = min(books[RB_X_MIN], stats[ST_X_MIN])
    books[RB_CONTACT] += stats[ST_CONTACT]
    books[RB_U_SUM] += stats[ST_U] * stats[ST_N]
    books[RB_N] += stats[ST_N]


@njit(cache=True)
def law_run(S, E, P, a_base, Ts, n_sub, spc, Lp, Ls, sos, pole, skip, books):
    """One closed-loop run from rest over all of ``a_base``; ``books`` (NRB) gets its sums."""
    N = a_base.shape[0]
    obs = np.empty(NO)
    stats = np.empty(NST)
    reset_observer(S, E, P, a_base[0], obs)
    law_reset(Lp, Ls, obs)
    books[:] = 0.0
    books[RB_X_MAX] = S[K.S_X]
    books[RB_X_MIN] = S[K.S_X]
    k = 0
    while k < N - 1:
        n = min(spc, N - 1 - k)
        u = law_step(Lp, Ls, obs)
        n1 = skip - 1 - k               # samples of this step before the first counted one
        done = 0
        while done < n:
            m = n1 if (done == 0 and 0 < n1 < n) else n - done
            control_step(S, E, P, a_base, k + done, m, u, Ts, n_sub, sos, pole, np.inf, stats, obs, None)
            _books(stats, books, k + done + 1 >= skip)
            done += m
        k += n


@njit(cache=True, parallel=True)
def law_run_batch(S, E, P, A, exc_index, Ts, n_sub, spc, Lp, Ls, sos, pole, skip, books):
    """:func:`law_run` for every row of S, E, P, Lp, Ls, books; run ``b`` is driven
    by excitation ``A[exc_index[b]]``."""
    for b in prange(S.shape[0]):
        law_run(S[b], E[b], P[b], A[exc_index[b]], Ts, n_sub, spc, Lp[b], Ls[b], sos, pole, skip, books[b])


def _stack(laws: Sequence[LawSpec]) -> tuple[np.ndarray, np.ndarray]:
    n_p = max(spec.params.size for spec in laws)
    n_s = max(spec.state_size for spec in laws)
    Lp = np.zeros((len(laws), n_p))
    for b, spec in enumerate(laws):
        Lp[b, :spec.params.size] = spec.params
    return Lp, np.zeros((len(laws), n_s))


def run_laws(truth: PlantParams | Sequence[PlantParams], loads: Sequence[float], excitations: np.ndarray,
             exc_index: Sequence[int], laws: Sequence[LawSpec], setup: Setup) -> dict[str, np.ndarray]:
    """Run ``b``: law ``laws[b]`` on plant ``truth`` (one for all, or one per run) with
    load ``loads[b]`` and excitation row ``exc_index[b]`` of ``excitations``.
    Returns per-run arrays ``tfe``, ``s_tx_mm``, ``contact_s``, ``mean_u``."""
    B = len(laws)
    plist = list(truth) if isinstance(truth, (list, tuple)) else [truth] * B
    try:
        P = np.stack([K.pack(p, m) for p, m in zip(plist, loads)])
    except ValueError as exc:
        raise InputError(str(exc)) from None
    A = np.ascontiguousarray(excitations, dtype=float)
    idx = np.asarray(exc_index, dtype=np.int64)
    Lp, Ls = _stack(laws)
    S = K.new_state(P, setup.Ts)
    E = np.zeros((B, NE))
    books = np.zeros((B, NRB))
    skip = int(round(metrics.SKIP_S * setup.fs))
    if skip >= A.shape[1]:
        raise InputError(f"runs of {A.shape[1] / setup.fs:.2f} s are shorter than the {metrics.SKIP_S} s start-up skip")
    law_run_batch(S, E, P, A, idx, setup.Ts, substeps(setup.fs, setup.internal_hz), setup.samples_per_control,
                  Lp, Ls, padded_wd_sos(setup.fs).reshape(18), highpass_pole(setup.f_hp, setup.Ts), skip, books)
    base_wrms = np.array([metrics.weighted_rms(a, setup.fs) for a in A])
    tfe = np.sqrt(books[:, RB_SUM_AW2] / books[:, RB_N_AW]) / base_wrms[idx]
    return {"tfe": tfe, "s_tx_mm": (books[:, RB_X_MAX] - books[:, RB_X_MIN]) * 1e3,
            "contact_s": books[:, RB_CONTACT] / setup.fs, "mean_u": books[:, RB_U_SUM] / books[:, RB_N]}

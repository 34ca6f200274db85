"""Closed-loop runs of any law (:func:`seat_env.control.law_u`), batched, with the
run's criteria tallied in the loop instead of a recorded trajectory.

The loop is :func:`seat_env.simulate.rollout.rollout`'s -- the same law dispatch,
the same control step (:func:`seat_env.simulate.step.control_step`: the plant, the
sensors and the Wd filter of the env, bit for bit) -- but it keeps per run only
the sum of the squared Wd-weighted seat acceleration from sample ``skip`` on (the
control step that straddles it is integrated in two parts with the same voltage,
which changes no bit of the trajectory), the stroke's range (from t = 0), the
samples in stop contact and the applied voltage's sum. TFE and s_tx equal
:func:`seat_env.metrics.criteria` of the recorded run to rounding (tested), without
the record's bytes per sample: what a front of thousands of 120 s runs needs.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
from numba import njit, prange

from .. import metrics
from ..control import law_u
from ..errors import InputError
from ..filters import highpass_pole
from ..layout import Layout
from ..params import PlantParams
from ..plant import kernel as K
from ..rewards import STEP_STATS
from .rollout import Setup, law_rows, loop_start, pack_plant
from .step import LOOP_STATE, RECORD, control_step, padded_wd_sos, substeps

#: A run's tally.
TALLY = Layout(
    "run tally",
    ("sum_aw2", "sum of the squared Wd-weighted seat acceleration from the skip on, (m/s^2)^2"),
    ("n_aw", "samples in sum_aw2"),
    ("x_max", "largest relative displacement, m"),
    ("x_min", "smallest relative displacement, m"),
    ("contact", "samples in stop contact"),
    ("u_sum", "sum over samples of the applied voltage, V"),
    ("samples", "samples integrated"),
)


@njit(cache=True)
def _add_step(stats, tally, count_aw):
    if count_aw:
        tally[TALLY.sum_aw2] += stats[STEP_STATS.sum_aw2]
        tally[TALLY.n_aw] += stats[STEP_STATS.samples]
    tally[TALLY.x_max] = max(tally[TALLY.x_max], stats[STEP_STATS.x_max])
    tally[TALLY.x_min] = min(tally[TALLY.x_min], stats[STEP_STATS.x_min])
    tally[TALLY.contact] += stats[STEP_STATS.stop_contact_samples]
    tally[TALLY.u_sum] += stats[STEP_STATS.u_applied] * stats[STEP_STATS.samples]
    tally[TALLY.samples] += stats[STEP_STATS.samples]


@njit(cache=True)
def rollout_tally(S, E, P, a_base, Ts, n_sub, spc, L, sos, pole, skip, tally):
    """One closed-loop run from rest over all of ``a_base`` under law ``L``;
    ``tally`` (:data:`TALLY`) gets its sums. ``E`` carries the law's state in its
    tail, as for :func:`seat_env.simulate.rollout.rollout`."""
    N = a_base.shape[0]
    obs, stats, law_state = loop_start(S, E, P, a_base[0], L)
    tally[:] = 0.0
    tally[TALLY.x_max] = S[K.STATE.x]
    tally[TALLY.x_min] = S[K.STATE.x]
    no_record = np.empty((0, RECORD.size))
    k = 0
    while k < N - 1:
        n = min(spc, N - 1 - k)
        u = law_u(L, obs, law_state)
        n1 = skip - 1 - k               # samples of this step before the first counted one
        done = 0
        while done < n:
            m = n1 if (done == 0 and 0 < n1 < n) else n - done
            control_step(S, E, P, a_base, k + done, m, u, Ts, n_sub, sos, pole, np.inf, stats, obs, no_record)
            _add_step(stats, tally, k + done + 1 >= skip)
            done += m
        k += n


@njit(cache=True, parallel=True)
def rollout_tally_batch(S, E, P, A, exc_index, Ts, n_sub, spc, L, sos, pole, skip, tally):
    """:func:`rollout_tally` for every row of S, E, P, L, tally; run ``b`` is driven
    by excitation ``A[exc_index[b]]``."""
    for b in prange(S.shape[0]):
        rollout_tally(S[b], E[b], P[b], A[exc_index[b]], Ts, n_sub, spc, L[b], sos, pole, skip, tally[b])


def tally_criteria(truth: PlantParams | Sequence[PlantParams], loads: Sequence[float], excitations: np.ndarray,
                   exc_index: Sequence[int], laws: Sequence, setup: Setup) -> dict[str, np.ndarray]:
    """Run ``b``: law ``laws[b]`` on plant ``truth`` (one for all, or one per run) with
    load ``loads[b]`` and excitation row ``exc_index[b]`` of ``excitations``.
    Returns per-run arrays ``tfe``, ``s_tx_mm``, ``contact_s``, ``mean_u``."""
    B = len(laws)
    plist = list(truth) if isinstance(truth, (list, tuple)) else [truth] * B
    P = np.stack([pack_plant(p, m) for p, m in zip(plist, loads)])
    A = np.ascontiguousarray(excitations, dtype=float)
    idx = np.asarray(exc_index, dtype=np.int64)
    L, n_state = law_rows(laws, plist)
    S = K.new_state(P, setup.Ts)
    E = np.zeros((B, LOOP_STATE.size + n_state))
    tally = np.zeros((B, TALLY.size))
    skip = int(round(metrics.SKIP_S * setup.fs))
    if skip >= A.shape[1]:
        raise InputError(f"runs of {A.shape[1] / setup.fs:.2f} s are shorter than the {metrics.SKIP_S} s start-up skip")
    rollout_tally_batch(S, E, P, A, idx, setup.Ts, substeps(setup.fs, setup.internal_hz), setup.samples_per_control,
                        L, padded_wd_sos(setup.fs).reshape(18), highpass_pole(setup.f_hp, setup.Ts), skip, tally)
    base_wrms = np.array([metrics.weighted_rms(a, setup.fs) for a in A])
    tfe = np.sqrt(tally[:, TALLY.sum_aw2] / tally[:, TALLY.n_aw]) / base_wrms[idx]
    return {"tfe": tfe, "s_tx_mm": (tally[:, TALLY.x_max] - tally[:, TALLY.x_min]) * 1e3,
            "contact_s": tally[:, TALLY.contact] / setup.fs, "mean_u": tally[:, TALLY.u_sum] / tally[:, TALLY.samples]}

"""Whole closed-loop runs of the model: a jitted law decides every control step
(:mod:`seat_env.control`), the control step integrates
(:func:`seat_env.simulate.step.control_step`); a run comes out as a measured run
of the data contract or as the paper's criteria."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np
from numba import njit, prange

from .. import metrics
from ..control import law_start, law_state_size, law_u, law_vector
from ..errors import InputError
from ..excitation import Excitation
from ..filters import highpass_pole
from ..params import PlantParams
from ..plant import kernel as K
from ..plant.kernel import load_y, start
from ..rewards import STEP_STATS
from ..runs import MeasuredRun
from ..sensors import F_HP_DEFAULT, OBS
from .step import INTERNAL_HZ, LOOP_STATE, RECORD, control_step, padded_wd_sos, reset_observer, substeps

_HOT = dict(cache=True)  # strict IEEE, as the kernel (see plant/kernel.py)


@njit(cache=True, inline="always")
def loop_start(S, E, P, a_base0, L):
    """The closed loop at rest at its first sample (base acceleration ``a_base0``):
    the sensors' observation, a scratch for the step statistics and the view of
    ``E``'s tail that holds law ``L``'s state, started from that observation.
    Returns ``(obs, stats, law_state)``."""
    obs = np.empty(OBS.size)
    stats = np.empty(STEP_STATS.size)
    reset_observer(S, E, P, a_base0, obs)
    law_state = E[LOOP_STATE.law_state:]
    law_start(L, obs, law_state)
    return obs, stats, law_state


@njit(**_HOT)
def rollout(S, E, P, a_base, Ts, n_sub, spc, L, sos, pole, rec):
    """Closed loop over all of ``a_base`` with the jitted law ``L`` deciding every
    ``spc`` samples; ``rec`` (N x RECORD.size) receives the whole trajectory. ``E``
    (:data:`~seat_env.simulate.step.LOOP_STATE`) carries the law's state in its
    tail (zeroed at the start)."""
    N = a_base.shape[0]
    obs, stats, law_state = loop_start(S, E, P, a_base[0], L)
    k1, a_seat, f_mr = start(S, K.p_tuple(P), a_base[0], 0.0)
    K.record_sample(S, load_y(S), a_seat, f_mr, rec, 0)
    u = 0.0
    sections = sos.reshape(18)
    for k in range(0, N - 1, spc):  # k: never a literal 0 (one compiled control step)
        n = min(spc, N - 1 - k)
        u = law_u(L, obs, law_state)
        control_step(S, E, P, a_base, k, n, u, Ts, n_sub, sections, pole, np.inf, stats, obs, rec)
    rec[N - 1, RECORD.u] = u


@njit(cache=True, parallel=True)
def rollout_batch(S, E, P, a_base, Ts, n_sub, spc, L, sos, pole, rec):
    """:func:`rollout` over a batch (rows of S, E, P, a_base, L, rec) in parallel."""
    for b in prange(S.shape[0]):
        rollout(S[b], E[b], P[b], a_base[b], Ts, n_sub, spc, L[b], sos, pole, rec[b])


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
        """The law's parameter vector (:data:`seat_env.control.LAW`)."""
        lo, hi = self.limits(params)
        g = params.g_sky if self.g_sky is None else self.g_sky
        return law_vector(self.kind, u=self.u, g_sky=g, u_min=lo, u_max=hi, x_guard=self.x_guard,
                          guard_on_skyhook=self.guard_on_skyhook)

    def law_state_size(self) -> int:
        """Slots of the state the law carries (:func:`seat_env.control.law_state_size`)."""
        return law_state_size(self.kind)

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


def pack_plant(params: PlantParams, load_kg: float) -> np.ndarray:
    """:func:`seat_env.plant.kernel.pack`, refusing a bad load in one line."""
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
    rec = rollout_many(params, [load_kg], [excitation.a_base], [controller], setup)[0]
    meta: dict[str, Any] = {"load_kg": float(load_kg), "controller": controller.meta(params),
                            "excitation": {"kind": "white-noise" if excitation.q_base is not None
                                           else "recorded", "rms_ms2": round(excitation.rms, 6)},
                            "notes": notes or "simulated by seat-env"}
    return run_from_record(name, excitation.a_base, rec, rec[:, RECORD.u], setup.fs, meta)


def law_rows(laws: Sequence, plants: Sequence[PlantParams]) -> tuple[np.ndarray, int]:
    """The laws' parameter vectors stacked (rows padded with zeros to the longest)
    and the most state slots any of them carries. A law is anything with
    ``law(params)`` and ``law_state_size()`` (:class:`~seat_env.simulate.Controller`,
    :class:`seat_env.laws.spec.LawSpec`)."""
    rows = [np.asarray(c.law(p), dtype=float) for c, p in zip(laws, plants)]
    L = np.zeros((len(rows), max(r.size for r in rows)))
    for b, r in enumerate(rows):
        L[b, :r.size] = r
    return L, max(c.law_state_size() for c in laws)


def rollout_many(params: PlantParams | Sequence[PlantParams], loads: Sequence[float],
                 a_bases: Sequence[np.ndarray], controllers: Sequence, setup: Setup) -> np.ndarray:
    """Batch of closed-loop rollouts (equal lengths); returns (B, N, RECORD.size).
    ``controllers``: any laws of :func:`law_rows`."""
    B = len(loads)
    plist = list(params) if isinstance(params, (list, tuple)) else [params] * B
    P = np.stack([pack_plant(p, m) for p, m in zip(plist, loads)])
    L, n_state = law_rows(controllers, plist)
    A = np.ascontiguousarray(np.stack(a_bases), dtype=float)
    S = K.new_state(P, setup.Ts)
    E = np.zeros((B, LOOP_STATE.size + n_state))
    rec = np.zeros((B, A.shape[1], RECORD.size))
    sos = padded_wd_sos(setup.fs)
    rollout_batch(S, E, P, A, setup.Ts, substeps(setup.fs, setup.internal_hz), setup.samples_per_control,
                  L, sos, highpass_pole(setup.f_hp, setup.Ts), rec)
    return rec


def rollout_criteria(params, loads, a_bases, controllers, setup: Setup) -> list[metrics.Criteria]:
    """TFE and s_tx of a batch of closed-loop runs (used by benchmarks and calibration)."""
    rec = rollout_many(params, loads, a_bases, controllers, setup)
    return [metrics.criteria(a, r[:, RECORD.a_seat], r[:, RECORD.x_rel], setup.fs) for a, r in zip(a_bases, rec)]


def run_from_record(name: str, a_base: np.ndarray, rec: np.ndarray, u: np.ndarray, fs: float,
                    meta: dict, t: np.ndarray | None = None) -> MeasuredRun:
    """A measured run whose columns are views of ``rec`` (N x >= TRAJECTORY.size; no copies)."""
    t = np.arange(a_base.size) / fs if t is None else t
    T = K.TRAJECTORY
    return MeasuredRun(name=name, t=t, a_base=np.array(a_base, dtype=float), a_seat=rec[:, T.a_seat],
                       x_rel=rec[:, T.x_rel], u=np.array(u, dtype=float), meta=meta,
                       extra={"i": rec[:, T.i], "f_damper": rec[:, T.f_damper], "v_rel": rec[:, T.v_rel],
                              "v_abs": rec[:, T.v_abs]})

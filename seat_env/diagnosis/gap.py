"""The gap between a model and measured runs, in one-third-octave bands.

Spec ``diagnosis.md``, "Gap measure": for each run, the transmissibility
``T(f) = |S_base,seat / S_base,base|`` (Welch, H1: Hann segments of
:data:`SEG_S` s, 50 % overlap, each segment's mean removed, the first
:data:`~seat_env.metrics.SKIP_S` s dropped) of the measurement and of the model
*with the same segments*; ``|20 log10(T_model / T_meas)|`` averaged over the
frequency bins of each one-third-octave band with centre 0.5-10 Hz; RMS over
bands; mean over runs.

Two details the spec leaves open, fixed here:

* a bin counts only where the stand excites: its base auto-spectrum is at
  least :data:`EXCITED_FRACTION` of the median base auto-spectrum over
  0.5-10 Hz (the 0.5 and 10 Hz bands reach past the excitation band, where
  T is the ratio of two noise floors);
* a band holding no such bin (a run too short for its resolution) is left
  out of the RMS.

The spectra are computed here rather than through
:func:`seat_env.metrics.transmissibility` so that the base's segment
spectra are taken once per run and the fit only transforms the model's seat
acceleration; ``tests/test_diagnosis.py`` checks both agree.

The *noise floor* (:func:`band_floor`) is the gap that a model exact but for
the measurement's noise would still show: the per-bin spread of the paired
difference ``dB(T_model) - dB(T_meas)`` under a delete-one-segment jackknife,
turned into an expected absolute error ``sigma * sqrt(2/pi)`` and aggregated
exactly like the gap.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from .. import metrics
from . import criteria
from ..params import PlantParams
from ..plant import kernel as K
from ..runs import MeasuredRun
from ..kinematics import segment_fft, segment_plan
from ..sensor_chain import IDEAL, SensorChain
from ..simulate import substeps

#: Welch segment length, s (0.1 Hz resolution: the 0.5 Hz band holds a bin).
SEG_S = 10.0
#: Start-up dropped before any spectrum, s (as for TFE).
SKIP_S = metrics.SKIP_S
#: A bin is "excited" where the base auto-spectrum is at least this share of its in-band median.
EXCITED_FRACTION = 0.01
#: Exact one-third-octave centres 10^(n/10), 0.5-10 Hz, and their nominal names (IEC 61260).
CENTRES = metrics.third_octave_centres(0.5, 10.0)
NOMINAL = (0.5, 0.63, 0.8, 1.0, 1.25, 1.6, 2.0, 2.5, 3.15, 4.0, 5.0, 6.3, 8.0, 10.0)
EDGES = np.column_stack([CENTRES * 10 ** (-1 / 20), CENTRES * 10 ** (1 / 20)])
NB = CENTRES.size
DB = 20.0 / math.log(10.0)
_EPS = 1e-300


def nominal_centre(j: int) -> float:
    return float(NOMINAL[j])


@dataclass
class RunData:
    """A measured run prepared for comparisons: its inputs, its measured
    signals and the base's segment spectra (picklable, for worker processes)."""

    name: str
    fs: float
    load_kg: float
    controller: str
    a_base: np.ndarray
    u: np.ndarray
    a_seat: np.ndarray
    x_rel: np.ndarray
    seg_s: float
    nperseg: int
    starts: np.ndarray          # segment start indices into the full signals
    window: np.ndarray
    f: np.ndarray               # bins kept (up to the top band edge)
    Xb: np.ndarray              # (K, nf) base segment spectra
    Sbb: np.ndarray             # (nf,) base auto-spectrum (unscaled mean |X|^2)
    band_bins: list             # per band: indices into f of the excited bins
    excited: np.ndarray         # (nf,) bins where the stand excites
    Ym: np.ndarray              # (K, nf) measured seat segment spectra
    Tm: np.ndarray              # (nf,) measured transmissibility
    Xm: np.ndarray              # (K, nf) measured stroke segment spectra
    crit: criteria.CritPlan | None = None   # blocks and measured sums of TFE and s_tx
    meta: dict = field(default_factory=dict)
    #: the stand's measurement chain the model is compared through (:func:`with_chain`)
    chain: SensorChain = IDEAL
    #: the model's base input: the true base behind the recorded one (None: as recorded)
    base_true: np.ndarray | None = None

    @property
    def base_input(self) -> np.ndarray:
        return self.a_base if self.base_true is None else self.base_true

    @property
    def n(self) -> int:
        return self.a_base.size

    @property
    def duration_s(self) -> float:
        return self.n / self.fs

    @property
    def rms_base(self) -> float:
        return float(np.sqrt(np.mean(self.a_base ** 2)))

    # -- spectra ------------------------------------------------------------
    def seat_fft(self, a_seat: np.ndarray) -> np.ndarray:
        return segment_fft(a_seat, self.starts, self.nperseg, self.window, self.f.size)

    def stroke_fft(self, x_rel: np.ndarray) -> np.ndarray:
        return segment_fft(x_rel, self.starts, self.nperseg, self.window, self.f.size)

    def transmissibility(self, Y: np.ndarray) -> np.ndarray:
        Sxy = np.mean(np.conj(self.Xb) * Y, axis=0)
        return np.abs(Sxy) / np.maximum(self.Sbb, _EPS)

    def db_error(self, a_seat_model: np.ndarray) -> np.ndarray:
        """Per-bin ``20 log10(T_model / T_meas)`` (all kept bins)."""
        Tmod = self.transmissibility(self.seat_fft(a_seat_model))
        return DB * (np.log(np.maximum(Tmod, _EPS)) - np.log(np.maximum(self.Tm, _EPS)))


def prepare(run: MeasuredRun, seg_s: float = SEG_S) -> RunData:
    """A measured run with its base and seat segment spectra taken."""
    return prepare_arrays(run.name, run.fs, run.load_kg, str(run.controller["type"]), run.a_base, run.u,
                          run.a_seat, run.x_rel, seg_s, SKIP_S, dict(run.meta))


def prepare_arrays(name: str, fs: float, load_kg: float, controller: str, a_base, u, a_seat, x_rel,
                   seg_s: float = SEG_S, skip_s: float = SKIP_S, meta: dict | None = None) -> RunData:
    from scipy.signal import get_window

    a_base = np.ascontiguousarray(a_base, dtype=float)
    n = a_base.size
    nper, starts = segment_plan(n, fs, seg_s, skip_s)
    window = get_window("hann", nper)
    df = fs / nper
    nf = min(int(math.floor(EDGES[-1, 1] / df)) + 2, nper // 2 + 1)
    f = np.arange(nf) * df
    Xb = segment_fft(a_base, starts, nper, window, nf)
    Sbb = np.mean(np.abs(Xb) ** 2, axis=0)
    inband = (f >= 0.5) & (f <= 10.0)
    ref = float(np.median(Sbb[inband])) if inband.any() else float(np.max(Sbb))
    excited = Sbb >= EXCITED_FRACTION * ref
    band_bins = [np.nonzero((f >= lo) & (f < hi) & excited)[0] for lo, hi in EDGES]
    Ym = segment_fft(a_seat, starts, nper, window, nf)
    rd = RunData(name=name, fs=float(fs), load_kg=float(load_kg), controller=controller, a_base=a_base,
                 u=np.ascontiguousarray(u, dtype=float), a_seat=np.asarray(a_seat, dtype=float),
                 x_rel=np.asarray(x_rel, dtype=float), seg_s=nper / fs, nperseg=nper, starts=starts,
                 window=window, f=f, Xb=Xb, Sbb=Sbb, band_bins=band_bins, excited=excited, Ym=Ym,
                 Tm=np.zeros(nf), Xm=segment_fft(x_rel, starts, nper, window, nf),
                 crit=criteria.plan(a_base, a_seat, x_rel, fs),
                 meta=dict(meta or {}))
    rd.Tm = rd.transmissibility(Ym)
    return rd


def with_chain(rd: RunData, chain: SensorChain) -> RunData:
    """``rd`` compared through ``chain``: the model is driven by the true base behind the
    recorded one and its outputs pass through the seat and stroke channels' chains before
    they meet the recorded signals (a shallow copy; the recorded spectra are shared)."""
    from dataclasses import replace

    base = None if chain.a_base.is_ideal else np.ascontiguousarray(chain.base_input(rd.a_base, rd.fs))
    return replace(rd, chain=chain, base_true=base)


def recorded(rd: RunData, rec: np.ndarray) -> np.ndarray:
    """A model trajectory as the stand's chain records it (the a_seat and x columns)."""
    if rd.chain.a_seat.is_ideal and rd.chain.x_rel.is_ideal:
        return rec
    out = np.array(rec, copy=True)
    out[:, K.TRAJECTORY.a_seat], out[:, K.TRAJECTORY.x_rel] = rd.chain.record_outputs(rec[:, K.TRAJECTORY.a_seat], rec[:, K.TRAJECTORY.x_rel], rd.fs)
    return out


# ------------------------------------------------------------------ band statistics

def band_abs(rd: RunData, db: np.ndarray) -> np.ndarray:
    """Mean |dB| over each band's bins (NaN for an empty band)."""
    out = np.full(NB, np.nan)
    for j, b in enumerate(rd.band_bins):
        if b.size:
            out[j] = float(np.mean(np.abs(db[b])))
    return out


def band_signed(rd: RunData, db: np.ndarray) -> np.ndarray:
    out = np.full(NB, np.nan)
    for j, b in enumerate(rd.band_bins):
        if b.size:
            out[j] = float(np.mean(db[b]))
    return out


def rms_bands(b: np.ndarray) -> float:
    b = np.asarray(b, dtype=float)
    ok = np.isfinite(b)
    return float(np.sqrt(np.mean(b[ok] ** 2))) if ok.any() else float("nan")


def run_gap(rd: RunData, a_seat_model: np.ndarray) -> float:
    return rms_bands(band_abs(rd, rd.db_error(a_seat_model)))


def residuals(rd: RunData, db: np.ndarray) -> np.ndarray:
    """Per-bin dB errors weighted so that every band of the run weighs the same
    (sum of squares = sum over bands of the band's mean squared dB error,
    divided by the number of bands): the least-squares vector of one run."""
    parts = []
    nbands = sum(1 for b in rd.band_bins if b.size)
    for b in rd.band_bins:
        if b.size:
            parts.append(db[b] / math.sqrt(b.size * max(nbands, 1)))
    return np.concatenate(parts) if parts else np.zeros(0)


# ------------------------------------------------------------------ the model's side

#: Replay one plant at a time with the serial kernel (set in fit worker processes,
#: which then never start numba's thread pool).
SERIAL = False


def replay_records(plist: Sequence[PlantParams], rds: Sequence[RunData]) -> list[np.ndarray]:
    """Model trajectories (N x kernel.TRAJECTORY.size) of the runs ``rds`` for plants ``plist``."""
    if SERIAL or len(rds) == 1:
        out = []
        for params, rd in zip(plist, rds):
            P = K.pack(params, rd.load_kg)
            S = K.new_state(P, 1.0 / rd.fs)
            rec = np.empty((rd.n, K.TRAJECTORY.size))
            K.integrate(S, P, rd.base_input, rd.u, 1.0 / rd.fs, substeps(rd.fs), rec)
            out.append(recorded(rd, rec))
        return out
    out: list = [None] * len(rds)
    groups: dict[float, list[int]] = {}
    for i, rd in enumerate(rds):
        groups.setdefault(round(rd.fs, 6), []).append(i)
    for fs, idx in groups.items():
        n = max(rds[i].n for i in idx)
        P = np.stack([K.pack(plist[i], rds[i].load_kg) for i in idx])
        A = np.zeros((len(idx), n))
        U = np.zeros((len(idx), n))
        for r, i in enumerate(idx):
            A[r, :rds[i].n] = rds[i].base_input
            U[r, :rds[i].n] = rds[i].u
            if rds[i].n < n:                       # past the run's end: hold the last command
                U[r, rds[i].n:] = rds[i].u[-1]
        Ts = 1.0 / rds[idx[0]].fs
        S = K.new_state(P, Ts)
        rec = np.empty((len(idx), n, K.TRAJECTORY.size))
        K.integrate_batch(S, P, A, U, Ts, substeps(rds[idx[0]].fs), rec)
        for r, i in enumerate(idx):
            out[i] = recorded(rds[i], rec[r, :rds[i].n])
    return out


# ------------------------------------------------------------------ noise floor

def jackknife_sd(rd: RunData, Y_model: np.ndarray) -> np.ndarray:
    """Per-bin delete-one-segment jackknife standard error of the paired
    difference ``dB(T_model) - dB(T_meas)`` (what the finite record and the
    measurement's noise leave uncertain in the per-bin error)."""
    Kseg = rd.Xb.shape[0]
    if Kseg < 3:
        return np.full(rd.f.size, np.nan)
    cxm = np.conj(rd.Xb) * rd.Ym
    cxy = np.conj(rd.Xb) * Y_model
    pxx = np.abs(rd.Xb) ** 2
    sm, sy, sx = cxm.sum(0), cxy.sum(0), pxx.sum(0)
    loo = []
    for k in range(Kseg):
        tx = np.maximum(sx - pxx[k], _EPS)
        tm = np.abs(sm - cxm[k]) / tx
        ty = np.abs(sy - cxy[k]) / tx
        loo.append(DB * (np.log(np.maximum(ty, _EPS)) - np.log(np.maximum(tm, _EPS))))
    loo = np.array(loo)
    var = (Kseg - 1) / Kseg * np.sum((loo - loo.mean(0)) ** 2, axis=0)
    return np.sqrt(var)


def band_floor(rd: RunData, Y_model: np.ndarray) -> np.ndarray:
    """Expected mean |dB| per band of a model exact but for noise."""
    sd = jackknife_sd(rd, Y_model) * math.sqrt(2.0 / math.pi)
    out = np.full(NB, np.nan)
    for j, b in enumerate(rd.band_bins):
        if b.size:
            out[j] = float(np.mean(sd[b]))
    return out


@dataclass
class Comparison:
    """A model against a set of runs: per-run band gaps, floors, criteria, phase."""

    names: list
    band_abs: np.ndarray        # (runs, bands) mean |dB|
    band_signed: np.ndarray     # (runs, bands)
    band_floor: np.ndarray      # (runs, bands) noise floor
    run_gap: np.ndarray         # (runs,)
    run_floor: np.ndarray       # (runs,)
    criteria: list              # per run: {"tfe":, "s_tx_mm":} (diagnosis criteria, :mod:`.criteria`)
    T_model: list               # per run: transmissibility on rd.f
    crit_err: np.ndarray        # (runs, 2) dB errors of TFE and s_tx
    crit_floor: np.ndarray      # (runs, 2) their noise floor
    #: (runs, bands) phase evidence (:mod:`.phase`): T's phase error and x_rel/a_base's error
    #: in dB-equivalents with their floors, and T's mean signed phase error in degrees
    phase_abs: np.ndarray | None = None
    phase_floor: np.ndarray | None = None
    phase_deg: np.ndarray | None = None
    xb_abs: np.ndarray | None = None
    xb_floor: np.ndarray | None = None

    @property
    def gap(self) -> float:
        return float(np.mean(self.run_gap)) if self.run_gap.size else float("nan")

    @property
    def crit_gap(self) -> float:
        """Mean over runs of the RMS of the two criteria's dB errors."""
        if not self.crit_err.size:
            return float("nan")
        return float(np.mean(np.sqrt(np.mean(self.crit_err ** 2, axis=1))))

    @property
    def floor(self) -> float:
        return float(np.nanmean(self.run_floor)) if self.run_floor.size else float("nan")

    @property
    def phase_gap(self) -> float:
        """Mean over runs of the RMS over bands of T's phase error, dB-equivalent."""
        return _mean_rms(self.phase_abs)

    @property
    def phase_floor_db(self) -> float:
        return _mean_rms(self.phase_floor)

    @property
    def xb_gap(self) -> float:
        return _mean_rms(self.xb_abs)

    @property
    def xb_floor_db(self) -> float:
        return _mean_rms(self.xb_floor)


def _mean_rms(a: np.ndarray | None) -> float:
    if a is None or not np.size(a):
        return float("nan")
    return float(np.nanmean([rms_bands(row) for row in a]))


def compare(rds: Sequence[RunData], recs: Sequence[np.ndarray], with_criteria: bool = True) -> Comparison:
    """Gap, floor, criteria and phase of the model trajectories ``recs`` (kernel.TRAJECTORY columns)."""
    from . import phase

    ba, bs, bf, rg, rf, cr, tm, ce, cf = [], [], [], [], [], [], [], [], []
    ph = {k: [] for k in ("t_abs", "t_floor", "t_deg", "x_abs", "x_floor")}
    for rd, rec in zip(rds, recs):
        a = rec[:, K.TRAJECTORY.a_seat]
        Y = rd.seat_fft(a)
        T = rd.transmissibility(Y)
        db = DB * (np.log(np.maximum(T, _EPS)) - np.log(np.maximum(rd.Tm, _EPS)))
        b_abs = band_abs(rd, db)
        ba.append(b_abs)
        bs.append(band_signed(rd, db))
        fl = band_floor(rd, Y)
        bf.append(fl)
        rg.append(rms_bands(b_abs))
        rf.append(rms_bands(fl))
        tm.append(T)
        pr = phase.run_phase(rd, Y, rd.stroke_fft(rec[:, K.TRAJECTORY.x_rel]))
        for k in ph:
            ph[k].append(pr[k])
        mc = criteria.model(rd.crit, a, rec[:, K.TRAJECTORY.x_rel], with_floor=with_criteria)
        cr.append({"tfe": float(mc.values[0]), "s_tx_mm": float(mc.values[1])})
        ce.append(mc.err_db)
        cf.append(mc.floor_db)
    n = len(rds)

    def arr(v):
        return np.array(v).reshape(n, NB)
    return Comparison([rd.name for rd in rds], arr(ba), arr(bs), arr(bf), np.array(rg), np.array(rf), cr, tm,
                      np.array(ce).reshape(n, 2), np.array(cf).reshape(n, 2), arr(ph["t_abs"]), arr(ph["t_floor"]),
                      arr(ph["t_deg"]), arr(ph["x_abs"]), arr(ph["x_floor"]))


def measured_criteria(rd: RunData) -> dict:
    """The measurement's TFE and s_tx (mm) as the diagnosis compares them (:mod:`.criteria`)."""
    m = criteria.measured(rd.crit)
    return {"tfe": float(m[0]), "s_tx_mm": float(m[1])}

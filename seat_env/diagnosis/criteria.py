"""The paper's criteria, TFE and s_tx, of a model against a measured run, as the
diagnosis compares them (beside the band gap of :mod:`.gap`).

Both are taken after the start-up :data:`~seat_env.metrics.SKIP_S` over
non-overlapping blocks of :data:`BLOCK_S` s (at least three, shorter in a
short run), so that the whole-run value and
its delete-one-block jackknife come from the same per-block sums:

* TFE (spec ``plant-model.md``): ``sqrt(sum a_w,seat^2 / sum a_w,base^2)``,
  ISO 2631-1 Wd-weighted;
* s_tx: ``max(x) - min(x)`` of the relative displacement low-passed at
  :data:`LP_HZ` (zero-phase, 4th-order Butterworth) on both sides: a
  displacement transducer's noise would otherwise inflate a peak-to-peak
  value by several per cent (twice the noise's peak excursion), and the
  motion under a 0.5-10 Hz excitation has nothing above 20 Hz worth a
  stroke.

Error of a criterion: ``20 log10(model / measured)`` dB. Noise floor of a
criterion: the delete-one-block jackknife SD of that paired error, as an
expected absolute error (``sd sqrt(2/pi)``), the smallest over the models
tried (as for the bands: a wrong model's error varies from block to block,
the right one's only by the noise), combined in quadrature with the *bias*
the sensors' noise gives each measured criterion (:func:`noise_bias_db`),
which no jackknife sees because every block shares it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from collections.abc import Sequence
from functools import lru_cache

import numpy as np

from .. import metrics

BLOCK_S = 10.0
LP_HZ = 20.0
DB = 20.0 / math.log(10.0)


@dataclass
class CritPlan:
    """A run's blocks and its measured per-block sums."""

    fs: float
    n0: int
    edges: np.ndarray            # block boundaries (sample indices from n0), len K+1
    wb2: np.ndarray              # (K,) sum of squared weighted base acceleration
    ws2: np.ndarray              # (K,) measured weighted seat
    xmax: np.ndarray             # (K,) measured low-passed x
    xmin: np.ndarray
    bias_db: np.ndarray          # (2,) sensor-noise bias floor of [TFE, s_tx], dB

    @property
    def k(self) -> int:
        return self.wb2.size


@lru_cache(maxsize=16)
def _lowpass_sos(fs: float) -> np.ndarray:
    """The stroke's low-pass at rate ``fs`` (4th-order Butterworth at :data:`LP_HZ`, at most
    0.4 fs) as second-order sections: designed once per rate, as every model evaluation
    filters through it."""
    from scipy.signal import butter

    return butter(4, min(LP_HZ, 0.4 * fs), fs=fs, output="sos")


def _lowpass(x: np.ndarray, fs: float) -> np.ndarray:
    """``x`` low-passed forward and backward (``scipy.signal.sosfiltfilt``)."""
    from scipy.signal import sosfiltfilt

    return sosfiltfilt(_lowpass_sos(float(fs)), np.asarray(x, dtype=float))


def _blocks(v: np.ndarray, edges: np.ndarray, how) -> np.ndarray:
    return np.array([how(v[a:b]) for a, b in zip(edges[:-1], edges[1:])])


def plan(a_base: np.ndarray, a_seat: np.ndarray, x_rel: np.ndarray, fs: float) -> CritPlan:
    n0 = int(round(metrics.SKIP_S * fs))
    n = a_base.size - n0
    k = max(3, int(n // round(BLOCK_S * fs)))
    edges = np.linspace(0, n, k + 1).round().astype(int)
    wb = metrics.wd_filter(a_base, fs)[n0:]
    ws = metrics.wd_filter(a_seat, fs)[n0:]
    xl = _lowpass(x_rel, fs)[n0:]
    p = CritPlan(float(fs), n0, edges, _blocks(wb ** 2, edges, np.sum), _blocks(ws ** 2, edges, np.sum),
                 _blocks(xl, edges, np.max), _blocks(xl, edges, np.min), np.zeros(2))
    p.bias_db = noise_bias_db(p, a_seat, x_rel)
    return p


#: Band where a measured channel is taken to hold only sensor noise (the plant's response to a
#: 0.5-10 Hz excitation is orders of magnitude below it there), Hz, and as a share of fs.
NOISE_BAND_HZ, NOISE_BAND_TOP = 50.0, 0.45


def _noise_psd(v: np.ndarray, fs: float) -> float:
    """One-sided PSD level of the sensor noise on a channel (median over the noise band),
    or 0 where the run's rate leaves no such band."""
    from scipy.signal import welch

    top = NOISE_BAND_TOP * fs
    if top <= NOISE_BAND_HZ * 1.2:
        return 0.0
    f, S = welch(np.asarray(v, dtype=float), fs=fs, nperseg=min(v.size, int(fs)))
    sel = (f >= NOISE_BAND_HZ) & (f <= top)
    return float(np.median(S[sel])) if sel.any() else 0.0


def noise_bias_db(p: CritPlan, a_seat: np.ndarray, x_rel: np.ndarray) -> np.ndarray:
    """Twice the bias (dB) the sensors' noise gives the measured criteria, from the
    noise level of each channel (:func:`_noise_psd`): TFE rises by half the
    Wd-weighted noise power over the weighted seat power; the low-passed stroke by
    about two noise SDs (one at each extreme)."""
    S_a, S_x = _noise_psd(a_seat, p.fs), _noise_psd(x_rel, p.fs)
    f = np.linspace(0.0, 0.5 * p.fs, 4001)[1:]
    w2 = float(np.trapezoid(metrics.wd_gain(f) ** 2, f))
    n = max(int(p.edges[-1]), 1)
    seat_w2 = float(np.sum(p.ws2)) / n
    tfe_rel = 0.5 * S_a * w2 / max(seat_w2, 1e-300)
    stx = measured(p)[1] * 1e-3
    stx_rel = 2.0 * math.sqrt(S_x * min(LP_HZ, 0.4 * p.fs)) / max(stx, 1e-12)
    return 2.0 * DB * np.log1p(np.array([tfe_rel, stx_rel]))


def _values(p: CritPlan, ws2: np.ndarray, xmax: np.ndarray, xmin: np.ndarray, keep) -> np.ndarray:
    tfe = math.sqrt(float(np.sum(ws2[keep])) / max(float(np.sum(p.wb2[keep])), 1e-300))
    stx = 1e3 * (float(np.max(xmax[keep])) - float(np.min(xmin[keep])))
    return np.array([tfe, stx])


def measured(p: CritPlan) -> np.ndarray:
    """[TFE, s_tx mm] of the measurement."""
    return _values(p, p.ws2, p.xmax, p.xmin, slice(None))


@dataclass
class ModelCriteria:
    values: np.ndarray           # [TFE, s_tx mm]
    err_db: np.ndarray           # [TFE, s_tx] dB against the measurement
    floor_db: np.ndarray         # jackknife floor per criterion (NaN with < 3 blocks)


def model(p: CritPlan, a_seat: np.ndarray, x_rel: np.ndarray, with_floor: bool = True) -> ModelCriteria:
    """The model's criteria on the run's blocks, its dB errors and their jackknife floor."""
    if not (np.all(np.isfinite(a_seat)) and np.all(np.isfinite(x_rel))):
        nan = np.full(2, np.nan)
        return ModelCriteria(nan, np.full(2, np.nan), nan)
    ws2, xmax, xmin = model_blocks(p, a_seat, x_rel)
    vals = _values(p, ws2, xmax, xmin, slice(None))
    err = _err_db(vals, measured(p))
    floor = np.full(2, np.nan)
    if with_floor and p.k >= 3:
        loo = []
        for j in range(p.k):
            keep = np.arange(p.k) != j
            m = _values(p, p.ws2, p.xmax, p.xmin, keep)
            v = _values(p, ws2, xmax, xmin, keep)
            loo.append(_err_db(v, m))
        loo = np.array(loo)
        sd = np.sqrt((p.k - 1) / p.k * np.sum((loo - loo.mean(0)) ** 2, axis=0))
        floor = np.sqrt((sd * math.sqrt(2.0 / math.pi)) ** 2 + p.bias_db ** 2)
    return ModelCriteria(vals, err, floor)


def model_errors(plans: Sequence[CritPlan], a_seats: Sequence[np.ndarray],
                 x_rels: Sequence[np.ndarray]) -> list[np.ndarray]:
    """``model(p, a_seat, x_rel, with_floor=False).err_db`` for every run, bit for bit: runs of
    one sample rate and length are filtered as the rows of one array (each row through the
    same filter loop as alone), so that a fit's evaluation filters once per group of runs."""
    out = [np.full(2, np.nan) for _ in plans]
    groups: dict[tuple[float, int], list[int]] = {}
    for i, (a, x) in enumerate(zip(a_seats, x_rels)):
        if np.all(np.isfinite(a)) and np.all(np.isfinite(x)):
            groups.setdefault((plans[i].fs, len(a)), []).append(i)
    for (fs, _), idx in groups.items():
        ws = metrics.wd_filter(np.stack([a_seats[i] for i in idx]), fs)
        xl = _lowpass(np.stack([x_rels[i] for i in idx]), fs)
        for row, i in enumerate(idx):
            p = plans[i]
            out[i] = _err_db(_values(p, *_run_blocks(p, ws[row], xl[row]), slice(None)), measured(p))
    return out


def model_blocks(p: CritPlan, a_seat: np.ndarray, x_rel: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A model's per-block sums on the run's blocks: weighted seat energy, stroke max and min."""
    return _run_blocks(p, metrics.wd_filter(a_seat, p.fs), _lowpass(x_rel, p.fs))


def _run_blocks(p: CritPlan, aw_seat: np.ndarray, x_low: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`model_blocks` of a run's Wd-weighted seat acceleration and low-passed stroke."""
    xl = x_low[p.n0:]
    return _blocks(aw_seat[p.n0:] ** 2, p.edges, np.sum), _blocks(xl, p.edges, np.max), _blocks(xl, p.edges, np.min)


def _err_db(values: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """``20 log10(values / reference)`` per criterion, in dB (both floored at 1e-300)."""
    return DB * np.log(np.maximum(values, 1e-300) / np.maximum(reference, 1e-300))


def weighted_err_db(p: CritPlan, blocks: tuple, w: np.ndarray) -> np.ndarray:
    """dB errors of [TFE, s_tx] of a model's ``blocks`` against the measurement, the blocks
    taken with multiplicities ``w`` (a bootstrap draw): TFE from the weighted energy sums,
    s_tx over the blocks drawn."""
    ws2, xmax, xmin = blocks
    keep = w > 0

    def vals(s2, hi, lo):
        tfe = math.sqrt(float(w @ s2) / max(float(w @ p.wb2), 1e-300))
        return np.array([tfe, 1e3 * (float(np.max(hi[keep])) - float(np.min(lo[keep])))])
    return _err_db(vals(ws2, xmax, xmin), vals(p.ws2, p.xmax, p.xmin))

"""The kinematic identity of a record, against its own noise.

Three sensors over-determine one motion: ``a_seat - a_base = d^2 x_rel / dt^2``
holds for any plant (spec ``plant-model.md``: ``x_rel = q_1 - q_s``). A record
that breaks it beyond its noise has a fault in its measurement chain
(:mod:`seat_env.sensor_chain`); a fault common to all three channels keeps it
and is not visible here.

:func:`check` compares the two sides through a chain (ideal by default): with
each channel's response ``H_c``, the identity of the recorded signals reads
``H_b H_x a_seat = H_s H_x a_base + H_s H_b x_rel''``. Both sides are computed
in the time domain (causal filters from rest: no window leaks them apart) and
compared through their cross-spectra with the recorded ``a_base`` (Welch, Hann
segments of :data:`SEG_S` s, 50 % overlap, the first :data:`SKIP_S` s
dropped), summed over each one-third-octave band 0.5-10 Hz (the bins the
stand excites): ``K_j = S_b,left / S_b,right``, 1 where the chain is right.
``z_j = ln K_j`` holds the band's magnitude error (nepers) and phase error
(radians); in dB (8.69 dB per neper or radian) ``|z_j|`` is the band's
*identity gap*.

Noise: ``K_j - 1 = sum B* e / sum B* R`` where ``e = left - K_j right`` is what
no band constant explains (the sensors' noise, independent of the base); its
power per bin (averaged over segments and :data:`SMOOTH_BINS` neighbouring
bins) gives the SD ``s_j`` of ``z_j``, counting the correlation the Hann window
gives neighbouring bins and half-overlapping segments, and, in quadrature, the
data contract's own uncertainty about the base between samples (linear
interpolation or band-limited: half the difference of the two). The
*identity statistic* ``X = mean_j |z_j|^2 / s_j^2`` is about 1 for a record
that keeps the identity, whatever its noise or intensity; the identity is
*broken* when ``X`` exceeds the 1 - :data:`ALPHA` quantile of its null
distribution (``Gamma(J) / J`` over ``J`` bands). Reported beside it: the
gap (RMS of ``|z_j|``, dB) and its floor (RMS of ``s_j``, dB).

``x_rel''`` is the second central difference; it equals the triangle-weighted
mean of ``x''`` around each sample, so the seat side is weighted by
``sinc^2(f/fs)`` and the base side by the same for a band-limited base, or by
``(4 + 2 cos 2 pi f/fs) / 6`` for a base interpolated linearly between samples
(as the data contract allows and the project's kernel does); the comparison
takes the mean of the two. A small floor (:data:`MODEL_REL`) covers the
sample-level conventions of simulated records.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from . import metrics
from .sensor_chain import IDEAL, SensorChain, apply_dynamics

SEG_S = 10.0
SKIP_S = metrics.SKIP_S
BAND_HZ = (0.5, 10.0)
#: A bin counts where the base auto-spectrum is at least this share of its in-band median.
EXCITED_FRACTION = 0.01
#: False-alarm rate of :attr:`IdentityCheck.broken` for a record that keeps the identity.
ALPHA = 1e-3
#: Neighbouring bins the noise power is averaged over (each side).
SMOOTH_BINS = 4
#: The sample-level conventions of a record (where within a sample the seat acceleration is
#: taken, how the voltage steps between samples) leave a relative error of about
#: MODEL_REL x (2 pi 10 Hz / fs)^2 in the identity of noise-free simulated runs (the project's
#: kernel: 1.4e-3 at 200 Hz, 2e-4 at 500 Hz), counted in every band's SD as a floor.
MODEL_REL = 0.02
DB = 20.0 / math.log(10.0)
CENTRES = metrics.third_octave_centres(*BAND_HZ)
EDGES = np.column_stack([CENTRES * 10 ** (-1 / 20), CENTRES * 10 ** (1 / 20)])
_EPS = 1e-300


def limit(n_bands: int, alpha: float = ALPHA) -> float:
    """The identity statistic ``X`` a record keeping the identity exceeds with probability
    ``alpha`` (``X`` over ``n_bands`` bands is ``Gamma(n_bands) / n_bands``)."""
    from scipy.stats import gamma

    n = max(int(n_bands), 1)
    return float(gamma.ppf(1.0 - alpha, n) / n)


def second_derivative(x: np.ndarray, fs: float) -> np.ndarray:
    """``x''`` by the second central difference (the end samples repeat their neighbours)."""
    x = np.asarray(x, dtype=float)
    out = np.empty_like(x)
    if x.size < 3:
        out[:] = 0.0
        return out
    out[1:-1] = (x[2:] - 2.0 * x[1:-1] + x[:-2]) * (fs * fs)
    out[0], out[-1] = out[1], out[-2]
    return out


def difference_weights(f: np.ndarray, fs: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Weights of the seat and base sides against the second difference of ``x_rel`` at ``f``
    Hz, and the base side's uncertainty (see the module docstring)."""
    u = np.asarray(f, dtype=float) / fs
    sinc2 = np.sinc(u) ** 2
    linear = (4.0 + 2.0 * np.cos(2.0 * np.pi * u)) / 6.0
    return sinc2, 0.5 * (sinc2 + linear), 0.5 * np.abs(linear - sinc2)


def identity_sides(a_seat: np.ndarray, a_base: np.ndarray, xdd: np.ndarray, fs: float,
                   chain: SensorChain = IDEAL) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The terms of the identity of recorded signals through ``chain``:
    ``H_b H_x a_seat``, ``H_s H_x a_base`` and ``H_s H_b x_rel''``."""
    s, b, x = chain.a_seat, chain.a_base, chain.x_rel
    return apply_dynamics(a_seat, fs, b, x), apply_dynamics(a_base, fs, s, x), apply_dynamics(xdd, fs, s, b)


def segment_plan(n: int, fs: float, seg_s: float = SEG_S, skip_s: float = SKIP_S) -> tuple[int, np.ndarray]:
    """Welch segments (length, starts) as the diagnosis' gap takes them: ``seg_s`` long,
    50 % overlap, after ``skip_s``; a run shorter than two segments gets three of half
    its usable length."""
    n0 = int(round(skip_s * fs))
    avail = n - n0
    nper = int(min(avail, max(16, round(seg_s * fs))))
    if avail < 2 * nper:
        nper = max(16, avail // 2)
    step = nper - nper // 2
    k = 1 + (avail - nper) // step
    return nper, n0 + step * np.arange(k)


def segment_fft(v: np.ndarray, starts: np.ndarray, nper: int, window: np.ndarray, nf: int) -> np.ndarray:
    """The first ``nf`` bins of the FFT of each windowed segment of ``v`` (mean removed,
    as scipy's ``detrend='constant'``), one row per segment start."""
    seg = np.asarray(v, dtype=float)[starts[:, None] + np.arange(nper)[None, :]]
    seg = seg - seg.mean(axis=1, keepdims=True)
    return np.fft.rfft(seg * window, axis=1)[:, :nf]


@dataclass
class IdentityCheck:
    """The identity of one record (or several pooled) against its noise (module docstring)."""

    z: np.ndarray                 # (bands,) complex ln K per band (NaN: no excited bin)
    sd: np.ndarray                # (bands,) SD of z (total over both parts)
    n_segments: int

    @property
    def band_mag_db(self) -> np.ndarray:
        """Left side over right side per band, dB (signed)."""
        return DB * self.z.real

    @property
    def band_phase_deg(self) -> np.ndarray:
        """Phase of the left side against the right side per band, degrees (signed)."""
        return np.degrees(self.z.imag)

    @property
    def band_abs_db(self) -> np.ndarray:
        return DB * np.abs(self.z)

    @property
    def band_floor_db(self) -> np.ndarray:
        return DB * self.sd

    @property
    def n_bands(self) -> int:
        return int(np.sum(np.isfinite(self.sd) & (self.sd > 0)))

    @property
    def statistic(self) -> float:
        """``X = mean_j |z_j|^2 / s_j^2`` (about 1 for a record that keeps the identity)."""
        ok = np.isfinite(self.sd) & (self.sd > 0)
        return float(np.mean(np.abs(self.z[ok]) ** 2 / self.sd[ok] ** 2)) if ok.any() else float("nan")

    @property
    def limit(self) -> float:
        return limit(self.n_bands)

    @property
    def broken(self) -> bool:
        """Beyond what the record's noise explains (false-alarm rate :data:`ALPHA`)."""
        x = self.statistic
        return bool(math.isfinite(x) and x > self.limit)

    @property
    def gap_db(self) -> float:
        return _rms(self.band_abs_db)

    @property
    def floor_db(self) -> float:
        return _rms(self.band_floor_db)

    @property
    def deviation(self) -> float:
        """Median over bands of ``|K - 1|``: the size of the misfit (0.08 for a gain of 0.92)."""
        d = np.abs(np.expm1(self.z))
        d = d[np.isfinite(d)]
        return float(np.median(d)) if d.size else float("nan")


def pooled(checks) -> IdentityCheck:
    """Several records' checks as one (their bands side by side: ``X`` over all of them)."""
    checks = list(checks)
    return IdentityCheck(np.concatenate([c.z for c in checks]), np.concatenate([c.sd for c in checks]),
                         int(sum(c.n_segments for c in checks)))


def _rms(v: np.ndarray) -> float:
    v = np.asarray(v, dtype=float)
    ok = np.isfinite(v)
    return float(np.sqrt(np.mean(v[ok] ** 2))) if ok.any() else float("nan")


@dataclass
class Spectra:
    """One record's Welch segment spectra of the base and of the identity's three terms
    through a chain (:func:`identity_sides`), with the weights of the second difference."""

    fs: float
    f: np.ndarray
    B: np.ndarray                 # (segments, bins) recorded base
    T_s: np.ndarray               # H_b H_x a_seat
    T_b: np.ndarray               # H_s H_x a_base
    T_x: np.ndarray               # H_s H_b x_rel''
    bands: list                   # per band: indices of its excited bins
    w_seat: np.ndarray
    w_base: np.ndarray
    w_unsure: np.ndarray

    @property
    def n_segments(self) -> int:
        return int(self.B.shape[0])

    @cached_property
    def band_spans(self) -> tuple[np.ndarray, dict]:
        """The bins of all non-empty bands side by side, and each such band's span
        ``(start, stop)`` in them by band index (for per-band sums over contiguous slices)."""
        spans, at = {}, 0
        for j, b in enumerate(self.bands):
            if b.size:
                spans[j] = (at, at + b.size)
                at += b.size
        kept = [b for b in self.bands if b.size]
        return (np.concatenate(kept) if kept else np.zeros(0, dtype=int)), spans


def spectra(a_seat: np.ndarray, a_base: np.ndarray, x_rel: np.ndarray, fs: float,
            chain: SensorChain = IDEAL, xdd: np.ndarray | None = None, ideal: Spectra | None = None) -> Spectra:
    """The segment spectra :func:`compare` needs (``xdd``: ``x_rel''`` if already taken;
    ``ideal``: the same record's spectra through the ideal chain, whose base spectra, bands
    and weights are reused, and each term whose two chains are ideal)."""
    if ideal is not None:
        return _through(ideal, a_seat, a_base, xdd if xdd is not None else second_derivative(x_rel, fs), chain)
    from scipy.signal import get_window

    a_base = np.asarray(a_base, dtype=float)
    xdd = second_derivative(x_rel, fs) if xdd is None else xdd
    terms = identity_sides(a_seat, a_base, xdd, fs, chain)
    nper, starts = segment_plan(a_base.size, fs)
    window = get_window("hann", nper)
    df = fs / nper
    nf = min(int(math.floor(EDGES[-1, 1] / df)) + 2, nper // 2 + 1)
    f = np.arange(nf) * df
    B = segment_fft(a_base, starts, nper, window, nf)
    T_s, T_b, T_x = (segment_fft(v, starts, nper, window, nf) for v in terms)
    sbb = np.mean(np.abs(B) ** 2, axis=0)
    inband = (f >= BAND_HZ[0]) & (f <= BAND_HZ[1])
    ref = float(np.median(sbb[inband])) if inband.any() else float(np.max(sbb))
    excited = sbb >= EXCITED_FRACTION * max(ref, _EPS)
    bands = [np.nonzero((f >= lo) & (f < hi) & excited)[0] for lo, hi in EDGES]
    return Spectra(float(fs), f, B, T_s, T_b, T_x, bands, *difference_weights(f, fs))


def _through(ideal: Spectra, a_seat: np.ndarray, a_base: np.ndarray, xdd: np.ndarray, chain: SensorChain) -> Spectra:
    """:func:`spectra` through ``chain`` from the record's ideal spectra: the recorded base,
    the bins and the bands do not depend on the chain, nor does a term whose two chains are
    ideal (the same segments of the same signal)."""
    from dataclasses import replace

    fs = ideal.fs
    nper, starts = segment_plan(np.asarray(a_base).size, fs)
    window = _hann(nper)
    nf = ideal.f.size
    s, b, x = chain.a_seat, chain.a_base, chain.x_rel

    def term(v, kept, c1, c2):
        if c1.is_ideal and c2.is_ideal:
            return kept
        return segment_fft(apply_dynamics(v, fs, c1, c2), starts, nper, window, nf)
    return replace(ideal, T_s=term(a_seat, ideal.T_s, b, x), T_b=term(a_base, ideal.T_b, s, x),
                   T_x=term(xdd, ideal.T_x, s, b))


def _hann(nper: int) -> np.ndarray:
    from scipy.signal import get_window

    return get_window("hann", nper)


def compare(sp: Spectra, responses: tuple | None = None, weights: np.ndarray | None = None) -> IdentityCheck:
    """The identity statistic of a record's spectra. ``responses``: complex factors (at
    ``sp.f``) applied to the three terms, a chain taken in the frequency domain (what the
    window leaks is ignored); ``weights``: per-segment multiplicities (a bootstrap draw)."""
    T_s, T_b, T_x = sp.T_s, sp.T_b, sp.T_x
    if responses is not None:
        T_s, T_b, T_x = T_s * responses[0], T_b * responses[1], T_x * responses[2]
    w = np.ones(sp.n_segments) if weights is None else np.asarray(weights, dtype=float)
    L, R = sp.w_seat * T_s, sp.w_base * T_b + T_x
    Bw = np.conj(sp.B) * w[:, None]
    cl, cr = Bw * L, Bw * R
    n_seg = float(np.sum(w))
    nb = CENTRES.size
    ratio = np.full(nb, np.nan + 0j)
    excited = np.zeros(sp.f.size, bool)
    pe = np.zeros(sp.f.size)
    for j, b in enumerate(sp.bands):
        if b.size:
            br = cr[:, b].sum()
            ratio[j] = cl[:, b].sum() / (br if abs(br) > _EPS else _EPS)
            # the band's constant took one complex degree of freedom of its n_eff independent ones
            n_eff = b.size * n_seg / _bin_factor(b.size)
            e2 = np.abs(L[:, b] - ratio[j] * R[:, b]) ** 2
            pe[b] = (w @ e2) / max(n_seg, 1.0) / max(1.0 - 1.0 / max(n_eff, 1.0), 0.25)
            excited[b] = True
    pe = _smooth(pe, excited)
    z = np.full(nb, np.nan + 0j)
    sd = np.full(nb, np.nan)
    model = MODEL_REL * (2.0 * math.pi * 10.0 / sp.fs) ** 2
    for j, b in enumerate(sp.bands):
        if b.size:
            br = cr[:, b].sum()
            br = br if abs(br) > _EPS else _EPS
            z[j] = np.log(max(abs(ratio[j]), _EPS)) + 1j * np.angle(ratio[j])
            unsure = abs(np.sum(Bw[:, b] * sp.w_unsure[b] * T_b[:, b]) / br)
            noise = _noise_sd(sp.B[:, b], pe[b], br, w)
            sd[j] = math.sqrt(noise ** 2 + unsure ** 2 + model ** 2)
    return IdentityCheck(z, sd, int(round(n_seg)))


def check(a_seat: np.ndarray, a_base: np.ndarray, x_rel: np.ndarray, fs: float,
          chain: SensorChain = IDEAL) -> IdentityCheck:
    """The identity of a record through ``chain`` (ideal: as recorded), against its noise."""
    return compare(spectra(a_seat, a_base, x_rel, fs, chain))


def _smooth(pe: np.ndarray, ok: np.ndarray) -> np.ndarray:
    """Running mean over SMOOTH_BINS bins each side, of the bins in ``ok``."""
    k = np.ones(2 * SMOOTH_BINS + 1)
    num = np.convolve(np.where(ok, pe, 0.0), k, mode="same")
    den = np.convolve(ok.astype(float), k, mode="same")
    return np.where(den > 0, num / np.maximum(den, 1.0), 0.0)


#: Correlation of Hann-windowed DFT bins of white noise one and two bins apart, and of
#: Hann segments overlapping by half.
_RHO_BIN = (-2.0 / 3.0, 1.0 / 6.0)
_RHO_SEG = 1.0 / 6.0


def _bin_factor(nb: int) -> float:
    """Variance of a sum of ``nb`` neighbouring Hann bins' products over that of independent ones."""
    return 1.0 + sum(2.0 * r * r * max(nb - d, 0) / nb for d, r in enumerate(_RHO_BIN, start=1))


def _noise_sd(B: np.ndarray, pe: np.ndarray, br: complex, w: np.ndarray) -> float:
    """SD of ``ln K`` of a band from the per-bin noise power ``pe`` the identity leaves
    (segments weighted by ``w``)."""
    var = float(np.sum((w ** 2)[:, None] * np.abs(B) ** 2 * pe[None, :]))
    ns, nb = B.shape
    c_bin = _bin_factor(nb)
    c_seg = 1.0 + 2.0 * _RHO_SEG ** 2 * (ns - 1) / ns
    return math.sqrt(c_bin * c_seg * var) / max(abs(br), _EPS)

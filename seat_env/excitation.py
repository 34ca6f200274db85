"""Base excitation: the test stand's band-limited white noise, or a recorded signal.

The noise is synthesised in the frequency domain (flat acceleration amplitude,
random phase, nothing outside the band), as a displacement so that the stand's
stroke stays bounded, then faded in over ``ramp_s`` with a quintic smooth-step so
that the stand starts at rest (displacement, velocity and acceleration all
zero at t = 0). It is finally scaled to the exact RMS acceleration asked for.
"""

from __future__ import annotations

import math
import os
import queue
import threading
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numba import njit
from scipy import fft as sp_fft

from .errors import InputError
from .pcg64 import entropy_words, phasors

#: The paper's band (0.5-10 Hz) and intensities (RMS acceleration, m/s^2).
PAPER_BAND_HZ = (0.5, 10.0)
PAPER_RMS = (1.02, 1.36, 1.91)


@dataclass(frozen=True)
class Excitation:
    """Base motion sampled at ``fs`` (Hz): acceleration (m/s^2), and where known
    velocity (m/s) and displacement (m) of the platform."""

    fs: float
    a_base: np.ndarray
    v_base: np.ndarray | None = None
    q_base: np.ndarray | None = None

    @property
    def t(self) -> np.ndarray:
        return np.arange(self.a_base.size) / self.fs

    @property
    def duration_s(self) -> float:
        return self.a_base.size / self.fs

    @property
    def rms(self) -> float:
        return float(np.sqrt(np.mean(self.a_base ** 2)))


def _smoothstep(t: np.ndarray, ramp_s: float):
    """Quintic fade-in w(t) on ``0 <= t < ramp_s`` and its first two derivatives."""
    tau = t / ramp_s
    w = tau ** 3 * (10 - 15 * tau + 6 * tau ** 2)
    dw = 30 * tau ** 2 * (1 - tau) ** 2 / ramp_s
    ddw = 60 * tau * (1 - tau) * (1 - 2 * tau) / ramp_s ** 2
    return w, dw, ddw


def _check(rms_ms2, duration_s: float, fs: float, band_hz) -> tuple[int, float, float]:
    lo, hi = float(band_hz[0]), float(band_hz[1])
    rms = np.atleast_1d(np.asarray(rms_ms2, dtype=float))
    if not (np.all(np.isfinite(rms)) and np.all(rms > 0)):
        raise InputError(f"excitation: RMS must be a positive number, got {rms_ms2!r}")
    if not (np.isfinite(duration_s) and duration_s > 0):
        raise InputError(f"excitation: duration must be positive, got {duration_s!r} s")
    if not (np.isfinite(fs) and fs > 2 * hi):
        raise InputError(f"excitation: sample rate {fs!r} Hz must exceed twice the band's top {hi} Hz")
    if not (0 < lo < hi):
        raise InputError(f"excitation: band {band_hz!r} must satisfy 0 < low < high")
    n = int(round(duration_s * fs))
    if n * lo / fs < 1.0:
        raise InputError(f"excitation: {duration_s} s is too short for a band starting at {lo} Hz")
    return n, lo, hi


@dataclass(frozen=True)
class _Plan:
    """What every row of one ``(n, fs, band, ramp)`` shares: the FFT length, the
    in-band bins ``i0 <= k < i1`` at angular frequencies ``w``, and the fade-in."""

    n_fft: int
    i0: int
    i1: int
    w: np.ndarray
    m: int
    win: np.ndarray
    dwin: np.ndarray
    head: np.ndarray | None   # (2L x m): in-band (Re, Im) of a row -> its fade-in term


def _head_terms(pl_n_fft: int, i0: int, i1: int, m: int, w: np.ndarray):
    """The fade-in needs the displacement q and velocity v over its first ``m``
    samples only. Of an inverse real FFT whose spectrum ``B_k`` is zero outside the
    band, sample ``j`` is ``sum_k Re(B_k (2/n_fft) exp(2 pi i k j / n_fft))``; with
    ``Q_k = -B_k / w_k^2`` and ``V_k = B_k / (i w_k)``, ``Re(Q E)`` and ``Re(V E)``
    are real products on ``(Re B, Im B)``: returns their matrices
    ``(q_re, q_im, v_re, v_im)``, each (L x m)."""
    theta = (2 * np.pi / pl_n_fft) * np.outer(np.arange(i0, i1), np.arange(m))
    c, s = (2.0 / pl_n_fft) * np.cos(theta), (2.0 / pl_n_fft) * np.sin(theta)
    iw, iw2 = (1.0 / w)[:, None], (1.0 / w ** 2)[:, None]
    return -c * iw2, s * iw2, s * iw, c * iw


@lru_cache(maxsize=4)
def _plan(n: int, fs: float, lo: float, hi: float, ramp_s: float) -> _Plan:
    """The plan; its ``head`` turns a row's in-band spectrum into the fade-in's term
    ``w'' q + 2 w' v`` in one real matrix product (:func:`_head_terms`)."""
    n_fft = sp_fft.next_fast_len(n, real=True)  # synthesised on a fast FFT length, then cut to n
    f = np.fft.rfftfreq(n_fft, 1.0 / fs)
    i0, i1 = int(np.searchsorted(f, lo, "left")), int(np.searchsorted(f, hi, "right"))  # f[i0:i1] in band
    w = 2 * np.pi * f[i0:i1]
    m = min(n, int(np.ceil(ramp_s * fs))) if ramp_s > 0 else 0
    win, dwin, ddwin = _smoothstep(np.arange(m) / fs, ramp_s) if m else (np.zeros(0),) * 3
    head = None
    if m:
        q_re, q_im, v_re, v_im = _head_terms(n_fft, i0, i1, m, w)
        head = np.vstack([q_re * ddwin + v_re * (2 * dwin), q_im * ddwin + v_im * (2 * dwin)])
    for arr in (w, win, dwin, head):
        if arr is not None:
            arr.flags.writeable = False
    return _Plan(n_fft, i0, i1, w, m, win, dwin, head)


@lru_cache(maxsize=4)
def _motion_matrix(n: int, fs: float, lo: float, hi: float, ramp_s: float) -> np.ndarray:
    """(2L x 2m): a row's in-band (Re, Im) -> the first ``m`` samples of q and of v."""
    pl = _plan(n, fs, lo, hi, ramp_s)
    q_re, q_im, v_re, v_im = _head_terms(pl.n_fft, pl.i0, pl.i1, pl.m, pl.w)
    out = np.vstack([np.hstack([q_re, v_re]), np.hstack([q_im, v_im])])
    out.flags.writeable = False
    return out


#: Columns of :func:`_row_products` computed together (a tile of rows x columns in L1).
_TILE = 128


@njit(cache=True, nogil=True)
def _row_products(X, M, out):
    """``out[b] = X[b] @ M`` summed over ``k`` in ascending order, each row on its
    own: the same bits for a row in any batch and on any machine (no BLAS, whose
    summation order varies with the shapes and whose threads spin on after a call,
    taking a core from the vector env's kernel). Four rows at a time
    share each load of ``M``, four ``k`` at a time each load and store of the sums,
    over tiles of columns that stay in the L1 cache."""
    B, K = X.shape
    C = M.shape[1]
    B4 = B - B % 4
    K4 = K - K % 4
    acc = np.empty((4, _TILE))
    a0, a1, a2, a3 = acc[0], acc[1], acc[2], acc[3]
    for t in range((C + _TILE - 1) // _TILE):
        j0 = t * _TILE
        n = min(C, j0 + _TILE) - j0
        for b0 in range(0, B4, 4):
            acc[:] = 0.0
            X0, X1, X2, X3 = X[b0], X[b0 + 1], X[b0 + 2], X[b0 + 3]
            for k in range(0, K4, 4):
                m0, m1, m2, m3 = M[k, j0:j0 + n], M[k + 1, j0:j0 + n], M[k + 2, j0:j0 + n], M[k + 3, j0:j0 + n]
                x00, x01, x02, x03 = X0[k], X0[k + 1], X0[k + 2], X0[k + 3]
                x10, x11, x12, x13 = X1[k], X1[k + 1], X1[k + 2], X1[k + 3]
                x20, x21, x22, x23 = X2[k], X2[k + 1], X2[k + 2], X2[k + 3]
                x30, x31, x32, x33 = X3[k], X3[k + 1], X3[k + 2], X3[k + 3]
                for j in range(n):
                    c0, c1, c2, c3 = m0[j], m1[j], m2[j], m3[j]
                    a0[j] = a0[j] + x00 * c0 + x01 * c1 + x02 * c2 + x03 * c3
                    a1[j] = a1[j] + x10 * c0 + x11 * c1 + x12 * c2 + x13 * c3
                    a2[j] = a2[j] + x20 * c0 + x21 * c1 + x22 * c2 + x23 * c3
                    a3[j] = a3[j] + x30 * c0 + x31 * c1 + x32 * c2 + x33 * c3
            for k in range(K4, K):
                mk = M[k, j0:j0 + n]
                x0, x1, x2, x3 = X0[k], X1[k], X2[k], X3[k]
                for j in range(n):
                    a0[j] += x0 * mk[j]
                    a1[j] += x1 * mk[j]
                    a2[j] += x2 * mk[j]
                    a3[j] += x3 * mk[j]
            for r in range(4):
                out[b0 + r, j0:j0 + n] = acc[r, :n]
        for b in range(B4, B):
            a0[:] = 0.0
            Xb = X[b]
            for k in range(0, K4, 4):
                m0, m1, m2, m3 = M[k, j0:j0 + n], M[k + 1, j0:j0 + n], M[k + 2, j0:j0 + n], M[k + 3, j0:j0 + n]
                x0, x1, x2, x3 = Xb[k], Xb[k + 1], Xb[k + 2], Xb[k + 3]
                for j in range(n):
                    a0[j] = a0[j] + x0 * m0[j] + x1 * m1[j] + x2 * m2[j] + x3 * m3[j]
            for k in range(K4, K):
                x0 = Xb[k]
                mk = M[k, j0:j0 + n]
                for j in range(n):
                    a0[j] += x0 * mk[j]
            out[b, j0:j0 + n] = a0[:n]


@njit(cache=True, inline="always")
def _sum_sq(x, s):
    """``s`` (four partial sums) plus the squares of ``x``, element ``j`` into
    ``s[j % 4]``, then the tail into ``s[0]``."""
    s0, s1, s2, s3 = s
    n4 = x.shape[0] - x.shape[0] % 4
    for j in range(0, n4, 4):
        s0 += x[j] * x[j]
        s1 += x[j + 1] * x[j + 1]
        s2 += x[j + 2] * x[j + 2]
        s3 += x[j + 3] * x[j + 3]
    for j in range(n4, x.shape[0]):
        s0 += x[j] * x[j]
    return s0, s1, s2, s3


@njit(cache=True, nogil=True)
def _fade_in_and_scale(a, head, win, rms, out, scale):
    """Row ``b`` of ``out``: ``a[b]`` faded in (``a * win + head`` over the first
    ``m = head.shape[1]`` samples), scaled to the RMS ``rms[b]``; ``scale[b]`` gets
    the factor. The sum of squares runs in partial sums in a fixed order: the same
    bits for a row in any batch."""
    B, n = out.shape
    m = head.shape[1]
    for b in range(B):
        h = head[b]
        ab = a[b]
        for j in range(m):
            h[j] = ab[j] * win[j] + h[j]
        s0, s1, s2, s3 = _sum_sq(ab[m:n], _sum_sq(h, (0.0, 0.0, 0.0, 0.0)))
        c = rms[b] / math.sqrt(((s0 + s1) + (s2 + s3)) / n)
        scale[b] = c
        ob = out[b]
        for j in range(m):
            ob[j] = h[j] * c
        for j in range(m, n):
            ob[j] = ab[j] * c


#: Rows synthesised together: the temporaries of a block stay within a few MB.
BLOCK_ROWS = 16
#: Threads that synthesise the blocks of a batch (each block on one thread).
SYNTH_THREADS = max(1, min(4, os.cpu_count() or 1))
_FREE_SPECTRA: queue.SimpleQueue = queue.SimpleQueue()


def _take_spectrum(bins: int) -> np.ndarray:
    """A zeroed complex (BLOCK_ROWS x bins) array, to be handed back zeroed with
    :func:`_give_back`: fresh pages for every block cost more than the FFT."""
    while True:
        try:
            buf = _FREE_SPECTRA.get_nowait()
        except queue.Empty:
            return np.zeros((BLOCK_ROWS, bins), dtype=complex)
        if buf.shape == (BLOCK_ROWS, bins):
            return buf


def _give_back(buf: np.ndarray) -> None:
    if _FREE_SPECTRA.qsize() < 2 * SYNTH_THREADS:
        _FREE_SPECTRA.put(buf)


def white_noise_batch(rms_ms2, duration_s: float, fs: float, seeds, band_hz=PAPER_BAND_HZ,
                      ramp_s: float = 1.0, with_motion: bool = False, out: np.ndarray | None = None):
    """Rows of :func:`white_noise` (one per seed, RMS per row), in batched FFTs.

    Returns ``a`` (B x n), or ``(a, v, q)`` with ``with_motion``; row ``b`` equals
    ``white_noise(rms_ms2[b], duration_s, fs, seeds[b], ...)`` bit for bit, in any
    batch (every per-row product is taken row by row). ``out``: a C-contiguous
    float64 (B x n) array to write ``a`` into (and return)."""
    n, lo, hi = _check(rms_ms2, duration_s, fs, band_hz)
    seeds = list(seeds)
    for seed in seeds:
        if not (seed is None or (isinstance(seed, (int, np.integer)) and not isinstance(seed, bool) and seed >= 0)):
            raise InputError(f"excitation: a seed must be a whole number >= 0 (or None), got {seed!r}")
    B = len(seeds)
    rms = np.broadcast_to(np.asarray(rms_ms2, dtype=float), (B,))
    key = (n, float(fs), lo, hi, float(ramp_s))
    pl = _plan(*key)
    motion = _motion_matrix(*key) if with_motion and pl.m else None
    if out is None:
        out = np.empty((B, n))
    elif not (isinstance(out, np.ndarray) and out.shape == (B, n) and out.dtype == np.float64
              and out.flags.c_contiguous and out.flags.writeable):
        raise InputError(f"white_noise_batch: out must be a writeable C-contiguous float64 array of shape "
                         f"({B}, {n})")
    v = np.empty((B, n)) if with_motion else None
    q = np.empty((B, n)) if with_motion else None
    blocks: queue.SimpleQueue = queue.SimpleQueue()  # taken one at a time: a thread slowed by the host does fewer
    for b0 in range(0, B, BLOCK_ROWS):
        blocks.put(slice(b0, min(B, b0 + BLOCK_ROWS)))

    def synthesise(fft_workers):
        spec = _take_spectrum(pl.n_fft // 2 + 1)
        try:
            while True:
                try:
                    rows = blocks.get_nowait()
                except queue.Empty:
                    return
                _synthesise(pl, motion, n, seeds[rows], rms[rows], out[rows], None if v is None else v[rows],
                            None if q is None else q[rows], spec, fft_workers)
        finally:
            _give_back(spec)

    threads = min(SYNTH_THREADS, blocks.qsize())
    if threads <= 1:
        synthesise(-1)
    else:
        _in_threads(synthesise, [(1,)] * threads)
    return (out, v, q) if with_motion else out


def _in_threads(fn, arg_lists) -> None:
    """``fn(*args)`` for each of ``arg_lists``, each in its own thread (started per
    call: a process forked later has none to lose); the first error is raised."""
    errors: list[BaseException] = []

    def run(args):
        try:
            fn(*args)
        except BaseException as exc:  # noqa: BLE001 (re-raised in the caller's thread)
            errors.append(exc)

    workers = [threading.Thread(target=run, args=(args,), daemon=True) for args in arg_lists[1:]]
    for w in workers:
        w.start()
    run(arg_lists[0])
    for w in workers:
        w.join()
    if errors:
        raise errors[0]


def _band_phasors(seeds, L: int) -> np.ndarray:
    """``exp(2j pi default_rng(seed).random(L))`` per seed (B x L), in numba
    (:mod:`seat_env.pcg64`, no GIL); a None seed draws fresh entropy, as NumPy's."""
    words, counts = entropy_words([np.random.SeedSequence().entropy if s is None else s for s in seeds])
    out = np.empty((len(seeds), L), dtype=complex)
    phasors(words, counts, out)
    return out


def _synthesise(pl: _Plan, motion_matrix, n: int, seeds, rms: np.ndarray, a_out: np.ndarray, v_out,
                q_out, spec_buffer: np.ndarray, fft_workers: int) -> None:
    """One block of :func:`white_noise_batch` into ``a_out`` (and ``v_out``, ``q_out``
    with ``motion_matrix``, :func:`_motion_matrix`), on the zeroed ``spec_buffer``
    (handed back zeroed) and ``fft_workers`` FFT threads."""
    B = len(seeds)
    band_a = _band_phasors(seeds, pl.i1 - pl.i0)
    spec = spec_buffer[:B]  # zero outside the band
    motion = v_out is not None
    try:
        spec[:, pl.i0:pl.i1] = band_a
        a = sp_fft.irfft(spec, pl.n_fft, axis=-1, workers=fft_workers)[:, :n]
        if motion:
            spec[:, pl.i0:pl.i1] = -band_a / pl.w ** 2
            q = sp_fft.irfft(spec, pl.n_fft, axis=-1, workers=fft_workers)[:, :n]
            spec[:, pl.i0:pl.i1] = band_a / (1j * pl.w)
            v = sp_fft.irfft(spec, pl.n_fft, axis=-1, workers=fft_workers)[:, :n]
    finally:
        spec[:, pl.i0:pl.i1] = 0.0  # handed back zeroed, whatever happened
    m = pl.m
    head = np.empty((B, m))
    if m:
        re_im = np.concatenate([band_a.real, band_a.imag], axis=1)
        _row_products(re_im, pl.head, head)
        if motion:
            qv = np.empty((B, 2 * m))
            _row_products(re_im, motion_matrix, qv)
            q[:, :m] = pl.win * qv[:, :m]
            v[:, :m] = pl.dwin * qv[:, :m] + pl.win * qv[:, m:]
    scale = np.empty(B)
    _fade_in_and_scale(a, head, pl.win, np.ascontiguousarray(rms, dtype=float), a_out, scale)
    if motion:
        np.multiply(v, scale[:, None], out=v_out)
        np.multiply(q, scale[:, None], out=q_out)


def white_noise(rms_ms2: float, duration_s: float, fs: float = 1000.0, seed: int | None = 0,
                band_hz: tuple[float, float] = PAPER_BAND_HZ, ramp_s: float = 1.0,
                max_stroke_m: float | None = None) -> Excitation:
    """Band-limited white-noise base acceleration of RMS exactly ``rms_ms2``.

    ``max_stroke_m``, when given, is the stand's displacement limit (+-): a signal
    that would exceed it is refused rather than clipped.
    """
    if isinstance(rms_ms2, (list, tuple, np.ndarray)):
        raise InputError("excitation: one RMS value expected (use white_noise_batch for several)")
    a, v, q = white_noise_batch([rms_ms2], duration_s, fs, [seed], band_hz, ramp_s, with_motion=True)
    if max_stroke_m is not None and np.max(np.abs(q)) > max_stroke_m:
        raise InputError(f"excitation: base displacement reaches {np.max(np.abs(q)) * 1e3:.1f} mm, "
                         f"beyond the stand's +-{max_stroke_m * 1e3:.1f} mm")
    return Excitation(fs=float(fs), a_base=a[0], v_base=v[0], q_base=q[0])


def recorded(a_base, fs: float) -> Excitation:
    """A recorded base acceleration (e.g. a measured run's ``a_base``)."""
    a = np.asarray(a_base, dtype=float)
    if a.ndim != 1 or a.size < 2 or not np.all(np.isfinite(a)):
        raise InputError("recorded excitation: a_base must be a finite 1-D signal")
    return Excitation(fs=float(fs), a_base=a)


def from_run(path) -> Excitation:
    """The base acceleration of a measured run (``NAME.csv`` with its ``NAME.json``)."""
    from .runs import read_run

    run = read_run(path)
    return recorded(run.a_base, run.fs)

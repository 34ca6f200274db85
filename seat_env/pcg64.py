"""NumPy's ``default_rng(seed)`` stream in numba: its ``SeedSequence`` seeding and
the PCG64 (XSL-RR 128/64) generator, bit for bit, without the GIL.

The excitation draws one random phase per in-band bin and row
(:mod:`seat_env.excitation`); a vector env's reset burst draws hundreds of rows at
once, and constructing NumPy's ``PCG64`` per row holds the GIL that the synthesis
threads share. :func:`phasors` gives ``exp(2j pi default_rng(seed).random(L))``
for every row in one call (``tests/test_excitation.py`` checks it against NumPy).
"""

from __future__ import annotations

import math
import operator

import numpy as np
from numba import njit

_U = np.uint64
_ZERO, _ONE = _U(0), _U(1)
_M32 = _U(0xFFFFFFFF)
_S11, _S16, _S32, _S58, _S63 = _U(11), _U(16), _U(32), _U(58), _U(63)
# SeedSequence's hash constants (numpy/random/bit_generator.pyx), pool of 4 words
_INIT_A, _MULT_A = _U(0x43B0D7E5), _U(0x931E8875)
_INIT_B, _MULT_B = _U(0x8B51F9DD), _U(0x58F38DED)
_MIX_L, _MIX_R = _U(0xCA01F9DD), _U(0x4973F715)
POOL = 4
# PCG's default 128-bit multiplier, high and low halves
_MULT_HI, _MULT_LO = _U(2549297995355413924), _U(4865540595714422341)
_2_POW_M53 = 1.0 / 9007199254740992.0
_TWO_PI = (2j * np.pi).imag  # as NumPy forms 2j * pi * x


@njit(cache=True, inline="always")
def _hashmix(value, hc):
    value = value ^ hc
    hc = (hc * _MULT_A) & _M32
    value = (value * hc) & _M32
    return value ^ (value >> _S16), hc


@njit(cache=True, inline="always")
def _mix(x, y):
    r = (_MIX_L * x - _MIX_R * y) & _M32
    return r ^ (r >> _S16)


@njit(cache=True, inline="always")
def _mul_64x64(a, b):
    """The 128-bit product of two uint64, as (high, low)."""
    a0, a1, b0, b1 = a & _M32, a >> _S32, b & _M32, b >> _S32
    p00, p01, p10, p11 = a0 * b0, a0 * b1, a1 * b0, a1 * b1
    mid = (p00 >> _S32) + (p01 & _M32) + (p10 & _M32)
    return p11 + (p01 >> _S32) + (p10 >> _S32) + (mid >> _S32), (p00 & _M32) | ((mid & _M32) << _S32)


@njit(cache=True, inline="always")
def _add_128(a_hi, a_lo, b_hi, b_lo):
    lo = a_lo + b_lo
    return a_hi + b_hi + (_ONE if lo < a_lo else _ZERO), lo


@njit(cache=True, inline="always")
def _lcg_step(s_hi, s_lo, inc_hi, inc_lo):
    """PCG64's state update ``s * MULT + inc`` (mod 2^128)."""
    hi, lo = _mul_64x64(s_lo, _MULT_LO)
    return _add_128(hi + s_hi * _MULT_LO + s_lo * _MULT_HI, lo, inc_hi, inc_lo)


@njit(cache=True, inline="always")
def _seeded(words, n):
    """PCG64's (state, increment) from the ``n`` 32-bit entropy words of a seed, as
    ``PCG64(seed)`` does: SeedSequence's pool, 4 uint64 of its state, srandom."""
    pool = [_ZERO, _ZERO, _ZERO, _ZERO]
    hc = _INIT_A
    for i in range(POOL):
        pool[i], hc = _hashmix(words[i] if i < n else _ZERO, hc)
    for i_src in range(POOL):
        for i_dst in range(POOL):
            if i_src != i_dst:
                h, hc = _hashmix(pool[i_src], hc)
                pool[i_dst] = _mix(pool[i_dst], h)
    for i_src in range(POOL, n):
        for i_dst in range(POOL):
            h, hc = _hashmix(words[i_src], hc)
            pool[i_dst] = _mix(pool[i_dst], h)
    hc = _INIT_B
    st = [_ZERO] * 8
    for i in range(8):
        v = pool[i % POOL] ^ hc
        hc = (hc * _MULT_B) & _M32
        v = (v * hc) & _M32
        st[i] = v ^ (v >> _S16)
    seed_hi, seed_lo = st[0] | (st[1] << _S32), st[2] | (st[3] << _S32)
    seq_hi, seq_lo = st[4] | (st[5] << _S32), st[6] | (st[7] << _S32)
    inc_hi, inc_lo = (seq_hi << _ONE) | (seq_lo >> _S63), (seq_lo << _ONE) | _ONE
    s_hi, s_lo = _lcg_step(_ZERO, _ZERO, inc_hi, inc_lo)
    s_hi, s_lo = _add_128(s_hi, s_lo, seed_hi, seed_lo)
    s_hi, s_lo = _lcg_step(s_hi, s_lo, inc_hi, inc_lo)
    return s_hi, s_lo, inc_hi, inc_lo


@njit(cache=True, nogil=True)
def phasors(words, counts, out):
    """Row ``b`` of ``out`` (complex, B x L): ``exp(2j pi u)`` for the first ``L``
    uniforms ``u`` of ``default_rng(seed_b)``, the seed given as its ``counts[b]``
    little-endian 32-bit words ``words[b]`` (:func:`entropy_words`)."""
    B, L = out.shape
    for b in range(B):
        s_hi, s_lo, inc_hi, inc_lo = _seeded(words[b], counts[b])
        for k in range(L):
            s_hi, s_lo = _lcg_step(s_hi, s_lo, inc_hi, inc_lo)
            x = s_hi ^ s_lo
            rot = s_hi >> _S58
            r = (x >> rot) | (x << ((_ZERO - rot) & _S63)) if rot else x
            y = _TWO_PI * (float(r >> _S11) * _2_POW_M53)
            out[b, k] = complex(math.cos(y), math.sin(y))


def entropy_words(seeds) -> tuple[np.ndarray, np.ndarray] | None:
    """``(words, counts)`` of the seeds for :func:`phasors` (each seed's 32-bit
    words, as SeedSequence splits an int), or None if a seed is not a whole number
    >= 0 (None for fresh entropy, an array...): NumPy must seed those itself."""
    split = []
    for seed in seeds:
        if seed is None or isinstance(seed, bool):
            return None
        try:
            v = operator.index(seed)
        except TypeError:
            return None
        if v < 0:
            return None
        w = [v & 0xFFFFFFFF]
        while v > 0xFFFFFFFF:
            v >>= 32
            w.append(v & 0xFFFFFFFF)
        split.append(w)
    words = np.zeros((len(split), max([POOL] + [len(w) for w in split])), dtype=np.uint64)
    for i, w in enumerate(split):
        words[i, :len(w)] = w
    return words, np.array([len(w) for w in split], dtype=np.int64)

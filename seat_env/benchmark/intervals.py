"""Margins over a front, with 95 % confidence intervals by bootstrap over seeds.

Every controller and the policy run on the same excitations (one per seed), so
the seeds are the sampling units and every comparison is paired: a resample draws
seeds with replacement and recomputes everything on them at once. On a set of
seeds, a controller's point is its mean TFE and mean stroke over those seeds; the
front of a family at stroke ``s`` is the lowest mean TFE of its settings whose mean
stroke is at most ``s`` (below every setting's stroke: the least-stroke setting's
TFE, flagged ``extrapolated`` -- the front can only rise towards less stroke, so
this is conservative); a margin is the front at the candidate's own mean stroke
minus the candidate's mean TFE (positive = below the front). The point estimate
is that statistic on all seeds; the interval is ``scipy.stats.bootstrap`` of the
same statistic (BCa, 95 %, 4,999 resamples, a fixed random state so that a rerun
gives the same interval), percentile where BCa is undefined, none with one seed.
"""

from __future__ import annotations

import warnings
from typing import Callable

import numpy as np
from numba import njit
from scipy import stats

CONFIDENCE = 0.95
N_RESAMPLES = 4999
BOOTSTRAP_SEED = 20240521


def seed_interval(statistic: Callable[[np.ndarray], np.ndarray], n_seeds: int, confidence: float = CONFIDENCE,
                  n_resamples: int = N_RESAMPLES, random_state: int = BOOTSTRAP_SEED) -> tuple[float, float]:
    """The bootstrap interval of ``statistic(idx)`` over seeds: ``idx`` is an integer
    array ``(..., m)`` of seed indices (a resample, or the jackknife's leave-one-out
    sets); ``statistic`` returns one value per row. ``(nan, nan)`` with one seed."""
    if n_seeds < 2:
        return float("nan"), float("nan")

    def stat(x, axis=-1):
        idx = np.asarray(x, dtype=np.int64)
        if idx.ndim == 1:
            return statistic(idx[None, :])[0]
        return statistic(idx.reshape(-1, idx.shape[-1])).reshape(idx.shape[:-1])

    data = (np.arange(n_seeds, dtype=float),)
    for method in ("BCa", "percentile"):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            res = stats.bootstrap(data, stat, n_resamples=n_resamples, confidence_level=confidence, method=method,
                                  vectorized=True, batch=2000, random_state=np.random.default_rng(random_state))
        lo, hi = float(res.confidence_interval.low), float(res.confidence_interval.high)
        if np.isfinite(lo) and np.isfinite(hi):
            return lo, hi
    return float("nan"), float("nan")


def resampled_means(per_seed: np.ndarray, idx: np.ndarray) -> np.ndarray:
    """Means over each resample's seeds: ``per_seed`` (..., n), ``idx`` (R, m) -> (..., R)."""
    return per_seed[..., idx].mean(axis=-1)


def front_at(T: np.ndarray, S: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The front of settings with mean TFE ``T`` and stroke ``S`` (C x R) at strokes
    ``s`` (R, or Q x R for Q queries at once): ``(front TFE, extrapolated)`` per resample,
    of the shape of ``s``."""
    q = np.asarray(s, dtype=float)
    q2 = np.ascontiguousarray(q.reshape(-1, q.shape[-1]))
    out = np.empty_like(q2)
    extrapolated = np.empty(q2.shape, dtype=np.bool_)
    _front_kernel(np.ascontiguousarray(T, dtype=float), np.ascontiguousarray(S, dtype=float), q2, out, extrapolated)
    return out.reshape(q.shape), extrapolated.reshape(q.shape)


@njit(cache=True)
def _front_kernel(T, S, q, out, extrapolated):
    """For every resample r and query k: the lowest ``T[j, r]`` with ``S[j, r] <= q[k, r]``,
    or -- none -- ``T`` of the least-stroke setting, flagged."""
    n_set, R = T.shape
    for r in range(R):
        j_min = 0
        for j in range(1, n_set):
            if S[j, r] < S[j_min, r]:
                j_min = j
        for k in range(q.shape[0]):
            best = np.inf
            for j in range(n_set):
                if S[j, r] <= q[k, r] and T[j, r] < best:
                    best = T[j, r]
            if best == np.inf:
                out[k, r] = T[j_min, r]
                extrapolated[k, r] = True
            else:
                out[k, r] = best
                extrapolated[k, r] = False


class SeedData:
    """Per-seed TFE and stroke of named groups of settings at one point, for paired
    statistics: ``groups[name] = (T, S)`` with arrays (settings x seeds)."""

    def __init__(self, groups: dict[str, tuple[np.ndarray, np.ndarray]]):
        self.groups = {k: (np.atleast_2d(np.asarray(t, float)), np.atleast_2d(np.asarray(s, float)))
                       for k, (t, s) in groups.items()}
        self.n = next(iter(self.groups.values()))[0].shape[1]
        self._idx = None
        self._memo: dict = {}

    def means(self, name: str, idx: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Mean TFE and stroke of group ``name``'s settings over each resample (memoised
        for the resample array last asked about)."""
        if idx is not self._idx:
            self._idx, self._memo = idx, {}
        if name not in self._memo:
            T, S = self.groups[name]
            self._memo[name] = (resampled_means(T, idx), resampled_means(S, idx))
        return self._memo[name]

    def front(self, names, idx: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The front of the union of groups ``names`` at strokes ``s`` per resample."""
        key = ("front", *names)
        if idx is not self._idx or key not in self._memo:
            parts = [self.means(n, idx) for n in names]
            self._memo[key] = (np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts]))
        T, S = self._memo[key]
        return front_at(T, S, s)


def finite(x) -> bool:
    """A number that is there: not None, not NaN, not infinite."""
    return x is not None and bool(np.isfinite(x))


def estimate(statistic: Callable[[np.ndarray], np.ndarray], n_seeds: int) -> dict:
    """``{"value", "ci": [lo, hi]}`` of a seed statistic (value on all seeds); the
    bounds are None where there is no interval (one seed, or an undefined statistic)."""
    value = float(statistic(np.arange(n_seeds)[None, :])[0])
    lo, hi = seed_interval(statistic, n_seeds)
    return {"value": value if np.isfinite(value) else None,
            "ci": [lo if np.isfinite(lo) else None, hi if np.isfinite(hi) else None]}


def margin_stat(data: SeedData, candidate: str, front_names, setting: int = 0) -> Callable:
    """Margin of setting ``setting`` of group ``candidate`` over the front of ``front_names``."""
    def stat(idx):
        T, S = data.means(candidate, idx)
        f, _ = data.front(front_names, idx, S[setting])
        return f - T[setting]
    return stat


def best_margin_stat(data: SeedData, candidate: str, front_names) -> Callable:
    """The largest margin any setting of group ``candidate`` has over the front of
    ``front_names`` at its own stroke (how far the family's best setting leads it).
    A setting with less stroke than every setting of the front is compared with the
    front's least-stroke setting (:func:`front_at`: conservative)."""
    def stat(idx):
        T, S = data.means(candidate, idx)
        f, _ = data.front(front_names, idx, S)
        return np.max(f - T, axis=0)
    return stat


def best_setting(data: SeedData, candidate: str, front_names) -> tuple[int, bool]:
    """Which setting of ``candidate`` has the largest margin on all seeds, and whether
    that comparison is extrapolated (less stroke than the whole front)."""
    idx = np.arange(data.n)[None, :]
    T, S = data.means(candidate, idx)
    f, extrapolated = data.front(front_names, idx, S)
    c = int(np.argmax((f - T)[:, 0]))
    return c, bool(extrapolated[c, 0])


def gap_share_stat(data: SeedData, candidate: str, base_names, limit: str, setting: int | None = 0) -> Callable:
    """The share of the distance from the front of ``base_names`` down to the
    ``limit``'s front that setting ``setting`` of ``candidate`` closes at its own stroke:
    ``(base - T) / (base - limit)``; ``setting=None``: the largest over its settings."""
    def stat(idx):
        T, S = data.means(candidate, idx)
        if setting is not None:
            T, S = T[setting:setting + 1], S[setting:setting + 1]
        base, _ = data.front(base_names, idx, S)
        lim, _ = data.front((limit,), idx, S)
        gap = base - lim
        with np.errstate(divide="ignore", invalid="ignore"):
            shares = np.where(gap > 0.0, (base - T) / gap, np.nan)
        if setting is not None:
            return shares[0]
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            return np.nanmax(shares, axis=0)
    return stat

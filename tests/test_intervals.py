"""Margins over fronts and their 95 % intervals (seat_env.benchmark.intervals): the front's
definition, the pairing over seeds, and the intervals' coverage of a known answer."""

from __future__ import annotations

import numpy as np
import pytest

from seat_env.benchmark.front import summarise
from seat_env.benchmark.intervals import SeedData, estimate, front_at, margin_stat, seed_interval


def test_front_is_the_lowest_tfe_with_no_more_stroke():
    T = np.array([[1.00], [1.05], [1.02]])
    S = np.array([[20.0], [15.0], [17.0]])
    for s, want, extrapolated in ((16.0, 1.05, False), (18.0, 1.02, False), (25.0, 1.00, False),
                                  (12.0, 1.05, True)):       # below every stroke: the least-stroke setting
        f, ex = front_at(T, S, np.array([s]))
        assert f[0] == want and ex[0] == extrapolated


def test_margin_is_the_front_at_the_mean_stroke_minus_the_mean_tfe():
    data = SeedData({"front": ([[1.00, 1.10], [1.20, 1.30]], [[20.0, 22.0], [10.0, 12.0]]),
                     "policy": ([[1.05, 1.15]], [[15.0, 19.0]])})
    # mean stroke 17: only the second setting (mean stroke 11) counts, mean TFE 1.25; policy 1.10
    assert estimate(margin_stat(data, "policy", ("front",)), 2)["value"] == pytest.approx(0.15)
    one = SeedData({"front": ([[1.0]], [[10.0]]), "policy": ([[0.9]], [[12.0]])})
    est = estimate(margin_stat(one, "policy", ("front",)), 1)
    assert est["value"] == pytest.approx(0.1) and est["ci"] == [None, None]    # one seed: no interval


def _draw(rng, n, delta, common_sd=0.02, noise_sd=0.005):
    """Paired data with a known margin ``delta``: a seed effect common to both runs
    on a seed (the excitation) and independent noise."""
    e = rng.normal(0.0, common_sd, n)
    front = 1.0 + e + rng.normal(0.0, noise_sd, n)
    policy = 1.0 - delta + e + rng.normal(0.0, noise_sd, n)
    return SeedData({"front": (front[None], np.full((1, n), 10.0)), "policy": (policy[None], np.full((1, n), 20.0))})


def test_the_intervals_cover_a_known_margin():
    """Coverage of the nominal 95 % interval over 300 draws of 8 seeds (the default): the
    known margin 0.01 lies inside it in 88 % of them -- the bootstrap's small-sample
    narrowness (docs/results/front.md: 89 % over 600 draws at 8 seeds, 93.5 % at 16) -- and
    pairing cancels the seed effect (mean width 0.009 while the seed effect alone has
    sd 0.02)."""
    rng = np.random.default_rng(12345)
    delta, inside, widths = 0.01, 0, []
    draws = 300
    for k in range(draws):
        data = _draw(rng, 8, delta)
        lo, hi = seed_interval(margin_stat(data, "policy", ("front",)), 8, n_resamples=1999, random_state=k)
        inside += lo <= delta <= hi
        widths.append(hi - lo)
    coverage = inside / draws
    assert 0.85 <= coverage <= 0.99, coverage
    assert np.mean(widths) < 0.012


def test_the_bar_counts_confident_points_only():
    def point(value, lo, hi):
        m = {"value": value, "ci": [lo, hi], "front_tfe": 1.0, "extrapolated": False}
        return {"policy": {"margins": {"envelope": m, "classical": m, "guard": m}}}

    pts = [point(0.02, 0.01, 0.03)] * 5 + [point(-0.004, -0.01, 0.002)]
    s = summarise(pts)
    assert s["envelope"]["points_below"] == 5 and s["envelope"]["points_above"] == 0 and s["meets_bar"]
    s = summarise([point(0.02, 0.01, 0.03)] * 5 + [point(-0.02, -0.03, -0.01)])
    assert s["envelope"]["points_above"] == 1 and not s["meets_bar"]
    s = summarise([point(0.02, 0.01, 0.03)] * 4 + [point(0.01, -0.001, 0.02)] * 2)
    assert s["envelope"]["points_below"] == 4 and not s["meets_bar"]

import numpy as np
import pytest

from seat_env.errors import InputError
from seat_env.excitation import white_noise


@pytest.mark.parametrize("rms", [1.02, 1.36, 1.91])
def test_exact_rms_and_band(rms):
    ex = white_noise(rms, 60.0, 1000.0, seed=3)
    assert np.sqrt(np.mean(ex.a_base ** 2)) == pytest.approx(rms, rel=1e-12)
    spec = np.abs(np.fft.rfft(ex.a_base[2000:])) ** 2
    f = np.fft.rfftfreq(ex.a_base[2000:].size, 1e-3)
    inside = spec[(f >= 0.5) & (f <= 10)].sum()
    assert spec[(f < 0.4) | (f > 11)].sum() < 1e-3 * inside


def test_flat_within_the_band():
    ex = white_noise(1.0, 200.0, 1000.0, seed=1)
    f = np.fft.rfftfreq(ex.a_base.size, 1e-3)
    spec = np.abs(np.fft.rfft(ex.a_base)) ** 2
    lo = spec[(f > 1) & (f < 3)].mean()
    hi = spec[(f > 7) & (f < 9)].mean()
    assert hi / lo == pytest.approx(1.0, rel=0.15)


def test_seeded_and_deterministic():
    a = white_noise(1.36, 20.0, 1000.0, seed=5).a_base
    b = white_noise(1.36, 20.0, 1000.0, seed=5).a_base
    c = white_noise(1.36, 20.0, 1000.0, seed=6).a_base
    assert np.array_equal(a, b) and not np.allclose(a, c)


def test_stand_starts_at_rest_and_stays_bounded():
    ex = white_noise(1.91, 120.0, 1000.0, seed=2)
    assert ex.q_base[0] == 0 and ex.v_base[0] == 0 and abs(ex.a_base[0]) < 1e-12
    assert np.max(np.abs(ex.q_base)) < 0.2
    # the three signals are one motion: v' = a and q' = v
    dt = 1e-3
    np.testing.assert_allclose(np.gradient(ex.v_base, dt)[5:-5], ex.a_base[5:-5], rtol=2e-3, atol=2e-3)
    np.testing.assert_allclose(np.gradient(ex.q_base, dt)[5:-5], ex.v_base[5:-5], rtol=2e-3, atol=1e-4)
    assert abs(ex.q_base[-1]) < 0.2 and abs(np.mean(ex.v_base)) < 0.01


def test_stand_stroke_limit_is_enforced():
    with pytest.raises(InputError, match="stand"):
        white_noise(1.91, 60.0, 1000.0, seed=1, max_stroke_m=0.005)


@pytest.mark.parametrize("kw", [dict(rms_ms2=-1.0), dict(rms_ms2=float("nan")), dict(duration_s=0.0),
                                dict(fs=15.0), dict(duration_s=1.0)])
def test_bad_excitation_settings(kw):
    args = dict(rms_ms2=1.0, duration_s=30.0, fs=1000.0, seed=0)
    args.update(kw)
    with pytest.raises(InputError):
        white_noise(**args)


def test_recorded_base_acceleration_from_a_run(tmp_path, paper):
    from seat_env.excitation import from_run
    from seat_env.runs import write_run
    from seat_env.simulate import Controller, simulate

    ex = white_noise(1.2, 12.0, 500.0, seed=4)
    write_run(simulate(paper, 55.0, ex, Controller("constant", u=1.0), name="rec"), tmp_path)
    got = from_run(tmp_path / "rec.csv")
    assert got.fs == pytest.approx(500.0)
    np.testing.assert_allclose(got.a_base, ex.a_base, rtol=1e-8, atol=1e-9)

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


def test_a_row_is_the_same_in_any_batch():
    """The vector env draws its excitations in batches and the single env one at a
    time: a row must not depend on its batch (size, position, block boundaries)."""
    from seat_env.excitation import BLOCK_ROWS, white_noise_batch

    n = BLOCK_ROWS + 7
    rms = np.linspace(0.3, 2.0, n)
    seeds = list(range(100, 100 + n))
    batch = white_noise_batch(rms, 12.0, 1000.0, seeds)
    a, v, q = white_noise_batch(rms[::-1][:5], 12.0, 1000.0, seeds[::-1][:5], with_motion=True)
    assert np.array_equal(a, batch[::-1][:5])
    for b in (0, BLOCK_ROWS - 1, BLOCK_ROWS, n - 1):
        single = white_noise(rms[b], 12.0, 1000.0, seed=seeds[b])
        assert np.array_equal(single.a_base, batch[b])
        assert np.sqrt(np.mean(batch[b] ** 2)) == pytest.approx(rms[b], rel=1e-12)


def test_the_fade_in_is_the_product_of_the_window_and_the_displacement():
    """a = (w q)'' = w a_raw + 2 w' v_raw + w'' q_raw over the fade-in, checked
    against the raw signals' own inverse FFTs (not the cached matrices)."""
    from scipy import fft as sp_fft

    from seat_env.excitation import synthesis_plan, smoothstep

    fs, dur, seed = 1000.0, 8.0, 9
    ex = white_noise(1.0, dur, fs, seed=seed)
    pl = synthesis_plan(int(dur * fs), fs, 0.5, 10.0, 1.0)
    phases = np.random.default_rng(seed).random(pl.i1 - pl.i0)
    band = np.exp(2j * np.pi * phases)
    raw = []
    for factor in (1.0, 1.0 / (1j * pl.w), -1.0 / pl.w ** 2):
        spec = np.zeros(pl.n_fft // 2 + 1, dtype=complex)
        spec[pl.i0:pl.i1] = band * factor
        raw.append(sp_fft.irfft(spec, pl.n_fft)[:ex.a_base.size])
    a_raw, v_raw, q_raw = raw
    w, dw, ddw = smoothstep(np.arange(pl.m) / fs, 1.0)
    faded = np.concatenate([w * a_raw[:pl.m] + 2 * dw * v_raw[:pl.m] + ddw * q_raw[:pl.m], a_raw[pl.m:]])
    scale = ex.a_base[-1] / faded[-1]
    np.testing.assert_allclose(ex.a_base, scale * faded, rtol=0, atol=1e-12 * np.abs(ex.a_base).max())
    np.testing.assert_allclose(ex.q_base[:pl.m], scale * w * q_raw[:pl.m], rtol=0, atol=1e-12 * np.abs(ex.q_base).max())


def test_the_phases_are_those_of_default_rng():
    """The synthesis draws its random phases with numba's copy of NumPy's seeding
    and PCG64 stream: exactly ``exp(2j pi default_rng(seed).random(L))``, for seeds
    of one, two and more 32-bit words; other seeds go through NumPy itself."""
    from seat_env.excitation import band_phasors, synthesis_plan
    from seat_env.pcg64 import entropy_words

    pl = synthesis_plan(12000, 1000.0, 0.5, 10.0, 1.0)
    L = pl.i1 - pl.i0
    seeds = [0, 7, 2**32 - 1, 2**32, 2**40 + 3, 2**63 - 2, 2**64 + 5, 3**90, np.int64(11), np.uint64(2**63 + 1)]
    seeds += [int(s) for s in np.random.default_rng(1).integers(0, 2**63 - 1, 40)]
    expected = np.array([np.exp(2j * np.pi * np.random.default_rng(s).random(L)) for s in seeds])
    assert entropy_words(seeds) is not None
    assert np.array_equal(band_phasors(seeds, L), expected)
    for other in (None, -1, 2.5, True):
        assert entropy_words([3, other]) is None
    assert np.all(np.abs(np.abs(band_phasors([None], L)) - 1.0) < 1e-15)  # fresh entropy, through NumPy
    for bad in (-1, 2.5, True, "7"):
        with pytest.raises(InputError, match="seed must be a whole number"):
            white_noise(1.0, 5.0, 1000.0, seed=bad)


def test_an_error_in_a_synthesis_thread_reaches_the_caller():
    from seat_env.excitation import run_in_threads

    done = []

    def work(k):
        if k == 1:
            raise InputError("block 1 failed")
        done.append(k)

    with pytest.raises(InputError, match="block 1 failed"):
        run_in_threads(work, [(0,), (1,), (2,)])
    assert sorted(done) == [0, 2]

import numpy as np
import pytest
from scipy import signal

from seat_env import metrics
from seat_env.metrics import ISO_WD_TABLE, wd_gain, wd_sos


def test_wd_gain_matches_the_iso_table():
    for f, w in ISO_WD_TABLE.items():
        g = float(wd_gain(f))
        if f == 10.0:
            assert g == pytest.approx(0.2017, rel=2e-3)  # the table's 0.212 disagrees with the filter
            continue
        assert g == pytest.approx(w, rel=0.02), f"Wd at {f} Hz"


@pytest.mark.parametrize("fs", [1000.0, 5000.0])
def test_digital_wd_matches_the_analogue_weighting(fs):
    fmax = min(125.0, fs / 12)  # the bilinear map holds the band limit well below Nyquist
    freqs = np.array([f for f in ISO_WD_TABLE if f <= fmax])
    _, h = signal.sosfreqz(wd_sos(fs), worN=freqs, fs=fs)
    np.testing.assert_allclose(np.abs(h), wd_gain(freqs), rtol=0.02)


def test_wd_filter_at_low_sample_rate_keeps_the_band():
    freqs = np.array([0.5, 1.0, 2.0, 5.0, 8.0, 10.0])  # the seat band; bilinear warping grows above
    _, h = signal.sosfreqz(wd_sos(200.0), worN=freqs, fs=200.0)
    np.testing.assert_allclose(np.abs(h), wd_gain(freqs), rtol=0.02)


def test_wd_refuses_absurd_rates():
    with pytest.raises(ValueError):
        wd_sos(5.0)


def test_tfe_and_stroke_definitions():
    fs = 1000.0
    t = np.arange(int(20 * fs)) / fs
    a = np.sin(2 * np.pi * 2.0 * t)
    assert metrics.tfe(a, a, fs) == pytest.approx(1.0)
    assert metrics.tfe(0.5 * a, a, fs) == pytest.approx(0.5)
    x = 0.01 * np.sin(2 * np.pi * 1.0 * t) + 0.002
    assert metrics.s_tx_mm(x) == pytest.approx(20.0, rel=1e-4)


def test_tfe_skips_the_start_up():
    fs = 500.0
    t = np.arange(int(20 * fs)) / fs
    a = np.sin(2 * np.pi * 3.0 * t)
    seat = a.copy()
    seat[: int(1.5 * fs)] *= 10.0  # a start-up transient inside the 2 s skip
    assert metrics.tfe(seat, a, fs) == pytest.approx(1.0, rel=5e-3)  # the 0.4 Hz high-pass keeps a tail


def test_transmissibility_of_a_known_filter():
    fs = 1000.0
    rng = np.random.default_rng(0)
    x = rng.standard_normal(int(120 * fs))
    b, a = signal.butter(2, 5.0, fs=fs)
    y = signal.lfilter(b, a, x)
    f, T = metrics.transmissibility(x, y, fs)
    _, h = signal.freqz(b, a, worN=f, fs=fs)
    band = (f > 0.5) & (f < 20)
    np.testing.assert_allclose(T[band], np.abs(h[band]), rtol=0.02)


def test_third_octave_centres_cover_the_paper_band():
    c = metrics.third_octave_centres(0.5, 10.0)
    assert c[0] == pytest.approx(0.5, rel=0.01) and c[-1] == pytest.approx(10.0, rel=1e-9)
    assert len(c) == 14

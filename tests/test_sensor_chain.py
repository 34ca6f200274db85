"""The measurement-chain model (seat_env.sensor_chain): its responses, its inverse, the
sensors file and its refusals, and ``replay --sensors``."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import one_line_refusal, run_cli, run_main
from seat_env.errors import InputError
from seat_env.sensor_chain import (ChannelChain, SensorChain, apply_dynamics, chain_from_mapping, fractional_delay,
                                   read_sensors, write_sensors)

FS = 1000.0


def _band_limited(n: int, lo: float, hi: float, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    X = np.fft.rfft(rng.normal(size=n))
    f = np.fft.rfftfreq(n, 1 / FS)
    X[(f < lo) | (f > hi)] = 0.0
    return np.fft.irfft(X, n)


@pytest.mark.parametrize("d", [3.3, 0.5, -2.7, 6.0, 0.0])
def test_fractional_delay_is_the_band_limited_delay(d):
    n = 20000
    x = _band_limited(n, 0.5, 0.3 * FS)
    f = np.fft.rfftfreq(n, 1 / FS)
    exact = np.fft.irfft(np.fft.rfft(x) * np.exp(-2j * np.pi * f * d / FS), n)
    inner = slice(200, n - 200)
    assert np.max(np.abs(fractional_delay(x, d)[inner] - exact[inner])) < 2e-4 * np.std(x)


@pytest.mark.parametrize("chain", [ChannelChain(highpass_hz=0.8), ChannelChain(lowpass_hz=40.0, lowpass_order=4),
                                   ChannelChain(gain=0.9, skew_s=0.0043, highpass_hz=0.3, lowpass_hz=25.0,
                                                lowpass_order=2)])
def test_response_is_what_apply_does(chain):
    """The impulse response of the time-domain chain has the frequency response ``response``."""
    n = 1 << 15
    imp = np.zeros(n)
    imp[1000] = 1.0
    h = chain.apply(imp, FS)
    f = np.fft.rfftfreq(n, 1 / FS)
    H = np.fft.rfft(h) * np.exp(2j * np.pi * f * 1000 / FS)
    band = (f > 0.2) & (f < 0.3 * FS)
    np.testing.assert_allclose(H[band], chain.response(f[band], FS), atol=2e-4)
    np.testing.assert_allclose(apply_dynamics(imp, FS, chain), h)


def test_filter_response_matches_scipy_sections():
    from scipy.signal import sosfreqz

    f = np.linspace(0.1, 200.0, 400)
    for c in (ChannelChain(highpass_hz=2.0, lowpass_hz=70.0, lowpass_order=3), ChannelChain(lowpass_hz=9.0)):
        H = np.ones(f.size, complex)
        for sos in c.filter_sos(500.0):
            H *= sosfreqz(sos, worN=f, fs=500.0)[1]
        np.testing.assert_allclose(c.filter_response(f, 500.0), H, atol=1e-12)


@pytest.mark.parametrize("chain", [ChannelChain(gain=0.92), ChannelChain(skew_s=-0.006),
                                   ChannelChain(lowpass_hz=40.0, lowpass_order=4), ChannelChain(highpass_hz=0.8),
                                   ChannelChain(offset=0.05, drift_per_s=1e-3)])
def test_invert_recovers_the_true_signal_in_band(chain):
    n = 40000
    x = _band_limited(n, 0.5, 10.0, seed=1)
    back = chain.invert(chain.apply(x, FS), FS)
    inner = slice(3000, n - 500)
    assert np.std(back[inner] - x[inner]) < 0.02 * np.std(x)


def test_sensors_file_round_trips_exactly(tmp_path):
    chain = SensorChain(a_seat=ChannelChain(gain=0.9200782377667461, skew_s=1e-05),
                        a_base=ChannelChain(lowpass_hz=40.000001, lowpass_order=4, offset=-0.0123))
    p = write_sensors(tmp_path / "s.yaml", chain, "a header\nsecond line", {"a_seat": {"gain": "90 % 0.91-0.93"}})
    text = p.read_text()
    assert text.startswith("# a header\n# second line\nschema: seat-env/sensors/1\n")
    assert "gain: 0.9200782377667461  # 90 % 0.91-0.93" in text and "x_rel: {}" in text
    assert read_sensors(p) == chain
    assert chain_from_mapping({"a_seat": {"gain": "1e-1"}}).a_seat.gain == 0.1     # YAML 1.1 reads 1e-1 as text


@pytest.mark.parametrize("text, needle", [
    ("a_sat: {gain: 0.9}\n", "unknown channel 'a_sat'"),
    ("a_seat: {gian: 0.9}\n", "a_seat: unknown key 'gian'"),
    ("a_seat: {gain: abc}\n", "a_seat.gain: 'abc' is not a number"),
    ("a_seat: {gain: 0}\n", "a_seat.gain: 0 is outside"),
    ("a_base: {skew_s: 6}\n", "a_base.skew_s: 6 s is beyond"),
    ("x_rel: {lowpass_order: 2}\n", "x_rel.lowpass_order: given without lowpass_hz"),
    ("x_rel: {lowpass_hz: 30, lowpass_order: 5}\n", "x_rel.lowpass_order: expected 1, 2, 3 or 4"),
    ("a_seat: [1, 2]\n", "a_seat: expected a mapping"),
    ("- a_seat\n", "expected a mapping of channels"),
    ("schema: seat-env/sensors/9\n", "schema"),
    ("a_seat: {gain: .nan}\n", "not finite"),
    ("", "empty sensors file"),
])
def test_bad_sensors_files_are_refused_in_one_line(tmp_path, text, needle):
    p = tmp_path / "bad.yaml"
    p.write_text(text)
    one_line_refusal(read_sensors, p, needle)


def test_a_corner_above_the_runs_nyquist_is_refused():
    with pytest.raises(InputError, match="lowpass_hz: 300 Hz is not below 0.45 x"):
        ChannelChain(lowpass_hz=300.0).apply(np.zeros(100), 500.0)
    with pytest.raises(InputError, match=r"s.yaml: a_seat.lowpass_hz: 300 Hz is not below 0.45 x the run's sample rate"):
        SensorChain(a_seat=ChannelChain(lowpass_hz=300.0)).check_rate(500.0, "s.yaml")
    SensorChain(a_seat=ChannelChain(lowpass_hz=300.0)).check_rate(1000.0, "s.yaml")


def test_replay_through_a_sensors_file(tmp_path, paper, capsys):
    """``replay --sensors`` records the model as the stand's chain would: the seat channel
    through its gain, the base column as recorded (in this process); a bad sensors file is
    refused by the console script in one line with exit code 2 (a new process)."""
    from seat_env.excitation import white_noise
    from seat_env.runs import read_run, write_run
    from seat_env.simulate import Controller, simulate

    run = simulate(paper, 55.0, white_noise(1.2, 12.0, 500.0, seed=3), Controller("skyhook"), name="r")
    run.extra = {}
    write_run(run, tmp_path / "in")
    write_sensors(tmp_path / "s.yaml", SensorChain(a_seat=ChannelChain(gain=0.9)))
    plain = run_main(capsys, "replay", str(tmp_path / "in" / "r.csv"), "--out", str(tmp_path / "a"))
    chained = run_main(capsys, "replay", str(tmp_path / "in" / "r.csv"), "--out", str(tmp_path / "b"),
                       "--sensors", str(tmp_path / "s.yaml"))
    assert plain.returncode == 0 and chained.returncode == 0, chained.stderr
    a, b = read_run(tmp_path / "a" / "r"), read_run(tmp_path / "b" / "r")
    np.testing.assert_allclose(b.a_seat, 0.9 * a.a_seat, rtol=1e-8, atol=1e-9)
    np.testing.assert_allclose(b.a_base, a.a_base)
    np.testing.assert_allclose(b.x_rel, a.x_rel)
    (tmp_path / "bad.yaml").write_text("a_seat: {gain: -1}\n")
    bad = run_cli("replay", str(tmp_path / "in" / "r.csv"), "--out", str(tmp_path / "c"),
                  "--sensors", str(tmp_path / "bad.yaml"))
    err = bad.stderr.strip().splitlines()
    assert bad.returncode == 2 and len(err) == 1 and "bad.yaml: a_seat.gain" in err[0], bad.stderr
    assert not (tmp_path / "c").exists()

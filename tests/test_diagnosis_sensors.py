"""Blind proof of the measurement-chain diagnosis: one fault per channel (a gain, a
time skew, AC coupling, a low-pass) and a sensor fault together with a plant effect.

The runs are the blind tests' (tests/test_diagnosis_blind.py: four fit and two
held-out runs, sensor noise drawn per run), 30 s each at 500 Hz or 1 kHz. The
fault is applied here by a small simulator of a faulty chain written for these
tests, independent of :mod:`seat_env.sensor_chain`: the *analog* filter (a
first-order high-pass ``s / (s + w_c)``, a Butterworth low-pass from its
analog poles) and the delay multiply the zero-padded spectrum of the whole
record, which is the continuous-time filter acting on the band-limited signal
(the project discretises by the bilinear transform and delays by a windowed
sinc). The noise is added after the fault, as a stand's sensors add it. The
tool is told nothing; it must name the channel, say what is wrong with it,
put nothing into the plant, and explain the gap completely. The draws are
seeded here; a plant effect is redrawn while its own noise-free gap is below
the blind tests' threshold.
"""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import numpy as np
import pytest

from seat_env.diagnosis import fit, run_diagnosis
from seat_env.diagnosis.words import group_delay_ms
from seat_env.excitation import white_noise
from seat_env.presets import load_params
from seat_env.plant.effects import apply_effects
from seat_env.runs import RunWarning, read_runs, write_run
from seat_env.sensor_chain import read_sensors
from seat_env.simulate import Controller, simulate

from test_diagnosis_blind import FIT_DESIGN, HOLD_DESIGN, MIN_EFFECT_DB, effect_profile

DURATION_S = 30.0
SEEDS = {"seat_ac": 92001, "base_lowpass": 92002, "x_gain": 92003, "seat_skew": 92004, "base_lowpass_and_delay": 92005}


# ------------------------------------------------------------------ an independent faulty chain

def analog_response(fault: dict, f: np.ndarray) -> np.ndarray:
    """The continuous-time response of a fault at ``f`` Hz."""
    s = 2j * np.pi * f
    if "gain" in fault:
        return np.full(f.shape, fault["gain"], dtype=complex)
    if "skew_s" in fault:
        return np.exp(-s * fault["skew_s"])
    if "highpass_hz" in fault:
        wc = 2 * np.pi * fault["highpass_hz"]
        return s / (s + wc)
    n, wc = fault["lowpass_order"], 2 * np.pi * fault["lowpass_hz"]
    H = np.ones(f.shape, dtype=complex)
    for k in range(n):
        p = wc * np.exp(1j * np.pi * (2 * k + n + 1) / (2 * n))
        H = H * (-p) / (s - p)
    return H


def through_fault(x: np.ndarray, fs: float, fault: dict) -> np.ndarray:
    """``x`` through the fault: its zero-padded spectrum times the analog response (a padding
    of 20 time constants of the slowest pole, so the tail does not wrap)."""
    pad = int(fs * 20.0 / (2 * np.pi * fault.get("highpass_hz", 1.0)))
    nfft = 1 << int(math.ceil(math.log2(x.size + pad)))
    f = np.fft.rfftfreq(nfft, 1 / fs)
    return np.fft.irfft(np.fft.rfft(x, nfft) * analog_response(fault, f), nfft)[:x.size]


def draw_fault(case: str, rng: np.random.Generator) -> tuple[str, dict]:
    if case == "seat_ac":
        return "a_seat", {"highpass_hz": float(rng.uniform(0.3, 1.2))}
    if case in ("base_lowpass", "base_lowpass_and_delay"):
        return "a_base", {"lowpass_hz": float(rng.uniform(25.0, 60.0)), "lowpass_order": int(rng.integers(2, 5))}
    if case == "x_gain":
        return "x_rel", {"gain": float(rng.choice([rng.uniform(0.85, 0.95), rng.uniform(1.05, 1.15)]))}
    return "a_seat", {"skew_s": float(rng.uniform(0.003, 0.008))}


# ------------------------------------------------------------------ the cases

def _runs(truth, rng, fs) -> dict:
    out = {}
    for sub, design in (("fit", FIT_DESIGN), ("hold", HOLD_DESIGN)):
        out[sub] = []
        for i, (kind, u, load, rms) in enumerate(design):
            ctrl = Controller("constant", u=u) if kind == "constant" else Controller("skyhook")
            exc = white_noise(rms, DURATION_S, fs, seed=int(rng.integers(2 ** 31)))
            out[sub].append(simulate(truth, load, exc, ctrl, name=f"{sub}-{i}"))
    return out


def _truth(case: str, rng, nominal):
    if not case.endswith("_and_delay"):
        return nominal, {}
    delay = float(math.exp(rng.uniform(math.log(0.02), math.log(0.12))))
    return apply_effects(nominal, {"control_delay": {"delay_s": delay}}), {"delay_s": delay}


def sensor_case(case: str, tmp_path: Path):
    rng = np.random.default_rng(SEEDS[case])
    nominal = load_params("paper")
    fs = float(rng.choice([500.0, 1000.0]))
    channel, fault = draw_fault(case, rng)
    for _ in range(30):
        truth, effect = _truth(case, rng, nominal)
        runs = _runs(truth, rng, fs)
        if not effect or effect_profile(nominal, runs["fit"])[1] >= MIN_EFFECT_DB:
            break
    for sub, lst in runs.items():
        for run in lst:
            n = run.t.size
            setattr(run, channel, through_fault(np.asarray(getattr(run, channel)), fs, fault))
            run.a_seat = run.a_seat + rng.normal(0.0, rng.uniform(0.03, 0.08), n) + rng.uniform(-0.05, 0.05)
            run.x_rel = run.x_rel + rng.normal(0.0, rng.uniform(5e-5, 2e-4), n)
            run.extra = {}
            write_run(run, tmp_path / sub)
    res = run_diagnosis(tmp_path / "fit", holdout=tmp_path / "hold", progress=False, budget=fit.QUICK,
                        export_sensors=tmp_path / "sensors.yaml", export_plant=tmp_path / "plant.yaml")
    v = res["verdict"]
    info = (f"{case}: {channel} {fault}, effect {effect}, fs {fs:g}: {res['line']} | components "
            f"{[(c['kind'], c['name'], c['params']) for c in v['components']]} | sensors {res['sensors']['identity']}")
    print(info)
    return res, channel, fault, effect, info


def _delay_ms(params: dict) -> float:
    if "skew_s" in params:
        return 1e3 * params["skew_s"]
    return group_delay_ms(params["lowpass_hz"], int(params.get("lowpass_order", 1)))


def check_fault(comp: dict, fault: dict, info: str) -> None:
    p = comp["params"]
    if "gain" in fault:
        assert abs(p["gain"] / fault["gain"] - 1.0) < 0.01, info
    elif "highpass_hz" in fault:
        assert abs(p["highpass_hz"] / fault["highpass_hz"] - 1.0) < 0.1, info
    else:                       # a skew or a low-pass: the same delay in the band
        assert "skew_s" in p or "lowpass_hz" in p, info
        assert abs(_delay_ms(p) - _delay_ms(fault)) < max(0.5, 0.1 * _delay_ms(fault)), info


#: ``base_lowpass`` runs in ``make test-slow`` only: its channel, term and checks are those of
#: :func:`test_sensor_fault_and_a_control_delay` (a low-pass on the base, fitted, judged, inverted
#: for the plant's input), and the verdict it asserts beside them (complete, nothing for the plant)
#: is the other three cases'.
@pytest.mark.parametrize("case", ["seat_ac", pytest.param("base_lowpass", marks=pytest.mark.slow), "x_gain",
                                  "seat_skew"])
def test_names_the_faulty_channel(case, tmp_path):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res, channel, fault, _, info = sensor_case(case, tmp_path)
    v = res["verdict"]
    assert [(c["kind"], c["name"]) for c in v["components"]] == [("sensor", channel)], info
    assert v["effect"] == f"sensor:{channel}" and v["explained"] == "complete", info
    comp = v["components"][0]
    check_fault(comp, fault, info)
    for key, (lo, hi) in comp["params_interval"].items():
        assert lo <= comp["params"][key] <= hi, info
    assert channel in comp["advice"] and ": check " in comp["advice"], info
    assert "fault of the measurement chain" in res["line"] and "nothing is left for the plant" in res["line"], info
    # the runs' sanity check warned of the identity, and the diagnosis fitted what it saw
    assert any(issubclass(w.category, RunWarning) and "kinematic identity" in str(w.message) for w in caught), info
    # the exported chain is the reported one; the exported plant is the nominal plant
    chain = read_sensors(tmp_path / "sensors.yaml")
    assert chain.faulty() == [channel]
    assert load_params(tmp_path / "plant.yaml") == load_params("paper")
    assert "sensor" not in (tmp_path / "plant.yaml").read_text().split("# fitted values")[-1]


def test_sensor_fault_and_a_control_delay(tmp_path):
    """A low-pass on the base channel (a delay of the record only) and a control delay (of the
    closed loop): the first is the sensor's, the second the plant's, each with its size."""
    res, channel, fault, effect, info = sensor_case("base_lowpass_and_delay", tmp_path)
    v = res["verdict"]
    kinds = [(c["kind"], c["name"]) for c in v["components"]]
    assert kinds[0] == ("sensor", channel) and ("effect", "control_delay") in kinds, info
    assert not [k for k in kinds[1:] if k[0] == "sensor"], info
    check_fault(v["components"][0], fault, info)
    delay = next(c for c in v["components"] if c["name"] == "control_delay")["params"]["delay_s"]
    assert abs(delay / effect["delay_s"] - 1.0) < 0.25, info
    assert v["effect"] == "control_delay" and v["shrink"] >= 0.5, info
    plant = load_params(tmp_path / "plant.yaml")
    assert abs(plant.delay_s - delay) < 1e-4 and read_sensors(tmp_path / "sensors.yaml").faulty() == [channel]


def test_noisy_low_intensity_runs_get_no_identity_warning(tmp_path, paper):
    """Runs at a third of the paper's lowest intensity with the noisiest sensors of the blind
    tests keep the identity within their noise: no warning (the old fixed threshold flagged
    such runs' 35 % residual)."""
    rng = np.random.default_rng(5)
    for i, (kind, load) in enumerate([("constant", 55.0), ("skyhook", 90.0), ("skyhook", 55.0)]):
        ctrl = Controller("constant", u=1.0) if kind == "constant" else Controller("skyhook")
        run = simulate(paper, load, white_noise(0.3, 40.0, 1000.0, seed=700 + i), ctrl, name=f"low{i}")
        n = run.t.size
        run.a_seat = run.a_seat + rng.normal(0.0, 0.08, n) + 0.05
        run.x_rel = run.x_rel + rng.normal(0.0, 2e-4, n)
        run.extra = {}
        write_run(run, tmp_path)
    with warnings.catch_warnings():
        warnings.filterwarnings("error", category=RunWarning, message=".*kinematic identity")
        assert len(read_runs(tmp_path)) == 3

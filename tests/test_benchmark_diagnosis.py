"""``seat-env benchmark diagnosis``: its draws, its own faulty-chain simulator, its scoring
and its summary (the measured rates are in docs/diagnosis-benchmark.md)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from conftest import run_cli
from seat_env.diagnosis import benchmark as bd
from seat_env.sensor_chain import ChannelChain


def test_draws_are_seeded_and_cover_every_kind():
    a = [bd.draw_case(i, 7) for i in range(200)]
    assert a == [bd.draw_case(i, 7) for i in range(200)]
    assert a != [bd.draw_case(i, 8) for i in range(200)]
    kinds = {c["kind"] for c in a}
    assert kinds == set(bd.KINDS)
    pairs = {tuple(c["pair"]) for c in a if c["kind"] == "compound"}
    assert pairs == set(bd.COMPOUND_PAIRS)


def test_part_draws_stay_in_their_documented_ranges():
    from seat_env.diagnosis.candidates import CALIBRATION_KEYS
    from seat_env.presets import load_params
    from seat_env.plant.effects import EFFECTS

    rng = np.random.default_rng(0)
    nominal = load_params("paper")
    for _ in range(200):
        e = bd.draw_effect(rng)
        for k, v in e["params"].items():
            p = EFFECTS[e["name"]].param(k)
            assert p.low <= v <= p.high, (k, v)
        c = bd.draw_calibration(rng, nominal)
        lo, hi, _ = CALIBRATION_KEYS[c["name"]]
        assert lo <= c["factor"] <= hi and max(c["factor"], 1 / c["factor"]) > 1.2
        s = bd.draw_sensor(rng, 500.0)
        assert s["name"] in bd.SENSOR_CHANNELS
        g = s["params"].get("gain")
        assert g is None or 0.8 <= g <= 0.95 or 1.05 <= g <= 1.2
        assert s["params"].get("lowpass_hz", 0.0) <= 0.35 * 500.0


@pytest.mark.parametrize("params", [{"highpass_hz": 0.8}, {"lowpass_hz": 40.0, "lowpass_order": 4},
                                    {"lowpass_hz": 20.0, "lowpass_order": 1}, {"skew_s": -0.0061}, {"gain": 1.1}])
def test_the_benchmarks_faults_are_its_own_and_match_the_chain_model(params):
    """The benchmark applies faults with its own filters (first-order hold, exact delay); in the
    band they agree with the chain model's responses, so a fitted chain can match them."""
    fs, n = 1000.0, 1 << 15
    imp = np.zeros(n)
    imp[2000] = 1.0
    h = bd.apply_fault(imp, fs, {"params": params})
    f = np.fft.rfftfreq(n, 1 / fs)
    H = np.fft.rfft(h) * np.exp(2j * np.pi * f * 2000 / fs)
    band = (f > 0.4) & (f < 20.0)
    ref = ChannelChain(**params).response(f[band], fs)
    assert np.max(np.abs(H[band] / ref - 1.0)) < 1e-2


def test_scoring():
    truth = [{"kind": "effect", "name": "control_delay", "params": {"delay_s": 0.04}}]
    good = [{"kind": "effect", "name": "control_delay", "params": {"delay_s": 0.041},
             "params_interval": {"delay_s": [0.039, 0.043]}}]
    s = bd.score(truth, good, "complete", "effect")
    assert s["exact"] and s["all_parts"] and not s["complete_wrong"]
    assert s["errors"][0]["rel_error"] == pytest.approx(0.025) and s["covered"][0]["inside"]
    wrong = [{"kind": "sensor", "name": "a_base", "params": {"skew_s": 0.01}}]
    s = bd.score(truth, wrong, "complete", "effect")
    assert not s["exact"] and not s["all_parts"] and s["complete_wrong"] and s["primary"] == "sensor:a_base"
    # a low-pass answered as a skew compares by its delay in the band
    lp = [{"kind": "sensor", "name": "a_base", "params": {"lowpass_hz": 40.0, "lowpass_order": 4}}]
    s = bd.score(lp, [{"kind": "sensor", "name": "a_base", "params": {"skew_s": 0.0104}}], "complete", "sensor")
    assert s["exact"] and s["errors"][0]["key"] == "delay_ms" and s["errors"][0]["rel_error"] < 0.01
    s = bd.score([], [], "none", "none")
    assert s["exact"] and not s["answer_causes"]


def test_summary_counts_and_formats():
    def case(kind, truth, answer, explained="complete"):
        return {"kind": kind, "truth_causes": truth, "answer_causes": answer, "exact": truth == answer,
                "all_parts": set(truth) <= set(answer),
                "complete_wrong": explained == "complete" and bool(set(answer) - set(truth)),
                "explained": explained, "shrink": 0.9, "time_s": 10.0, "cpu_s": 8.0, "errors": [], "covered": [],
                "truth": [{"kind": "sensor", "name": "a_seat", "fault": "gain"}] if kind == "sensor" else []}
    rs = [case("effect", ["effect:stiction"], ["effect:stiction"]), case("sensor", ["sensor:a_seat"], ["sensor:a_base"]),
          case("none", [], []), case("none", [], ["calibration:x_stop"], "partly"),
          case("compound", ["effect:free_play", "calibration:m_frame"], ["calibration:m_frame", "effect:free_play"])]
    s = bd.summarise(rs, 50.0)
    assert s["single"] == {"n": 2, "hits": 1, "rate": 0.5}
    assert s["none_false_positive"] == {"n": 2, "hits": 1, "rate": 0.5}
    assert s["compound_both"]["rate"] == 1.0 and s["complete_with_wrong_cause"] == 1
    assert s["confusion"]["sensor:a_seat"] == {"sensor:a_base": 1}
    assert s["by_sensor_fault"] == {"gain": {"n": 1, "hits": 0, "rate": 0.0}} and s["time_s"]["cpu_median"] == 8.0
    text = bd.format_benchmark({"summary": s, "settings": {"cases": 5, "seed": 0, "duration_s": 30.0}})
    assert "single causes named exactly" in text and "confusion" in text and "CPU median 8 s" in text
    assert "    gain" in text


def test_cli_refusals(tmp_path):
    r = run_cli("benchmark", "diagnosis", "--cases", "0")
    assert r.returncode == 2 and "--cases must be at least 1" in r.stderr
    r = run_cli("benchmark", "diagnosis", "--duration", "5")
    assert r.returncode == 2 and "at least 12 s" in r.stderr


@pytest.mark.slow
def test_one_case_end_to_end(tmp_path):
    out = tmp_path / "b.json"
    r = run_cli("benchmark", "diagnosis", "--cases", "2", "--duration", "20", "--seed", "3", "--json", str(out))
    assert r.returncode == 0, r.stderr
    doc = json.loads(out.read_text())
    assert doc["schema"] == "seat-env/benchmark-diagnosis/1" and len(doc["cases"]) == 2
    assert "single causes named exactly" in r.stdout
    pytest.importorskip("jsonschema", reason="jsonschema is in the dev extra")
    from seat_env import schemas

    schemas.validate(doc, "benchmark-diagnosis")           # the full search's answer (tests/test_schemas.py: a narrow one)

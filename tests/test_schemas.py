"""The shipped JSON Schemas (``seat_env/schemas``) against real outputs of the code.

Each schema is checked as a draft 2020-12 schema, then real files and documents
the code writes are validated against it: a simulated run's sidecar, plant
files, sensors files, a diagnosis of the smallest case, benchmark and evaluate
JSON (``benchmark diagnosis`` on two small cases), the export contract of the
shipped policy, and the sweep's results writer. Documents the
code refuses are refused by the schema too, where the schema can say it. The
costlier real outputs (a full ONNX export, ``bench speed``, a Ray sweep) are
marked slow.
"""

from __future__ import annotations

import copy
import json
import math
import os
import warnings
from pathlib import Path

import pytest

from seat_env import schemas
from seat_env.cli import main

from conftest import ROOT, one_line_refusal

jsonschema = pytest.importorskip("jsonschema", reason="jsonschema is in the dev extra (pip install -e '.[dev]')")

SHIPPED = {"run-sidecar", "plant-file", "sensors-file", "diagnosis", "policy-contract", "sweep-results",
           "benchmark-paper", "benchmark-controllers", "benchmark-robustness", "benchmark-diagnosis", "bench-speed",
           "bench-accuracy", "evaluate", "benchmark-training"}


def errors(doc, name: str) -> list[str]:
    """Every place where ``doc`` breaks the schema ``name`` (empty: valid)."""
    v = jsonschema.Draft202012Validator(schemas.load(name))
    return [f"{'/'.join(map(str, e.absolute_path))}: {e.message[:200]}" for e in v.iter_errors(doc)]


def assert_valid(doc, name: str) -> None:
    found = errors(doc, name)
    assert not found, found[:5]


def as_json(doc):
    """What a reader of the written file gets (tuples as lists, int keys as strings)."""
    return json.loads(json.dumps(doc))


# ----------------------------------------------------------------------------- the schemas themselves

def test_every_format_has_a_valid_draft_2020_12_schema_shipped_in_the_package():
    assert set(schemas.names()) == SHIPPED
    for name in SHIPPED:
        s = schemas.load(name)
        assert s["$schema"] == "https://json-schema.org/draft/2020-12/schema"
        jsonschema.Draft202012Validator.check_schema(s)
        assert s["title"] and s["description"]
    with pytest.raises(Exception, match="no schema named 'nope'"):
        schemas.load("nope")


def test_validate_names_the_place_of_the_first_error():
    schemas.validate({"load_kg": 55.0, "controller": {"type": "constant", "u": 0.0}}, "run-sidecar")
    with pytest.raises(Exception, match="run-sidecar: at controller: 'u' is a required property"):
        schemas.validate({"load_kg": 55.0, "controller": {"type": "constant"}}, "run-sidecar")


def test_each_schema_is_shown_on_its_format_page():
    pages = "\n".join(p.read_text() for p in (ROOT / "docs" / "formats").glob("*.md"))
    for name in SHIPPED:
        assert f'seat_env/schemas/{name}.schema.json' in pages, name


# ----------------------------------------------------------------------------- measured runs

@pytest.fixture(scope="module")
def simulated_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("runs")
    assert main(["simulate", "--load", "55", "--controller", "skyhook", "--rms", "1.36", "--duration", "12",
                 "--seed", "3", "--out", str(out), "--name", "r"]) == 0
    return out / "r"


def test_a_simulated_runs_sidecar_and_its_replay_follow_the_schema(simulated_run, tmp_path):
    assert_valid(json.loads(simulated_run.with_suffix(".json").read_text()), "run-sidecar")
    assert main(["replay", str(simulated_run.with_suffix(".csv")), "--out", str(tmp_path)]) == 0
    assert_valid(json.loads((tmp_path / "r.json").read_text()), "run-sidecar")
    from seat_env.presets import load_params
    from seat_env.simulate import Controller

    for ctrl in (Controller("constant", u=2.0), Controller("guard")):        # the other controller kinds
        assert_valid({"load_kg": 90.0, "controller": ctrl.meta(load_params("paper"))}, "run-sidecar")


BAD_SIDECARS = [
    ({"controller": {"type": "constant", "u": 0.0}}, "load_kg"),
    ({"load_kg": -1.0, "controller": {"type": "constant", "u": 0.0}}, "load_kg"),
    ({"load_kg": 2000.0, "controller": {"type": "constant", "u": 0.0}}, "load_kg"),
    ({"load_kg": "55", "controller": {"type": "constant", "u": 0.0}}, "load_kg"),
    ({"load_kg": 55.0}, "controller"),
    ({"load_kg": 55.0, "controller": "skyhook"}, "controller"),
    ({"load_kg": 55.0, "controller": {"type": "pid"}}, "controller"),
    ({"load_kg": 55.0, "controller": {"type": "constant"}}, "needs field 'u'"),
    ({"load_kg": 55.0, "controller": {"type": "skyhook"}}, "needs field 'g_sky'"),
    ({"load_kg": 55.0, "controller": {"type": "skyhook", "g_sky": "high"}}, "g_sky"),
    ({"load_kg": 55.0, "controller": {"type": "other"}}, "name"),
    ({"load_kg": 55.0, "controller": {"type": "constant", "u": 0.0}, "excitation": [1.02]}, "excitation"),
    ([55.0], "JSON object"),
]


@pytest.mark.parametrize("meta, words", BAD_SIDECARS)
def test_sidecars_the_reader_refuses_break_the_schema_too(meta, words):
    from seat_env.errors import RunFormatError
    from seat_env.runs import check_meta

    with pytest.raises(RunFormatError, match=words):
        check_meta(meta, "NAME.json")
    assert errors(meta, "run-sidecar")


# ----------------------------------------------------------------------------- plant files

def test_plant_schema_holds_exactly_the_codes_keys_and_effect_ranges():
    from seat_env.params import FIELD_NAMES, NOMINAL_KEYS, PlantParams
    from seat_env.plant.effects import EFFECTS

    s = schemas.load("plant-file")
    assert s["required"] == list(NOMINAL_KEYS) and set(s["properties"]) == FIELD_NAMES
    assert s["additionalProperties"] is False
    off = PlantParams()
    for eff in EFFECTS.values():
        for p in eff.params:
            prop = s["properties"][p.key]
            ranges = [prop] + prop.get("anyOf", [])
            assert any(r.get("minimum") == p.low and r.get("maximum") == p.high for r in ranges), p.key
            default = getattr(off, p.key)
            assert not errors({**off.to_dict(nominal_only=True), p.key: default}, "plant-file"), p.key  # off
            for value in (p.low, p.high, p.typical):
                assert not errors({**off.to_dict(nominal_only=True), p.key: value}, "plant-file"), (p.key, value)
            span = p.high - p.low
            assert errors({**off.to_dict(nominal_only=True), p.key: p.high + span}, "plant-file"), p.key


def test_presets_written_plant_files_and_the_diagnosis_export_follow_the_schema(tmp_path):
    from seat_env.config import read_yaml
    from seat_env.presets import load_params, save_params
    from seat_env.plant.effects import apply_effects

    for preset in ("paper", "passive"):
        assert_valid(read_yaml(ROOT / "configs" / "plant" / f"{preset}.yaml"), "plant-file")
    on = apply_effects(load_params("paper"), {"free_play": {"free_play_m": 0.003, "free_play_hold": 1.0},
                                               "mount_compliance": {"k_mount": 6e4}, "human_body": {}})
    save_params(on, tmp_path / "p.yaml", header="written by the test")
    data = read_yaml(tmp_path / "p.yaml")
    assert data["free_play_m"] == 0.003 and data["k_mount"] == 6e4
    assert_valid(data, "plant-file")
    assert_valid(read_yaml(ROOT / "docs" / "diagnosis-example" / "corrected.yaml"), "plant-file")


def test_plant_files_the_reader_refuses_break_the_schema_too():
    from seat_env.errors import InputError
    from seat_env.presets import load_params, params_from_mapping

    good = load_params("paper").to_dict(nominal_only=True)
    missing = {k: v for k, v in good.items() if k != "x_stop"}
    bad = [missing, {**good, "x_stopp": 0.01}, {**good, "delay_s": 0.5}, {**good, "free_play_m": 0.02},
           {**good, "k_mount": 1e6}, {**good, "m_frame": 0.0}, {**good, "k_spring": -1.0}, {**good, "c": "stiff"},
           {**good, "free_play_hold": 2.0}]
    for data in bad:
        with pytest.raises(InputError):
            params_from_mapping(data, "p.yaml")
        assert errors(data, "plant-file"), data
    assert not errors({**good, "k_mount": math.inf}, "plant-file")          # .inf: no series spring
    assert not errors(good, "plant-file")


# ----------------------------------------------------------------------------- sensors files

def test_sensors_schema_holds_exactly_the_readers_channels_keys_and_ranges():
    from seat_env import sensor_chain as sc

    s = schemas.load("sensors-file")
    assert set(s["properties"]) == {"schema", *sc.CHANNELS} and s["additionalProperties"] is False
    assert s["properties"]["schema"]["const"] == sc.SCHEMA and "required" not in s
    ch = s["$defs"]["channel"]
    assert list(ch["properties"]) == list(sc.KEYS) and ch["additionalProperties"] is False
    number = {k: v["anyOf"][0] for k, v in ch["properties"].items()}
    assert (number["gain"]["minimum"], number["gain"]["maximum"]) == sc.GAIN_RANGE
    assert (number["skew_s"]["minimum"], number["skew_s"]["maximum"]) == (-sc.MAX_SKEW_S, sc.MAX_SKEW_S)
    assert (number["highpass_hz"]["minimum"], number["highpass_hz"]["maximum"]) == sc.HIGHPASS_RANGE_HZ
    assert number["lowpass_hz"]["minimum"] == sc.LOWPASS_MIN_HZ
    assert number["lowpass_order"]["enum"] == list(sc.LOWPASS_ORDERS)


SENSOR_CHAINS = [dict(gain=0.9200782377667461, skew_s=1e-05), dict(lowpass_hz=40.000001, lowpass_order=4, offset=-0.0123),
                 dict(highpass_hz=0.8, drift_per_s=-2e-4), dict(gain=20.0, skew_s=-0.5, highpass_hz=1e-4,
                                                                lowpass_hz=0.5, lowpass_order=1, offset=3.0e5,
                                                                drift_per_s=1e-12)]


def test_written_and_exported_sensors_files_follow_the_schema(diagnosis_outputs, tmp_path):
    """Files of ``write_sensors`` (every key, at the ends of its ranges), the fitted chain of a
    real diagnosis (``--export-sensors``) and the example of the format's page."""
    import re

    from seat_env.config import read_yaml
    from seat_env.sensor_chain import ChannelChain, SensorChain, read_sensors, write_sensors

    for i, kw in enumerate(SENSOR_CHAINS):
        chain = SensorChain(a_seat=ChannelChain(**kw), x_rel=ChannelChain(**SENSOR_CHAINS[i - 1]))
        p = write_sensors(tmp_path / f"s{i}.yaml", chain, "a header", {"a_seat": {"gain": "a note"}})
        assert read_sensors(p) == chain
        assert_valid(read_yaml(p), "sensors-file")
    exported = diagnosis_outputs["sensors_file"]
    assert read_sensors(exported).is_ideal and "schema: seat-env/sensors/1" in exported.read_text()
    assert_valid(read_yaml(exported), "sensors-file")
    page = (ROOT / "docs" / "formats" / "sensor-chain.md").read_text()
    example = re.search(r"## Example\n\n```yaml\n(.*?)```", page, re.S).group(1)
    (tmp_path / "example.yaml").write_text(example)
    assert not read_sensors(tmp_path / "example.yaml").is_ideal
    assert_valid(read_yaml(tmp_path / "example.yaml"), "sensors-file")


GOOD_SENSORS = ["{}\n", "a_seat: null\nx_rel: {}\n", "schema: seat-env/sensors/1\na_base: {gain: 1}\n",
                "a_seat: {gain: 1e-1, skew_s: -4e-3}\n",                 # YAML 1.1 reads both as text
                "a_seat: {gain: ' 0.92 ', lowpass_hz: '1_000.5', lowpass_order: '2'}\n",
                "x_rel: {lowpass_hz: 30, lowpass_order: 2.0}\n", "a_base: {offset: -1.5e+300, drift_per_s: .5}\n"]


@pytest.mark.parametrize("text", GOOD_SENSORS)
def test_sensors_files_the_reader_accepts_follow_the_schema(tmp_path, text):
    from seat_env.config import read_yaml
    from seat_env.sensor_chain import read_sensors

    (tmp_path / "s.yaml").write_text(text)
    read_sensors(tmp_path / "s.yaml")
    assert_valid(read_yaml(tmp_path / "s.yaml"), "sensors-file")


BAD_SENSORS = [
    ("a_sat: {gain: 0.9}\n", "unknown channel 'a_sat'"),
    ("a_seat: {gian: 0.9}\n", "a_seat: unknown key 'gian'"),
    ("a_seat: {gain: abc}\n", "a_seat.gain: 'abc' is not a number"),
    ("a_seat: {gain: 0.9 V}\n", "a_seat.gain: '0.9 V' is not a number"),
    ("a_seat: {gain: '1__0'}\n", "is not a number"),
    ("a_seat: {gain: 0}\n", "a_seat.gain: 0 is outside"),
    ("a_seat: {gain: 20.5}\n", "a_seat.gain: 20.5 is outside"),
    ("a_seat: {gain: true}\n", "a_seat.gain: expected a number"),
    ("a_seat: {gain: null}\n", "a_seat.gain: expected a number"),
    ("a_seat: {gain: [1]}\n", "a_seat.gain: expected a number"),
    ("a_base: {skew_s: 6}\n", "a_base.skew_s: 6 s is beyond"),
    ("a_base: {skew_s: -0.51}\n", "a_base.skew_s: -0.51 s is beyond"),
    ("a_base: {highpass_hz: 0.00005}\n", "a_base.highpass_hz: 5e-05 Hz is outside"),
    ("a_base: {highpass_hz: 60}\n", "a_base.highpass_hz: 60 Hz is outside"),
    ("a_base: {highpass_hz: null}\n", "a_base.highpass_hz: expected a number"),
    ("x_rel: {lowpass_hz: 0.4}\n", "x_rel.lowpass_hz: 0.4 Hz is below"),
    ("x_rel: {lowpass_order: 2}\n", "x_rel.lowpass_order: given without lowpass_hz"),
    ("x_rel: {lowpass_hz: 30, lowpass_order: 5}\n", "x_rel.lowpass_order: expected 1, 2, 3 or 4"),
    ("x_rel: {lowpass_hz: 30, lowpass_order: 2.5}\n", "x_rel.lowpass_order: expected 1, 2, 3 or 4"),
    ("a_seat: {offset: .inf}\n", "a_seat.offset: inf is not finite"),
    ("a_seat: {drift_per_s: -.inf}\n", "a_seat.drift_per_s: -inf is not finite"),
    ("a_seat: {offset: '1e999'}\n", "not finite"),          # a numeral too large: not expressible, see below
    ("a_seat: [1, 2]\n", "a_seat: expected a mapping"),
    ("a_seat: 0.9\n", "a_seat: expected a mapping"),
    ("- a_seat\n", "expected a mapping of channels"),
    ("schema: seat-env/sensors/9\n", "schema"),
    ("schema: null\n", "schema"),
]


@pytest.mark.parametrize("text, needle", BAD_SENSORS)
def test_sensors_files_the_reader_refuses_break_the_schema_too(tmp_path, text, needle):
    """The reader's one-line refusals, and the schema refuses each file too (but a numeral's
    range and .nan, which the schema cannot see: its description says so)."""
    from seat_env.config import read_yaml
    from seat_env.sensor_chain import read_sensors

    p = tmp_path / "bad.yaml"
    p.write_text(text)
    one_line_refusal(read_sensors, p, needle)
    if "1e999" not in text:
        assert errors(read_yaml(p), "sensors-file"), text


def test_what_the_sensors_schema_cannot_see_is_in_its_description(tmp_path):
    """A numeral's value and .nan pass the schema; the reader refuses them, as the schema's
    description says. The numeral pattern accepts what Python's float() reads, no more."""
    import re

    from seat_env.config import read_yaml
    from seat_env.errors import InputError
    from seat_env.sensor_chain import chain_from_mapping

    s = schemas.load("sensors-file")
    assert ".nan" in s["description"] and "the reader checks its range" in s["description"]
    for text in ("a_seat: {gain: '100'}\n", "a_seat: {gain: .nan}\n"):
        (tmp_path / "s.yaml").write_text(text)
        data = read_yaml(tmp_path / "s.yaml")
        assert not errors(data, "sensors-file")
        with pytest.raises(InputError):
            chain_from_mapping(data, "s.yaml")
    numeral = re.compile(s["$defs"]["numeral"]["pattern"])
    for text in ("1", "-1", "+1.5", "1.", ".5", "1e-3", "1E+3", "1.5e3", " 2 ", "1_000", "1_000.000_1", "0.1e1_0",
                 "x", "", ".", "e3", "1e", "1__0", "_1", "1_", "1._5", "1.5_", "0x10", "1,5", "inf", "nan", "- 1"):
        try:
            float(text.strip())
            reads = True
        except ValueError:
            reads = False
        assert bool(numeral.search(text)) == (reads and text.strip() not in ("inf", "nan")), text


# ----------------------------------------------------------------------------- diagnosis

@pytest.fixture(scope="module")
def diagnosis_outputs(tmp_path_factory):
    """The smallest diagnoses: nominal runs (nothing to find; with the fitted sensors file,
    ``--export-sensors``) and a table (one candidate)."""
    from seat_env.diagnosis import fit, run_diagnosis
    from seat_env.excitation import white_noise
    from seat_env.presets import load_params
    from seat_env.runs import RunWarning, write_run
    from seat_env.simulate import Controller, simulate

    d = tmp_path_factory.mktemp("diag")
    warnings.simplefilter("ignore", RunWarning)            # 20 s runs: "spectra will be coarse"
    params = load_params("paper")
    tiny = fit.Budget(init_per_param=2, init_min=3, n_starts=1, ls_per_param=1, name="tiny")
    for folder, name, kind, seed in (("runs", "r0", "constant", 30), ("runs", "r1", "skyhook", 31),
                                     ("hold", "h0", "skyhook", 40)):
        ctrl = Controller(kind) if kind == "skyhook" else Controller("constant", u=0.0)
        run = simulate(params, 55.0, white_noise(1.36, 20.0, 500.0, seed=seed), ctrl, name=name)
        write_run(run, d / folder)
    runs = run_diagnosis(d / "runs", holdout=d / "hold", json_out=d / "runs.json", progress=False, budget=tiny,
                         effects=["control_delay"], calibrations=[], workers=1, export_sensors=d / "sensors.yaml")
    table = d / "t.csv"
    table.write_text("load_kg,controller,rms_ms2,tfe,s_tx_mm\n55,skyhook,1.02,1.018,14.8\n55,skyhook,1.36,1.016,21.5\n")
    summary = run_diagnosis(table, json_out=d / "table.json", progress=False, budget=tiny,
                            effects=["control_delay"], calibrations=[], workers=1)
    docs = [json.loads((d / "runs.json").read_text()), json.loads((d / "table.json").read_text()),
            as_json(runs), as_json(summary)]
    return {"docs": docs, "sensors_file": d / "sensors.yaml"}


@pytest.fixture(scope="module")
def diagnosis_docs(diagnosis_outputs):
    return diagnosis_outputs["docs"]


def test_diagnosis_documents_follow_the_schema(diagnosis_docs):
    for doc in diagnosis_docs:
        assert_valid(doc, "diagnosis")
    assert {d["input"]["kind"] for d in diagnosis_docs} == {"runs", "table"}


@pytest.mark.slow
def test_a_diagnosis_that_finds_a_delay_follows_the_schema(tmp_path):
    """Runs with a 50 ms control delay: the verdict holds an accepted effect component (~30 s)."""
    from seat_env.diagnosis import fit, run_diagnosis
    from seat_env.excitation import white_noise
    from seat_env.presets import load_params
    from seat_env.runs import write_run
    from seat_env.simulate import Controller, simulate

    truth = load_params("paper").replace(delay_s=0.05)
    for folder, name, load, seed in (("runs", "a", 55.0, 1), ("runs", "b", 90.0, 2), ("runs", "c", 70.0, 3),
                                     ("hold", "h", 80.0, 4)):
        write_run(simulate(truth, load, white_noise(1.36, 30.0, 500.0, seed=seed), Controller("skyhook"),
                           name=name), tmp_path / folder)
    tiny = fit.Budget(init_per_param=2, init_min=3, n_starts=1, ls_per_param=1, name="tiny")
    doc = as_json(run_diagnosis(tmp_path / "runs", holdout=tmp_path / "hold", progress=False, budget=tiny,
                                effects=["control_delay"], calibrations=["x_stop"], workers=1))
    assert doc["verdict"]["effect"] == "control_delay" and doc["verdict"]["components"][0]["kind"] == "effect"
    assert_valid(doc, "diagnosis")


def _component(kind: str, name: str, params: dict, **more) -> dict:
    return {"kind": kind, "name": name, "form": "template" if kind == "effect" else None, "params": params,
            "params_sd": {k: 0.01 for k in params}, "holdout_gap_db": 0.05, **more}


def test_diagnosis_schema_holds_the_verdict_rules(diagnosis_docs):
    """Compound verdicts and measurement-chain components as diagnosis.md defines them,
    on a real document whose verdict is replaced."""
    doc = copy.deepcopy(diagnosis_docs[0])
    body = _component("effect", "human_body", {"body_mass_ratio": 0.6, "body_f_hz": 2.1, "body_zeta": 0.3})
    stops = _component("calibration", "x_stop", {"x_stop": 0.0162})
    seat = _component("sensor", "a_seat", {"gain": 0.92}, advice="the seat accelerometer reads 8 % low")
    chain = _component("sensor", "x_rel", {"skew_s": 0.004, "lowpass_hz": 40.0, "lowpass_order": 2.0})

    def verdict(effect, components, explained="complete"):
        d = copy.deepcopy(doc)
        d["verdict"].update(effect=effect, components=components, explained=explained)
        return d

    assert_valid(verdict("human_body", [body, stops]), "diagnosis")
    assert_valid(verdict("human_body", [seat, body]), "diagnosis")
    assert_valid(verdict("sensor:a_seat", [seat, chain]), "diagnosis")
    assert_valid(verdict("none", [], "none"), "diagnosis")
    refused = [verdict("human_body", []),                                                # nothing accepted
               verdict("none", [], "complete"),
               verdict("sensor:a_seat", [seat, body]),                                    # a plant effect: not sensor-only
               verdict("sensor:u", [_component("sensor", "u", {"gain": 1.1})]),          # not a channel
               verdict("sensor:a_seat", [_component("sensor", "a_seat", {"sensitivity": 1.1})]),
               verdict("sensor:a_seat", [_component("sensor", "a_seat", {"lowpass_order": 2.0})]),
               verdict("x_stopp", [_component("calibration", "x_stopp", {"x_stopp": 0.01})]),
               verdict("human_body", [{k: v for k, v in body.items() if k != "params_sd"}])]
    for d in refused:
        assert errors(d, "diagnosis"), d["verdict"]["components"]
    wrong = copy.deepcopy(doc)
    wrong["schema"] = "seat-env/diagnosis/1"
    assert errors(wrong, "diagnosis")


# ----------------------------------------------------------------------------- benchmarks and evaluate

def test_benchmark_paper_json_follows_the_schema(tmp_path):
    out = tmp_path / "paper.json"
    assert main(["benchmark", "paper", "--seeds", "101", "--duration", "5", "--json", str(out)]) == 0
    doc = json.loads(out.read_text())
    assert len(doc["rows"]) == 12
    assert_valid(doc, "benchmark-paper")


def test_benchmark_controllers_and_robustness_json_follow_the_schemas():
    from seat_env.benchmark.controllers import run_controller_benchmark
    from seat_env.benchmark.robustness import plants_from, run_robustness
    from seat_env.presets import load_params

    quick = dict(seeds=[31001], duration_s=4.0, loads=(55.0,), rms_values=(1.36,), progress=False)
    front = as_json(run_controller_benchmark(**quick))
    assert_valid(front, "benchmark-controllers")
    with_policy = as_json(run_controller_benchmark(policy="guard", **quick))     # an agent in the policy's place
    assert with_policy["policy"] == "guard" and "summary" in with_policy and "policy" in with_policy["points"][0]
    assert_valid(with_policy, "benchmark-controllers")
    plants = plants_from(load_params("paper"), [], ["control_delay:delay_s=0.03"])
    one = as_json(run_robustness("skyhook", plants=plants, **quick))
    assert [p["plant"] for p in one["plants"]] == ["nominal", "control_delay delay_s=0.03"]
    assert_valid(one, "benchmark-robustness")
    two = as_json(run_robustness(["skyhook", "guard"], plants=plants[:1], **quick))
    assert len(two["results"]) == 2
    assert_valid(two, "benchmark-robustness")
    assert errors({"results": two["results"][:1]}, "benchmark-robustness")


def test_bench_accuracy_and_evaluate_json_follow_the_schemas(tmp_path, monkeypatch):
    from seat_env.benchmark import accuracy

    every = accuracy.envelope_plants
    monkeypatch.setattr(accuracy, "envelope_plants", lambda model: every(model)[:3])   # 3 of its 27 plants
    assert main(["bench", "accuracy", "--duration", "3", "--json", str(tmp_path / "acc.json")]) == 0
    acc = json.loads((tmp_path / "acc.json").read_text())
    assert [r["plant"] for r in acc["rows"]][:1] == ["nominal"] and len(acc["rows"]) == 3
    assert_valid(acc, "bench-accuracy")
    for agent in (["skyhook"], ["constant", "--u", "2"], ["guard"], ["add"]):
        out = tmp_path / f"eval-{agent[0]}.json"
        assert main(["evaluate", "--agent", *agent, "--load", "55", "--rms", "1.0,1.5", "--duration", "3",
                     "--seed", "0", "--json", str(out), "--effect", "control_delay:delay_s=0.03"]) == 0
        assert_valid(json.loads(out.read_text()), "evaluate")


def test_the_schemas_enumerate_what_the_code_accepts():
    """The agent kinds of ``evaluate --json``, a sweep's metrics and the training benchmark's rows,
    as the schemas list them, are the ones the code knows (a new agent, metric or row must reach
    its schema)."""
    from seat_env.agents.laws import AGENTS
    from seat_env.sweep.spec import METRICS

    evaluate = schemas.load("evaluate")["properties"]["agent"]["properties"]["agent"]["enum"]
    assert set(evaluate) == {"constant", "skyhook", "guard", "policy", "onnx", *AGENTS}
    sweep = schemas.load("sweep-results")
    metrics = [n["enum"] for n in _nodes(sweep) if "worst_margin" in n.get("enum", [])]
    assert metrics and all(set(m) == set(METRICS) for m in metrics)
    pytest.importorskip("stable_baselines3")
    from seat_env.benchmark.training import TRAINERS

    rows = schemas.load("benchmark-training")["$defs"]["row"]["properties"]["trainer"]["enum"]
    assert set(rows) == set(TRAINERS)


def _nodes(doc):
    """Every mapping inside a JSON document."""
    if isinstance(doc, dict):
        yield doc
        for v in doc.values():
            yield from _nodes(v)
    elif isinstance(doc, list):
        for v in doc:
            yield from _nodes(v)


@pytest.fixture(scope="module")
def benchmark_diagnosis_doc(tmp_path_factory):
    """``seat-env benchmark diagnosis --json`` on the two 12 s cases of seed 71 (a calibration
    error of k_stop and none), in this process: the real draws, stand, runs, scoring, summary and
    writer; the diagnosis of each case searches k_stop alone on a tiny budget (the full search
    takes minutes per case)."""
    import seat_env.diagnosis as diagnosis
    from seat_env.diagnosis import fit

    full = diagnosis.run_diagnosis
    tiny = fit.Budget(init_per_param=2, init_min=3, n_starts=1, ls_per_param=1, name="tiny")

    def narrow(*args, **kwargs):
        return full(*args, **{**kwargs, "budget": tiny, "effects": [], "calibrations": ["k_stop"]})

    out = tmp_path_factory.mktemp("bench-diag") / "b.json"
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(diagnosis, "run_diagnosis", narrow)          # run_case imports it when it runs
        assert main(["benchmark", "diagnosis", "--cases", "2", "--duration", "12", "--seed", "71", "--workers", "1",
                     "--quiet", "--json", str(out)]) == 0
    return json.loads(out.read_text())


def test_benchmark_diagnosis_json_follows_the_schema(benchmark_diagnosis_doc):
    doc = benchmark_diagnosis_doc
    assert [c["kind"] for c in doc["cases"]] == ["calibration", "none"]
    named = doc["cases"][0]
    assert named["truth_causes"] == named["answer_causes"] == ["calibration:k_stop"]
    assert named["errors"] and named["covered"] and named["answer"][0]["params_interval"]
    assert_valid(doc, "benchmark-diagnosis")


def test_benchmark_diagnosis_schema_names_the_codes_kinds_causes_and_faults():
    from seat_env.diagnosis import benchmark as bd
    from seat_env.diagnosis.candidates import CALIBRATION_KEYS
    from seat_env.plant.effects import EFFECTS

    s = schemas.load("benchmark-diagnosis")
    d = s["$defs"]
    assert d["case"]["properties"]["kind"]["enum"] == list(bd.KINDS)
    assert s["properties"]["settings"]["properties"]["kind_share"]["required"] == list(bd.KIND_SHARE)
    assert d["truth_effect"]["properties"]["name"]["enum"] == list(EFFECTS)
    assert d["truth_calibration"]["properties"]["name"]["enum"] == list(CALIBRATION_KEYS)
    assert d["truth_sensor"]["properties"]["name"]["enum"] == list(bd.SENSOR_CHANNELS)
    assert d["truth_sensor"]["properties"]["fault"]["enum"] == list(bd.SENSOR_FAULTS)
    assert d["case"]["properties"]["duration_s"]["minimum"] == bd.MIN_DURATION_S
    for name, eff in EFFECTS.items():                        # each effect's keys, in truth and answer
        then = [a["then"] for a in d["truth_effect"]["allOf"] if a["if"]["properties"]["name"]["const"] == name]
        assert then[0]["properties"]["params"]["propertyNames"]["enum"] == [p.key for p in eff.params]


def test_benchmark_diagnosis_schema_holds_every_part_the_draws_make(benchmark_diagnosis_doc):
    """The truth of every kind as the benchmark draws it (100 draws of each), scored against
    itself, in a real document's case (checked against the schema's case definition)."""
    import numpy as np

    from seat_env.diagnosis import benchmark as bd
    from seat_env.presets import load_params

    s = schemas.load("benchmark-diagnosis")
    v = jsonschema.Draft202012Validator({"$defs": s["$defs"], "$ref": "#/$defs/case"})
    case, rng, nominal = copy.deepcopy(benchmark_diagnosis_doc["cases"][0]), np.random.default_rng(5), load_params("paper")
    for _ in range(100):
        parts = [bd.draw_effect(rng), bd.draw_calibration(rng, nominal), bd.draw_sensor(rng, 500.0)]
        for part in parts:
            answer = {"kind": part["kind"], "name": part["name"], "form": None, "params": part["params"],
                      "params_interval": {k: [v, None] for k, v in part["params"].items()}}
            case.update(kind=part["kind"], truth=[part], answer=[answer],
                        **bd.score([part], [answer], "complete", part["kind"]))
            assert not list(v.iter_errors(as_json(case))), part
        case.update(kind="compound", truth=parts[1:], answer=[], **bd.score(parts[1:], [], "partly", "compound"))
        assert not list(v.iter_errors(as_json(case))), parts[1:]
    cal = case["truth"][0]
    cal["params"]["m_frame" if cal["name"] != "m_frame" else "x_stop"] = 0.01   # a calibration part: its key alone
    assert list(v.iter_errors(as_json(case)))


def test_benchmark_diagnosis_schema_refuses_broken_documents(benchmark_diagnosis_doc):
    def broken(change):
        d = copy.deepcopy(benchmark_diagnosis_doc)
        change(d)
        return d

    truth = benchmark_diagnosis_doc["cases"][0]["truth"][0]
    refused = [
        lambda d: d.update(schema="seat-env/benchmark-diagnosis/2"),
        lambda d: d.pop("summary"),
        lambda d: d.update(cases=[]),
        lambda d: d["settings"].update(budget="full"),
        lambda d: d["settings"].update(address="auto"),                    # on Ray: a cluster line, no workers
        lambda d: d["settings"]["kind_share"].pop("none"),
        lambda d: d["summary"]["single"].update(rate=1.5),
        lambda d: d["summary"]["by_kind"].update(none={"n": 0, "hits": 0, "rate": None}),
        lambda d: d["summary"]["by_sensor_fault"].update(notch={"n": 1, "hits": 0, "rate": 0.0}),
        lambda d: d["summary"]["confusion"].update({"effect:nope": {"none": 1}}),
        lambda d: d["summary"]["time_s"].update(median=None),
        lambda d: d["cases"][0].update(kind="single"),
        lambda d: d["cases"][0].update(kind="none"),                       # a truth of one part is not none
        lambda d: d["cases"][0].update(kind="sensor"),                     # nor a sensor fault
        lambda d: d["cases"][1].update(kind="compound"),                   # a compound has two parts
        lambda d: d["cases"][0].update(fs=2000.0),
        lambda d: d["cases"][0].update(extra=1),
        lambda d: d["cases"][0].pop("line"),
        lambda d: d["cases"][0].update(primary="k_stop"),
        lambda d: d["cases"][0]["truth"][0].pop("factor"),
        lambda d: d["cases"][0]["truth"][0].update(params={"x_stop": truth["params"]["k_stop"]}),
        lambda d: d["cases"][0]["truth"][0].update(name="delta", params={"delta": 300.0}),
        lambda d: d["cases"][0].update(truth=[{"kind": "effect", "name": "stiction", "params": {"delay_s": 0.03}}]),
        lambda d: d["cases"][0].update(truth=[{"kind": "sensor", "name": "a_seat", "fault": "lowpass",
                                               "params": {"lowpass_hz": 40.0}}]),
        lambda d: d["cases"][0].update(truth=[{"kind": "sensor", "name": "u", "fault": "gain",
                                               "params": {"gain": 0.9}}]),
        lambda d: d["cases"][0]["answer"][0].pop("form"),
        lambda d: d["cases"][0]["answer"][0].update(params_interval={"k_stop": [1.0]}),
        lambda d: d["cases"][0]["answer"].append({"kind": "sensor", "name": "a_seat", "form": "chain",
                                                  "params": {"lowpass_order": 2}, "params_interval": None}),
        lambda d: d["cases"][0]["errors"][0].update(rel_error=-0.1),
        lambda d: d["cases"][0]["covered"][0].update(inside="yes"),
    ]
    assert not errors(broken(lambda d: d["cases"][0]["answer"].append(
        {"kind": "sensor", "name": "a_seat", "form": "chain", "params": {"lowpass_hz": 40.0, "lowpass_order": 2},
         "params_interval": {"lowpass_hz": [38.0, 42.0], "lowpass_order": [None, None]}})), "benchmark-diagnosis")
    for i, change in enumerate(refused):
        assert errors(broken(change), "benchmark-diagnosis"), i


@pytest.mark.slow
def test_bench_speed_json_follows_the_schema(tmp_path):
    """``bench speed --quick`` takes ~15 s (timing windows and a fresh process)."""
    out = tmp_path / "speed.json"
    assert main(["bench", "speed", "--quick", "--json", str(out)]) == 0
    assert_valid(json.loads(out.read_text()), "bench-speed")


# ----------------------------------------------------------------------------- the export's contract

BEST = ROOT / "seat_env" / "agents" / "pretrained" / "best.zip"


def test_the_shipped_policys_contract_follows_the_schema():
    """``agents.export.contract`` is what ``policy.json`` holds (without the export's
    ``check``, which the slow test below adds from a full export)."""
    pytest.importorskip("stable_baselines3")
    from seat_env.agents import export, policy

    contract = export.contract
    doc = as_json(contract(policy.PolicyAgent.load(BEST), "0" * 64, "f" * 64))
    assert_valid(doc, "policy-contract")
    bad = copy.deepcopy(doc)
    bad["contract_version"] = 2
    assert errors(bad, "policy-contract")
    bad = copy.deepcopy(doc)
    bad["input"]["observation"] = bad["input"]["observation"][:5]
    assert errors(bad, "policy-contract")


@pytest.mark.slow
def test_an_exported_policy_json_follows_the_schema(tmp_path):
    """A full ``seat-env export-policy`` of ``best.zip`` (ONNX export and its check: ~15-30 s)."""
    pytest.importorskip("onnxruntime")
    pytest.importorskip("onnxscript")
    assert main(["export-policy", str(BEST), "--out", str(tmp_path / "x")]) == 0
    assert_valid(json.loads((tmp_path / "x" / "policy.json").read_text()), "policy-contract")


# ----------------------------------------------------------------------------- sweep results

class _Result:
    """What ``rows_from_grid`` reads of a Tune ``Result``."""

    def __init__(self, trial: int, seed: int, metrics: dict, finished: bool, error=None):
        self.metrics = {**metrics, "trial_id": f"t{trial}", "finished": finished}
        self.config = {"seed": seed, "set": {"hyper.learning_rate": 3e-4}}
        self.error = error
        self.metrics_dataframe = {"timesteps": [2048, 4096], "worst_margin": [-0.02, metrics["worst_margin"]]}
        self.path = f"/tmp/sweep/tune/run_trial_{trial}"
        self.checkpoint = None


def _tune_metrics(worst: float) -> dict:
    """A trial's report as the trainable makes it (``validation.tune_metrics`` of a score)."""
    from seat_env.benchmark.controllers import FRONT_LOADS, FRONT_RMS
    from seat_env.sweep.validation import tune_metrics

    def est(v):
        return {"value": v, "ci": [v - 0.01, v + 0.01]}

    points = [{"load_kg": m, "rms_ms2": r, "policy": {"tfe": 1.0, "s_tx_mm": 20.0,
                                                      "margins": {"envelope": est(worst + 0.01 * k),
                                                                  "guard": est(worst + 0.01 * k - 0.02)}}}
              for k, (m, r) in enumerate((m, r) for m in FRONT_LOADS for r in FRONT_RMS)]
    summary = {"envelope": {"worst_margin": worst, "worst_lower_bound": worst - 0.01, "points_below": 4,
                            "points_above": 0}, "guard": {"worst_margin": worst - 0.02}, "meets_bar": False}
    return {**tune_metrics({"summary": summary, "points": points}), "timesteps": 4096, "wall_s": 12.5,
            "attempts": 1, "restored_from": 0}


def test_sweep_results_writer_follows_the_schema(tmp_path):
    from seat_env.benchmark.controllers import FRONT_LOADS, FRONT_RMS
    from seat_env.sweep.results import rows_from_grid, write_outputs
    from seat_env.sweep.spec import load_spec

    spec = load_spec(ROOT / "configs" / "sweep" / "ppo-seeds.yaml", trials=3, total_timesteps=4096)
    front = {"points": [{"load_kg": m, "rms_ms2": r} for m in FRONT_LOADS for r in FRONT_RMS],
             "seeds": spec["validation"]["seeds"], "duration_s": 120.0, "plant": "paper"}
    grid = [_Result(0, 1, _tune_metrics(-0.01), False), _Result(1, 2, _tune_metrics(0.02), False),
            _Result(2, 3, _tune_metrics(0.0), False, error=RuntimeError("worker died\nOOM"))]
    rows = rows_from_grid(grid, ended=False, early_stopping=False)
    assert [r["status"] for r in rows] == ["unfinished", "unfinished", "error"]
    record = write_outputs(tmp_path, rows, spec, front, "seat-env sweep configs/sweep/ppo-seeds.yaml")
    doc = json.loads((tmp_path / "results.json").read_text())
    assert doc == as_json(record) and doc["best"] is None
    assert_valid(doc, "sweep-results")


@pytest.mark.slow
@pytest.mark.xdist_group("ray")
def test_a_real_sweeps_results_json_follows_the_schema(tmp_path):
    """A 2-trial sweep of 4,096 steps each on a local Ray (~40 s)."""
    pytest.importorskip("ray")
    import subprocess
    import sys

    cfg = tmp_path / "tiny.yaml"
    tiny = {"n_envs": 4, "hyper.n_steps": 256, "hyper.batch_size": 256, "eval.duration_s": 5.0,
            "eval.every_steps": 10 ** 7, "checkpoint_every": 10 ** 7}
    cfg.write_text(json.dumps({"algo": "ppo", "total_timesteps": 4096, "trials": 2, "set": tiny, "eval_every": 2048,
                               "validation": {"duration_s": 6.0}}))
    exe = Path(sys.executable).with_name("seat-env")
    res = subprocess.run([str(exe), "sweep", str(cfg), "--out", str(tmp_path / "out"), "--quiet", "--num-cpus", "2"],
                         capture_output=True, text=True, timeout=600, env={**os.environ, "RAY_USAGE_STATS_ENABLED": "0"})
    assert res.returncode == 0, res.stderr[-2000:]
    doc = json.loads((tmp_path / "out" / "results.json").read_text())
    assert doc["best"] is not None and [t["status"] for t in doc["trials"]] == ["done", "done"]
    assert_valid(doc, "sweep-results")

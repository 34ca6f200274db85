"""Fuzzing (Hypothesis): measured runs (CSV + JSON), plant YAMLs, env kwargs, reset
options and actions. Every input either works or raises InputError with a one-line
message; never another exception, never a partial file. A bounded number of
examples runs in the default suite; ``slow`` runs many more."""

from __future__ import annotations

import json
import math
import warnings
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from seat_env.env import SeatSuspensionEnv
from seat_env.errors import InputError
from seat_env.params import NOMINAL_KEYS
from seat_env.presets import load_params
from seat_env.runs import read_run, write_run

FAST = settings(max_examples=25, deadline=None, database=None, derandomize=True,
                suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
MANY = settings(max_examples=400, deadline=None, database=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])


def one_line(exc: BaseException) -> None:
    msg = str(exc)
    assert msg and "\n" not in msg and len(msg) < 1200, msg


@pytest.fixture(scope="module")
def base_run(tmp_path_factory, paper):
    from seat_env.excitation import white_noise
    from seat_env.simulate import Controller, simulate

    d = tmp_path_factory.mktemp("fuzz-base")
    write_run(simulate(paper, 55.0, white_noise(1.3, 10.0, 200.0, seed=9), Controller("skyhook"), name="r"), d)
    return (d / "r.csv").read_text(), json.loads((d / "r.json").read_text())


# ---------------------------------------------------------------------- runs
TOKENS = ["nan", "inf", "-inf", "", "abc", "1e400", "0x10", " ", "1,5", '"1"', "1e-400", "-0", "1.0.0", "#",
          "\u0661", "1;2", "+", "9" * 400, "\x00", "\t"]
cell_text = st.one_of(st.sampled_from(TOKENS), st.text(max_size=6), st.floats().map(repr))


@st.composite
def csv_text(draw, base: str) -> str:
    lines = base.splitlines()
    for _ in range(draw(st.integers(0, 3))):
        op = draw(st.sampled_from(["cell", "drop", "dup", "insert", "truncate", "header", "scale", "const",
                                   "swap", "sep", "ends", "bom"]))
        n = len(lines)
        if n < 2 and op not in ("insert", "header", "bom"):
            continue
        k = draw(st.integers(1, max(n - 1, 1)))
        if op == "cell" and n > 1:
            cells = lines[k].split(",")
            cells[draw(st.integers(0, len(cells) - 1))] = draw(cell_text)
            lines[k] = ",".join(cells)
        elif op == "drop":
            del lines[k]
        elif op == "dup":
            lines.insert(k, lines[k])
        elif op == "insert":
            lines.insert(min(k, n), draw(st.text(max_size=20)))
        elif op == "truncate":
            lines = lines[:k]
        elif op == "header":
            cols = lines[0].split(",")
            cols[draw(st.integers(0, len(cols) - 1))] = draw(st.sampled_from(["t", "u", "a_base", "", "x"]) |
                                                                st.text(max_size=4))
            lines[0] = ",".join(cols)
        elif op in ("scale", "const"):
            j = draw(st.integers(0, 4))
            f = draw(st.sampled_from([1e-3, 1e3, -1.0, 0.0, 1 / 9.81, 9.81, 1.0001]))
            out = [lines[0]]
            for ln in lines[1:]:
                cells = ln.split(",")
                try:
                    cells[j] = repr(float(cells[j]) * f) if op == "scale" else "0.5"
                except (ValueError, IndexError):
                    pass
                out.append(",".join(cells))
            lines = out
        elif op == "swap":
            i, j = draw(st.integers(1, 4)), draw(st.integers(1, 4))
            out = []
            for ln in lines:
                cells = ln.split(",")
                if max(i, j) < len(cells):
                    cells[i], cells[j] = cells[j], cells[i]
                out.append(",".join(cells))
            lines = out
        elif op == "sep":
            lines = [ln.replace(",", draw(st.sampled_from([";", "\t", " "]))) for ln in lines]
        elif op == "ends":
            return draw(st.sampled_from(["\r\n", "\r", "\n\n"])).join(lines)
        elif op == "bom":
            lines[0] = "\ufeff" + lines[0]
    return "\n".join(lines) + ("\n" if draw(st.booleans()) else "")


json_value = st.recursive(st.none() | st.booleans() | st.floats(allow_nan=False) | st.integers() |
                          st.text(max_size=8), lambda c: st.lists(c, max_size=3) |
                          st.dictionaries(st.text(max_size=6), c, max_size=3), max_leaves=8)


@st.composite
def sidecar(draw, base: dict):
    meta = json.loads(json.dumps(base))
    for _ in range(draw(st.integers(0, 2))):
        op = draw(st.sampled_from(["drop", "set", "ctrl", "whole"]))
        if op == "drop" and meta and isinstance(meta, dict):
            meta.pop(draw(st.sampled_from(sorted(meta))), None)
        elif op == "set" and isinstance(meta, dict):
            meta[draw(st.sampled_from(["load_kg", "controller", "excitation", "notes"]))] = draw(json_value)
        elif op == "ctrl" and isinstance(meta, dict) and isinstance(meta.get("controller"), dict):
            meta["controller"][draw(st.sampled_from(["type", "u", "g_sky", "u_min", "u_max"]))] = draw(json_value)
        elif op == "whole":
            meta = draw(json_value)
    text = json.dumps(meta)
    return text if draw(st.integers(0, 9)) else text[:draw(st.integers(0, len(text)))]


def _check_run_files(tmp: Path, csv: str | bytes, meta: str) -> None:
    for p in tmp.iterdir():
        p.unlink()
    (tmp / "r.csv").write_bytes(csv if isinstance(csv, bytes) else csv.encode("utf-8", "surrogatepass"))
    (tmp / "r.json").write_text(meta)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            run = read_run(tmp / "r")
        except InputError as exc:
            one_line(exc)
            return
        out = tmp / "out"
        try:
            write_run(run, out)
        except InputError as exc:
            one_line(exc)
            assert not out.exists() or list(out.iterdir()) == []
            return
        assert sorted(p.name for p in out.iterdir()) == ["r.csv", "r.json"]
        read_run(out / "r")
        for p in out.iterdir():
            p.unlink()
        out.rmdir()


def _fuzz_runs(base_run, tmp_path, data):
    csv0, meta0 = base_run
    csv = data.draw(st.one_of(csv_text(csv0), st.binary(max_size=300)) if data.draw(st.integers(0, 9)) == 0
                    else csv_text(csv0))
    _check_run_files(tmp_path, csv, data.draw(sidecar(meta0)))


@FAST
@given(data=st.data())
def test_fuzz_runs(base_run, tmp_path, data):
    _fuzz_runs(base_run, tmp_path, data)


@pytest.mark.slow
@MANY
@given(data=st.data())
def test_fuzz_runs_many(base_run, tmp_path, data):
    _fuzz_runs(base_run, tmp_path, data)


# ---------------------------------------------------------------------- plant YAMLs
yaml_scalar = st.one_of(st.floats(), st.integers(-10 ** 6, 10 ** 6), st.booleans(), st.none(), st.text(max_size=8),
                        st.lists(st.floats(), max_size=2))


@st.composite
def plant_yaml(draw) -> str:
    data: dict = dict(load_params("paper").to_dict(nominal_only=True))
    for _ in range(draw(st.integers(0, 3))):
        op = draw(st.sampled_from(["drop", "set", "effect", "unknown", "dup", "raw"]))
        if op == "drop" and data:
            data.pop(draw(st.sampled_from(sorted(data))))
        elif op == "set":
            data[draw(st.sampled_from(NOMINAL_KEYS))] = draw(yaml_scalar)
        elif op == "effect":
            from seat_env.plant.effects import EFFECTS

            p = draw(st.sampled_from([p for e in EFFECTS.values() for p in e.params]))
            data[p.key] = draw(st.floats(min_value=-2 * abs(p.high) - 1, max_value=3 * abs(p.high) + 1) |
                               yaml_scalar)
        elif op == "unknown":
            data[draw(st.text(min_size=1, max_size=6))] = draw(yaml_scalar)
        elif op == "dup":
            text = yaml.safe_dump(data) + f"{draw(st.sampled_from(NOMINAL_KEYS))}: 1.0\n"
            return text
        elif op == "raw":
            return draw(st.text(max_size=60))
    return yaml.safe_dump(data)


def _fuzz_plant(tmp_path, text):
    path = tmp_path / "p.yaml"
    path.write_text(text, encoding="utf-8", errors="surrogatepass")
    try:
        p = load_params(str(path))
    except InputError as exc:
        one_line(exc)
        return
    assert all(math.isfinite(getattr(p, k)) for k in NOMINAL_KEYS)


@FAST
@given(text=plant_yaml())
def test_fuzz_plant_files(tmp_path, text):
    _fuzz_plant(tmp_path, text)


@pytest.mark.slow
@MANY
@given(text=plant_yaml())
def test_fuzz_plant_files_many(tmp_path, text):
    _fuzz_plant(tmp_path, text)


# ---------------------------------------------------------------------- env
anything = st.one_of(st.none(), st.booleans(), st.integers(-10, 10 ** 4), st.floats(), st.text(max_size=5),
                     st.tuples(st.floats(), st.floats()), st.lists(st.floats(-5, 100), max_size=3))
ENV_KWARGS = {
    "plant": st.sampled_from(["paper", "passive", "nope", "x.yaml"]) | anything,
    "effects": st.none() | st.dictionaries(st.sampled_from(["control_delay", "human_body", "bogus"]),
                                           st.none() | st.dictionaries(st.sampled_from(["delay_s", "body_f_hz", "x"]),
                                                                       anything, max_size=2), max_size=2),
    "load_kg": anything, "rms_ms2": anything, "band_hz": anything,
    "episode_s": st.floats(0, 20) | anything, "control_hz": st.sampled_from([100.0, 50.0, 33.0]) | anything,
    "sample_hz": st.sampled_from([1000.0, 500.0]) | anything, "internal_hz": anything,
    "stop_penalty": anything, "stroke_penalty": anything, "x_soft": anything, "normalize_wd": st.booleans(),
    "f_hp": anything, "allow_out_of_range": st.booleans(),
}
env_kwargs = st.fixed_dictionaries({}, optional=ENV_KWARGS)
reset_options = st.none() | st.fixed_dictionaries({}, optional={
    "load_kg": anything, "rms_ms2": anything, "excitation_seed": anything,
    "a_base": st.one_of(st.just(np.zeros(400)), st.lists(st.floats(), max_size=20), anything)})
actions = st.one_of(st.floats(), st.lists(st.floats(), max_size=3), st.text(max_size=3), st.none(),
                    st.just(np.array([[1.0]])), st.just(np.array(["a"])), st.just(np.array([], float)))


def _fuzz_env(kwargs, options, acts):
    kwargs = dict(kwargs)
    if isinstance(kwargs.get("episode_s"), (int, float)) and not isinstance(kwargs["episode_s"], bool):
        kwargs["episode_s"] = min(kwargs["episode_s"], 5.0)  # a short episode (huge ones: memory refusal)
    try:
        env = SeatSuspensionEnv(**kwargs)
    except InputError as exc:
        one_line(exc)
        return
    try:
        env.reset(seed=1, options=options)
    except InputError as exc:
        one_line(exc)
        return
    for a in acts:
        try:
            env.step(a)
        except InputError as exc:
            one_line(exc)
        except RuntimeError as exc:  # the episode ended, or the plant went unstable: named in one line
            one_line(exc)
            return


@FAST
@given(kwargs=env_kwargs, options=reset_options, acts=st.lists(actions, max_size=4))
def test_fuzz_env(kwargs, options, acts):
    _fuzz_env(kwargs, options, acts)


@pytest.mark.slow
@MANY
@given(kwargs=env_kwargs, options=reset_options, acts=st.lists(actions, max_size=6))
def test_fuzz_env_many(kwargs, options, acts):
    _fuzz_env(kwargs, options, acts)

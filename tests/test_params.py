import math
import re

import pytest
import yaml

from seat_env.errors import InputError
from seat_env.params import NOMINAL_KEYS, TABLE1, PlantParams
from seat_env.presets import load_params, params_from_mapping, save_params
from seat_env.config import config_path


def test_paper_yaml_has_exactly_the_spec_keys():
    data = yaml.safe_load(config_path("plant", "paper").read_text())
    assert set(data) == set(NOMINAL_KEYS)
    for k, v in TABLE1.items():
        assert data[k] == v, f"Table 1 value {k} must not be calibrated"


def test_passive_preset_is_a_fixed_damper():
    p = load_params("passive")
    assert p.a1 == p.b1 == p.b2 == 0.0


def test_save_load_round_trip(tmp_path):
    p = load_params("paper").replace(delay_s=0.02, k_mount=5e4)
    save_params(p, tmp_path / "x.yaml", header="test")
    assert load_params(str(tmp_path / "x.yaml")) == p


def test_params_are_immutable():
    p = PlantParams()
    with pytest.raises(Exception):
        p.m_frame = 3.0


@pytest.mark.parametrize("data,msg", [
    ({"m_frame": -1.0}, "m_frame"),
    ({"k_spring": "soft"}, "k_spring"),
    ({"nonsense": 1.0}, "unknown"),
    ({"u_min": 5.0, "u_max": 1.0}, "u_max"),
    ({"x_stop": math.nan}, "x_stop"),
    ({"delay_s": 5.0}, "delay_s"),
])
def test_bad_parameters_are_refused(data, msg):
    full = {**load_params("paper").to_dict(nominal_only=True), **data}
    with pytest.raises(InputError, match=msg):
        params_from_mapping(full, "test.yaml")


def test_unknown_preset_names_the_known_ones():
    with pytest.raises(InputError, match="paper"):
        load_params("nope")


def _write_plant(path, data, extra_lines=""):
    path.write_text("".join(f"{k}: {v!r}\n" for k, v in data.items()) + extra_lines)
    return str(path)


@pytest.mark.parametrize("drop", [["k_spring"], ["u_max", "g_sky"], list(NOMINAL_KEYS[1:])])
def test_missing_keys_are_refused_by_name(tmp_path, drop):
    data = {k: v for k, v in load_params("paper").to_dict(nominal_only=True).items() if k not in drop}
    with pytest.raises(InputError, match="missing plant parameter") as exc:
        load_params(_write_plant(tmp_path / "p.yaml", data))
    msg = str(exc.value)
    assert all(k in msg for k in drop) and "\n" not in msg


@pytest.mark.parametrize("text", ["", "# only a comment\n"])
def test_empty_plant_file_is_refused(tmp_path, text):
    (tmp_path / "e.yaml").write_text(text)
    with pytest.raises(InputError, match="empty plant file"):
        load_params(str(tmp_path / "e.yaml"))


def test_duplicate_keys_are_refused_naming_key_and_lines(tmp_path):
    data = load_params("paper").to_dict(nominal_only=True)
    path = _write_plant(tmp_path / "d.yaml", data, "k_spring: 1950.0\n")
    with pytest.raises(InputError, match=r"line 24: key 'k_spring' appears twice \(first at line 2\)"):
        load_params(path)


def test_exponent_numbers_without_a_dot_are_numbers(tmp_path):
    """``2.682e5`` and ``3e2`` (the docs' own form) are floats, as in YAML 1.2, not strings."""
    save_params(load_params("paper"), tmp_path / "p.yaml")
    text = (tmp_path / "p.yaml").read_text()
    text = re.sub(r"(?m)^k_stop: .*$", "k_stop: 2.682e5", re.sub(r"(?m)^c_stop: .*$", "c_stop: 3e2", text))
    (tmp_path / "p.yaml").write_text(text)
    p = load_params(str(tmp_path / "p.yaml"))
    assert (p.k_stop, p.c_stop) == (268200.0, 300.0)


@pytest.mark.parametrize("value", ["449_9", "1:30", "0x1C2"])
def test_yaml_1_1_number_forms_are_not_numbers(tmp_path, value):
    """YAML 1.1 reads these as 4499, 90 and 450; under YAML 1.2 they are text, refused."""
    save_params(load_params("paper"), tmp_path / "p.yaml")
    text = re.sub(r"(?m)^k_spring: .*$", f"k_spring: {value}", (tmp_path / "p.yaml").read_text())
    (tmp_path / "p.yaml").write_text(text)
    with pytest.raises(InputError, match=rf"plant parameter 'k_spring': expected a number, got '{value}'"):
        load_params(str(tmp_path / "p.yaml"))


def test_presets_load_and_a_saved_file_round_trips(tmp_path):
    for name in ("paper", "passive"):
        p = load_params(name)
        save_params(p, tmp_path / f"{name}.yaml")
        assert load_params(str(tmp_path / f"{name}.yaml")) == p


def _outside(p):
    """A value just outside the documented range of catalogue parameter ``p``."""
    return p.high * 1.5 if p.high > 0 else p.low - 1.0


def test_effect_values_outside_the_catalogue_are_refused_unless_allowed(tmp_path):
    from seat_env.plant.effects import EFFECTS

    nominal = load_params("paper").to_dict(nominal_only=True)
    checked = 0
    for effect in EFFECTS.values():
        for p in effect.params:
            bad = _outside(p)
            if bad == getattr(PlantParams(), p.key) or (p.key.endswith("mass_ratio") and bad >= 1.0) or \
                    (p.key == "free_play_hold" and bad > 1.0):
                continue  # outside the catalogue and also impossible: refused by PlantParams itself
            path = _write_plant(tmp_path / f"{p.key}.yaml", {**nominal, p.key: bad})
            with pytest.raises(InputError, match=f"{p.key} = .* outside its documented range"):
                load_params(path)
            assert getattr(load_params(path, allow_out_of_range=True), p.key) == bad
            inside = {**nominal, **effect.typical()}
            assert load_params(_write_plant(tmp_path / "ok.yaml", inside)) == PlantParams(**inside)
            checked += 1
    assert checked >= 8


def test_issue_examples_are_refused(tmp_path):
    nominal = load_params("paper").to_dict(nominal_only=True)
    for key, value in (("body_f_hz", 100.0), ("free_play_m", 2.0)):
        with pytest.raises(InputError, match=key):
            load_params(_write_plant(tmp_path / "x.yaml", {**nominal, key: value}))

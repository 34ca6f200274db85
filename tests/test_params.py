import math

import pytest
import yaml

from seat_env.errors import InputError
from seat_env.params import NOMINAL_KEYS, TABLE1, PlantParams, load_params, params_from_mapping, save_params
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
    with pytest.raises(InputError, match=msg):
        params_from_mapping(data, "test.yaml")


def test_unknown_preset_names_the_known_ones():
    with pytest.raises(InputError, match="paper"):
        load_params("nope")

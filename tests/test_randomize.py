"""Domain randomisation: parsing, draws in info, determinism, the drawn plant is the one simulated."""

import numpy as np
import pytest

from seat_env.env import SeatSuspensionEnv
from seat_env.errors import InputError
from seat_env.params import load_params
from seat_env.randomize import Randomization

SPEC = {"control_delay.delay_s": [0.0, 0.08], "human_body": {"body_mass_ratio": [0.0, 0.7]}, "x_stop": [0.9, 1.4],
        "k_stop": {"dist": "loguniform", "low": 0.5, "high": 2.0}}


def test_draws_are_in_info_and_follow_the_seed():
    env = SeatSuspensionEnv(episode_s=2.5, randomize=SPEC)
    _, a = env.reset(seed=4)
    _, b = env.reset(seed=4)
    _, c = env.reset(seed=5)
    assert a["randomized"] == b["randomized"] != c["randomized"]
    d = a["randomized"]
    assert set(d) == {"control_delay.delay_s", "human_body.body_mass_ratio", "x_stop", "k_stop"}
    paper = load_params("paper")
    assert 0.0 <= d["control_delay.delay_s"] <= 0.08 and 0.0 <= d["human_body.body_mass_ratio"] <= 0.7
    assert 0.9 * paper.x_stop <= d["x_stop"] <= 1.4 * paper.x_stop          # relative for nominal fields
    assert 0.5 * paper.k_stop <= d["k_stop"] <= 2.0 * paper.k_stop
    p, d = env.episode_params, c["randomized"]                              # the last reset's plant
    assert p.delay_s == d["control_delay.delay_s"] and p.x_stop == d["x_stop"]
    assert p.body_f_hz == 2.5 and env.params.x_stop == paper.x_stop        # others typical; the env's own kept


def test_a_randomised_episode_equals_the_fixed_plant_it_drew():
    env = SeatSuspensionEnv(episode_s=3.0, randomize=SPEC)
    obs, info = env.reset(seed=9)
    fixed = SeatSuspensionEnv(plant=env.episode_params, episode_s=3.0)
    o2, _ = fixed.reset(options={"load_kg": info["load_kg"], "rms_ms2": info["rms_ms2"],
                                 "excitation_seed": info["excitation_seed"]})
    assert np.array_equal(obs, o2)
    for k in range(250):
        u = np.array([(k % 7) * 1.3], np.float32)
        a, b = env.step(u), fixed.step(u)
        assert np.array_equal(a[0], b[0]) and a[1] == b[1]


def test_draws_spread_over_the_range_and_leave_the_unrandomised_stream_alone():
    env = SeatSuspensionEnv(episode_s=2.5, randomize={"control_delay.delay_s": [0.0, 0.08]})
    delays = [env.reset(seed=s)[1]["randomized"]["control_delay.delay_s"] for s in range(200)]
    assert 0.0 <= min(delays) < 0.01 and 0.07 < max(delays) <= 0.08
    plain, rnd = SeatSuspensionEnv(episode_s=2.5), SeatSuspensionEnv(episode_s=2.5, randomize={"x_stop": [1, 1]})
    a, b = plain.reset(seed=3)[1], rnd.reset(seed=3)[1]
    assert (a["load_kg"], a["rms_ms2"], a["excitation_seed"]) == (b["load_kg"], b["rms_ms2"], b["excitation_seed"])
    assert "randomized" not in a


@pytest.mark.parametrize("spec,match", [
    ({"warp.delay_s": [0, 1]}, "unknown effect"),
    ({"control_delay.lag": [0, 1]}, "no parameter"),
    ({"u_max": [0.9, 1.1]}, "neither"),
    ({"x_stop": [1.4, 0.9]}, "above high"),
    ({"x_stop": {"dist": "gamma", "low": 1, "high": 2}}, "unknown distribution"),
    ({"x_stop": {"dist": "loguniform", "low": 0, "high": 2}}, "low > 0"),
    ({"x_stop": {"dist": "normal", "mean": 1}}, "mean and std"),
    ({"control_delay.delay_s": [0.0, 0.9]}, "at most"),
    ({"x_stop": 3}, "expected"),
])
def test_bad_specs_are_one_line_errors(spec, match):
    with pytest.raises(InputError, match=match) as exc:
        Randomization(spec, load_params("paper"))
    assert "\n" not in str(exc.value)


def test_set_overrides_give_the_nested_form():
    from seat_env.config import parse_overrides

    over = parse_overrides(["env.randomize.control_delay.delay_s=[0.0, 0.08]", "env.randomize.x_stop=[0.9,1.4]"])
    r = Randomization(over["env"]["randomize"], load_params("paper"))
    assert r.keys() == ("control_delay.delay_s", "x_stop")


def test_a_set_override_of_a_randomized_parameter_replaces_or_merges_the_configs_entry():
    pytest.importorskip("stable_baselines3")
    from seat_env.agents.training import load_train_config

    cfg = load_train_config("ppo", "ppo-robust", ["env.randomize.control_delay.delay_s=[0.0,0.02]",
                                                  "env.randomize.mount_compliance.k_mount.high=1.0e5"])
    spec = cfg["env"]["randomize"]
    assert spec["control_delay.delay_s"] == [0.0, 0.02] and "control_delay" not in spec
    assert spec["mount_compliance.k_mount"]["high"] == 1.0e5
    assert spec["mount_compliance.k_mount"]["dist"] == "loguniform"
    assert list(spec)[0] == "control_delay.delay_s"  # the draw order is the config's

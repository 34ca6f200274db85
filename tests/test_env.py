"""SeatSuspension-v0: API conformance, determinism, robustness, rewards, rendering."""

import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest
import yaml

import seat_env  # noqa: F401
from seat_env.config import config_path
from seat_env.env import SeatSuspensionEnv
from seat_env.errors import InputError


def test_gymnasium_env_checker():
    from gymnasium.utils.env_checker import check_env

    env = gym.make("SeatSuspension-v0")
    check_env(env.unwrapped, skip_render_check=False)


def test_sb3_env_checker():
    pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.env_checker import check_env

    check_env(SeatSuspensionEnv(), warn=True)


def test_registration_and_time_limit():
    env = gym.make("SeatSuspension-v0")
    assert env.spec.max_episode_steps == 3000
    env.reset(seed=0)
    steps, trunc = 0, False
    while not trunc:
        _, _, term, trunc, _ = env.step(env.action_space.sample())
        assert not term
        steps += 1
    assert steps == 3000


def rollout(env, seed, n, actions):
    obs, info = env.reset(seed=seed)
    out = [obs]
    rewards = []
    for k in range(n):
        obs, r, *_ = env.step(actions[k])
        out.append(obs)
        rewards.append(r)
    return np.array(out), np.array(rewards), info


def test_same_seed_same_episode_bit_for_bit():
    acts = np.random.default_rng(0).uniform(0, 3, (300, 1)).astype(np.float32)
    a = rollout(gym.make("SeatSuspension-v0"), 42, 300, acts)
    b = rollout(gym.make("SeatSuspension-v0"), 42, 300, acts)
    c = rollout(gym.make("SeatSuspension-v0"), 43, 300, acts)
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1]) and a[2] == b[2]
    assert not np.array_equal(a[0], c[0])


def test_episode_randomisation_and_reset_options():
    env = SeatSuspensionEnv()
    loads = {env.reset(seed=s)[1]["load_kg"] for s in range(20)}
    assert min(loads) >= 55 and max(loads) <= 90 and len(loads) == 20
    _, info = env.reset(seed=1, options={"load_kg": 70.0, "rms_ms2": 1.5})
    assert info["load_kg"] == 70.0 and env.excitation().rms == pytest.approx(1.5)
    fixed = SeatSuspensionEnv(load_kg=60.0, rms_ms2=1.0)
    _, info = fixed.reset(seed=3)
    assert info["load_kg"] == 60.0 and info["rms_ms2"] == 1.0
    with pytest.raises(InputError, match="unknown option"):
        env.reset(options={"mass": 3})


def test_recorded_excitation_via_reset():
    env = SeatSuspensionEnv(record=True)
    a = np.sin(np.linspace(0, 60, 5001))
    env.reset(seed=0, options={"a_base": a})
    steps = 0
    while True:
        *_, trunc, _ = env.step(np.array([1.0], np.float32))
        steps += 1
        if trunc:
            break
    assert steps == 500
    np.testing.assert_array_equal(env.trajectory()["a_base"], a)


def test_actions_nan_inf_and_out_of_range():
    env = SeatSuspensionEnv()
    env.reset(seed=0)
    with pytest.raises(ValueError, match="NaN"):
        env.step(np.array([np.nan], np.float32))
    _, _, _, _, info = env.step(np.array([np.inf]))
    assert info["u_clipped"] and info["u_applied"] == pytest.approx(env.params.u_max)
    _, _, _, _, info = env.step(np.array([-5.0]))
    assert info["u_clipped"] and info["u_applied"] == env.params.u_min
    _, _, _, _, info = env.step(np.array([0.5 * env.params.u_max]))
    assert not info["u_clipped"]
    for bad in (np.array([1.0, 2.0]), None, "x", [[1.0], [2.0]]):
        with pytest.raises(ValueError, match="one voltage"):
            env.step(bad)


@pytest.mark.parametrize("kw, match", [({"control_hz": 0}, "control_hz"), ({"sample_hz": float("nan")}, "sample_hz"),
                                       ({"band_hz": (0.5, 600.0)}, "band_hz"), ({"band_hz": 5}, "band_hz")])
def test_bad_rates_and_band_are_refused(kw, match):
    with pytest.raises(InputError, match=match):
        SeatSuspensionEnv(**kw)


def test_reward_terms_in_info():
    env = SeatSuspensionEnv(rms_ms2=2.0, load_kg=55.0, stop_penalty=1.0)
    env.reset(seed=0)
    seen_stop = False
    for _ in range(1500):
        _, r, _, _, info = env.step(np.array([0.0], np.float32))
        assert r == pytest.approx(info["reward_wd"] + info["reward_stop"])
        assert info["reward_wd"] <= 0 and info["reward_stop"] <= 0
        seen_stop |= info["reward_stop"] < 0
        assert seen_stop == seen_stop and (info["reward_stop"] < 0) <= info["stop_contact"]
    assert seen_stop, "2 m/s^2 at 0 V should reach the stops"


def test_the_jitted_reward_equals_rewards_wdreward_and_a_custom_reward_fn_is_called():
    """The step kernel computes the default reward itself: the same numbers as
    WdReward on the step's statistics, the path every other reward_fn takes."""
    from seat_env.rewards import WdReward

    calls = []

    def mine(stats, wd_scale):
        calls.append(1)
        return WdReward(1.0, 0.3)(stats, wd_scale)

    kw = dict(rms_ms2=2.0, load_kg=55.0, normalize_wd=True, x_soft=0.006)
    fast = SeatSuspensionEnv(stop_penalty=1.0, stroke_penalty=0.3, **kw)
    slow = SeatSuspensionEnv(reward_fn=mine, **kw)
    for env in (fast, slow):
        env.reset(seed=3)
    rng = np.random.default_rng(0)
    for _ in range(800):
        a = rng.uniform(0, 10, 1).astype(np.float32)
        o1, r1, _, t1, i1 = fast.step(a)
        o2, r2, _, t2, i2 = slow.step(a)
        assert (r1, i1, t1) == (r2, i2, t2) and np.array_equal(o1, o2)
    assert len(calls) == 800 and i1["reward_stop"] < 0


def test_a_million_random_actions_do_not_blow_up():
    env = SeatSuspensionEnv(rms_ms2=(0.8, 2.0))
    rng = np.random.default_rng(1)
    lo, hi = env.action_space.low[0], env.action_space.high[0]
    actions = rng.uniform(lo, hi, (1_000_000, 1)).astype(np.float32)
    env.reset(seed=0)
    worst = 0.0
    for k in range(actions.shape[0]):
        obs, r, term, trunc, _ = env.step(actions[k])
        if not (r == r and r > -1e5):
            pytest.fail(f"reward {r} at step {k}")
        worst = max(worst, abs(float(obs[2])))
        if trunc:
            env.reset()
    assert np.all(np.isfinite(obs)) and worst < 0.1


def test_render_rgb_array():
    env = SeatSuspensionEnv(render_mode="rgb_array")
    env.reset(seed=0)
    for _ in range(50):
        env.step(env.action_space.sample())
    img = env.render()
    assert img.dtype == np.uint8 and img.ndim == 3 and img.shape[2] == 3 and img.std() > 0


def test_effects_through_make():
    env = gym.make("SeatSuspension-v0", effects={"control_delay": {"delay_s": 0.04}})
    assert env.unwrapped.params.delay_s == 0.04
    env.reset(seed=0)
    env.step(env.action_space.sample())
    with pytest.raises(InputError, match="unknown effect"):
        gym.make("SeatSuspension-v0", effects={"warp_drive": {}})


def test_env_defaults_match_configs_env_default_yaml():
    import inspect

    cfg = yaml.safe_load(config_path("env", "default").read_text())
    sig = inspect.signature(SeatSuspensionEnv.__init__)
    for key, value in cfg.items():
        default = sig.parameters[key].default
        assert (list(default) if isinstance(default, tuple) else default) == value, key


def test_bad_env_settings():
    with pytest.raises(InputError):
        SeatSuspensionEnv(control_hz=300.0)
    with pytest.raises(InputError):
        SeatSuspensionEnv(load_kg=(90.0, 55.0))
    with pytest.raises(InputError):
        SeatSuspensionEnv(plant="no-such-plant")


def test_import_is_light():
    code = ("import sys, seat_env; print(int('torch' in sys.modules), int('numba' in sys.modules), "
            "int('ray' in sys.modules), int('jax' in sys.modules))")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert res.stdout.split() == ["0", "0", "0", "0"], res.stdout + res.stderr


def test_episode_statistics_match_the_recorded_trajectory():
    """The kernel's books: s_tx exactly that of the recorded x_rel, TFE that of
    metrics.tfe on the recording (the same samples, summed in another order), stop
    contacts the steps whose info said so."""
    from seat_env import metrics

    env = SeatSuspensionEnv(record=True, episode_s=8.0, rms_ms2=2.0, load_kg=55.0)
    env.reset(seed=4)
    with pytest.raises(RuntimeError, match="reset"):
        SeatSuspensionEnv().episode_statistics()
    contacts, steps, done = 0, 0, False
    rng = np.random.default_rng(4)
    while not done:
        *_, done, info = env.step(rng.uniform(0.0, 1.0, 1))
        contacts += info["stop_contact"]
        steps += 1
        if steps == 100:
            early = env.episode_statistics()
    st = env.episode_statistics()
    tr = env.trajectory()
    assert np.isnan(early.tfe) and early.steps == 100   # still inside the start-up skip
    assert st.steps == steps == 800 and st.stop_contact_steps == contacts > 0
    assert st.s_tx_mm == metrics.s_tx_mm(tr["x_rel"]) == info["s_tx_mm"]
    assert st.tfe == pytest.approx(metrics.tfe(tr["a_seat"], tr["a_base"], env.sample_hz), rel=1e-12)
    assert st.tfe == st.wd_rms_seat / metrics.weighted_rms(tr["a_base"], env.sample_hz)
    env.reset(seed=5)
    assert env.episode_statistics().steps == 0 and env.episode_statistics().s_tx_mm == 0.0


def test_env_settings_are_one_validated_frozen_object():
    import dataclasses

    from seat_env.env_settings import EnvSettings

    s = EnvSettings(episode_s=3.0, control_hz=50.0, effects={"control_delay": {"delay_s": 0.04}})
    assert (s.samples_per_step, s.n_samples, s.params.delay_s, s.x_soft_m) == (20, 3001, 0.04, s.params.x_stop)
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.episode_s = 4.0
    with pytest.raises(InputError, match="control_hz"):
        dataclasses.replace(s, control_hz=300.0)
    a, b = SeatSuspensionEnv.from_settings(s), SeatSuspensionEnv(episode_s=3.0, control_hz=50.0,
                                                                effects={"control_delay": {"delay_s": 0.04}})
    assert a.settings == b.settings and a.control_hz == 50.0 and a.params == b.params
    for env in (a, b):
        env.reset(seed=9)
    for _ in range(150):
        oa, ra, _, ta, ia = a.step(np.array([3.0]))
        ob, rb, _, tb, ib = b.step(np.array([3.0]))
        assert np.array_equal(oa, ob) and (ra, ta, ia) == (rb, tb, ib)
    assert ta and a.episode_statistics() == b.episode_statistics()

"""The native VectorEnv: equal to N single envs step for step; SB3 adapter."""

import gymnasium as gym
import numpy as np
import pytest

import seat_env  # noqa: F401
from seat_env.env import SeatSuspensionEnv
from seat_env.errors import InputError
from seat_env.vector import SeatSuspensionVectorEnv


RANDOMIZE = {"control_delay.delay_s": [0.0, 0.08], "human_body.body_mass_ratio": [0.0, 0.7], "x_stop": [0.9, 1.4],
             "mount_compliance": {"k_mount": {"dist": "loguniform", "low": 2e4, "high": 3e5}},
             "f_coulomb": {"dist": "normal", "mean": 1.0, "std": 0.2, "low": 0.5, "high": 1.5}}


@pytest.mark.parametrize("n,randomize", [(3, None), (40, None), (3, RANDOMIZE), (40, RANDOMIZE)])
def test_vector_env_equals_single_envs_step_for_step(n, randomize):
    """Serial and threaded kernels, nominal and randomised plants (each sub-env its own draws)."""
    venv = gym.make_vec("SeatSuspension-v0", num_envs=n, episode_s=2.5, randomize=randomize)
    assert isinstance(venv, SeatSuspensionVectorEnv)
    singles = [SeatSuspensionEnv(episode_s=2.5, randomize=randomize) for _ in range(n)]
    obs, vinfo = venv.reset(seed=10)
    resets = [e.reset(seed=10 + i) for i, e in enumerate(singles)]
    assert np.array_equal(obs, np.stack([r[0] for r in resets]))
    if randomize:
        for key, values in vinfo["randomized"].items():
            assert np.array_equal(values, [r[1]["randomized"][key] for r in resets])
        assert len(set(vinfo["randomized"]["control_delay.delay_s"])) == n
    rng = np.random.default_rng(0)
    pending = [False] * n
    ends = 0
    for k in range(600):
        a = rng.uniform(-1, 4, (n, 1)).astype(np.float32)
        o, r, te, tr, info = venv.step(a)
        for i, e in enumerate(singles):
            if pending[i]:              # NEXT_STEP autoreset: this step resets, its action is ignored
                so, sr, st = e.reset()[0], 0.0, False
                pending[i] = False
            else:
                so, sr, _, st, _ = e.step(a[i])
                pending[i] = st
                ends += st
            assert np.array_equal(o[i], so) and r[i] == sr and tr[i] == st, (k, i)
    assert ends >= n  # episodes ended and restarted along the way


@pytest.mark.parametrize("lanes", [1, 3, 8])
def test_threaded_step_is_the_serial_step_however_the_work_is_shared(lanes):
    """vector_step with 1, 3 or 8 lanes of work sharing (more lanes than threads:
    lanes run one after another and take what the others left) equals the serial
    kernel, with episodes ending (then pending: not stepped) and a NaN refused."""
    from seat_env.simulate import VECTOR_FLAG, vector_step, vector_step_serial

    venv = SeatSuspensionVectorEnv(37, episode_s=2.1, randomize=RANDOMIZE)
    venv.reset(seed=3)
    rng = np.random.default_rng(lanes)
    state = [venv._W.copy(), venv._out.copy(), venv._autoreset.copy(), venv._steps_left.copy()]
    twin = [a.copy() for a in state]
    taken = np.zeros(8 * lanes, dtype=np.int64)
    ended = 0
    for k in range(venv.steps_per_episode + 3):
        u = rng.uniform(-1.0, 4.0, 37)
        if k == 60:
            u[5] = np.nan
        outs = []
        for kernel, (W, out, pending, left) in ((vector_step, state), (vector_step_serial, twin)):
            res, flags = venv._new_results()
            outs.append((kernel(W, venv._a_base, out, u, pending, left, True, res, flags, taken), res, flags))
        (r1, res1, fl1), (r2, res2, fl2) = outs
        assert r1 == r2 and (r1[0] == 5) == (k == 60)
        if r1[0] < 0:
            assert np.array_equal(res1, res2) and np.array_equal(fl1, fl2)
            ended += r1[1]
        assert all(np.array_equal(a, b) for a, b in zip(state, twin)), k
    assert ended == 37 and state[2].all() and fl1[VECTOR_FLAG.truncated].sum() == 0


def test_same_step_autoreset_gives_final_obs():
    venv = SeatSuspensionVectorEnv(2, autoreset_mode="same_step", episode_s=2.1)
    venv.reset(seed=0)
    for _ in range(210):
        obs, r, te, tr, info = venv.step(np.ones((2, 1)))
    assert tr.all() and "final_obs" in info and not np.array_equal(info["final_obs"], obs)
    assert venv.metadata["autoreset_mode"] == gym.vector.AutoresetMode.SAME_STEP


def test_vector_refusals():
    with pytest.raises(InputError):
        SeatSuspensionVectorEnv(0)
    venv = SeatSuspensionVectorEnv(2)
    venv.reset(seed=1)
    with pytest.raises(ValueError, match="env 1 is NaN"):
        venv.step(np.array([[1.0], [np.nan]]))
    with pytest.raises(ValueError, match="2 voltages"):
        venv.step(np.ones((2, 2)))


def test_an_unstable_sub_env_ends_the_run_in_one_line_as_the_single_env_does():
    """An excitation far beyond the plant's range drives a sub-env's state non-finite: the
    step refuses it, naming the sub-env, the time and its draw, instead of returning NaN
    rewards to the learner."""
    from seat_env.errors import UnstablePlantError

    env = SeatSuspensionVectorEnv(4, load_kg=(55.0, 90.0), rms_ms2=(150.0, 200.0), episode_s=30.0)
    env.reset(seed=0)
    with pytest.raises(UnstablePlantError, match=r"sub-env \d became non-finite at t = [\d.]+ s \(load [\d.]+ kg, "
                                                 r"[\d.]+ m/s\^2 rms\)"):
        for _ in range(env.steps_per_episode):
            env.step(np.zeros((4, 1)))
    single = SeatSuspensionEnv(load_kg=55.0, rms_ms2=200.0, episode_s=30.0)
    single.reset(seed=0)
    with pytest.raises(UnstablePlantError):
        for _ in range(3000):
            single.step([0.0])


def test_sb3_trains_on_the_adapter(tmp_path):
    pytest.importorskip("stable_baselines3")
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecEnv

    from seat_env.sb3 import make_sb3_vec_env

    vec = make_sb3_vec_env(4, seed=3, episode_s=3.0)
    assert isinstance(vec, VecEnv)
    obs = vec.reset()
    assert obs.shape == (4, 6)
    model = PPO("MlpPolicy", vec, n_steps=64, batch_size=64, n_epochs=1, seed=0, device="cpu", verbose=0)
    model.learn(total_timesteps=600)
    act, _ = model.predict(obs, deterministic=True)
    assert act.shape == (4, 1) and np.all(np.abs(act) <= 1.0)
    v = vec.volts(np.array([[-1.0], [1.0], [0.0], [5.0]]))
    p = vec.venv.params
    assert np.allclose(v[:, 0], [p.u_min, p.u_max, 0.5 * (p.u_min + p.u_max), p.u_max])


def test_episode_statistics_and_the_batch_evaluator_equal_single_envs():
    """The vector env's per-episode statistics are each single env's, bit for bit,
    and evaluate_batch is those episodes under the policy (recorded and noise
    excitations, per-episode seeds)."""
    from seat_env.env_settings import EnvSettings
    from seat_env.evaluation import EvalEpisode, evaluate_batch

    settings = EnvSettings(episode_s=3.0, rms_ms2=2.0, effects={"control_delay": {"delay_s": 0.02}})
    recorded = settings.noise([1.5], [77])[0]
    episodes = [EvalEpisode(55.0, rms_ms2=2.2, excitation_seed=5), EvalEpisode(90.0, a_base=recorded),
                EvalEpisode(70.0, rms_ms2=1.2, excitation_seed=6)]

    def policy(obs):
        return np.clip(0.3 + 5.0 * obs[:, 4] * np.sign(obs[:, 3]), 0.0, 1.0)[:, None]

    got = evaluate_batch(policy, episodes, settings, seeds=[3, 4, 5])
    for i, ep in enumerate(episodes):
        env = SeatSuspensionEnv.from_settings(settings)
        obs, _ = env.reset(seed=3 + i, options=ep.options())
        done = False
        while not done:
            obs, _, _, done, _ = env.step(policy(obs[None, :])[0])
        one = env.episode_statistics()
        assert (got.tfe[i], got.s_tx_mm[i], got.stop_contact_steps[i], got.steps[i]) == \
            (one.tfe, one.s_tx_mm, one.stop_contact_steps, one.steps), i
    assert got.steps.tolist() == [300] * 3 and np.all(np.isfinite(got.tfe)) and got.stop_contact_steps.sum() > 0
    with pytest.raises(InputError, match="rms_ms2 with excitation_seed"):
        evaluate_batch(policy, [EvalEpisode(55.0)], settings, seeds=0)
    with pytest.raises(InputError, match="not both"):
        SeatSuspensionVectorEnv(2, settings=settings, episode_s=4.0)


def test_the_kernel_stepper_steps_a_copy():
    venv = SeatSuspensionVectorEnv(3, episode_s=2.1)
    obs, _ = venv.reset(seed=0)
    run, rk4_per_step = venv.kernel_stepper()
    assert run(250) == 750 and rk4_per_step == venv.settings.samples_per_step * venv.settings.n_sub
    assert venv.episode_statistics().steps.tolist() == [0, 0, 0]   # the env itself did not move
    o, *_ = venv.step(np.ones((3, 1)))
    assert not np.array_equal(o, obs)

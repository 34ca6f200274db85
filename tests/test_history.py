"""The observation history (frame stack): one class for training, evaluation and deployment."""

import numpy as np
import pytest

from seat_env.history import ObsHistory


def test_history_repeats_the_first_observation_then_rolls():
    h = ObsHistory(3)
    a, b, c, d = (np.full(2, v, np.float32) for v in (1, 2, 3, 4))
    assert h.push(a).tolist() == [1, 1, 1, 1, 1, 1]
    assert h.push(b).tolist() == [1, 1, 1, 1, 2, 2]
    h.push(c)
    assert h.push(d).tolist() == [2, 2, 3, 3, 4, 4]
    h.clear()
    assert h.push(d).tolist() == [4] * 6
    one = ObsHistory(1)
    assert one.push(a) is a
    with pytest.raises(ValueError):
        ObsHistory(0)


def test_sb3_adapter_stacks_frames_and_restarts_them_at_episode_ends():
    pytest.importorskip("stable_baselines3")
    from seat_env.sb3 import make_sb3_vec_env

    vec = make_sb3_vec_env(2, seed=1, frame_stack=4, episode_s=2.05)
    plain = make_sb3_vec_env(2, seed=1, episode_s=2.05)
    assert vec.observation_space.shape == (24,)
    o, p = vec.reset(), plain.reset()
    assert np.array_equal(o, np.tile(p, 4))
    frames = [p]
    for k in range(205):
        act = np.full((2, 1), 0.3 if k % 2 else -0.5)
        vec.step_async(act)
        plain.step_async(act)
        (o, _, done, info), (p, _, pdone, pinfo) = vec.step_wait(), plain.step_wait()
        assert np.array_equal(done, pdone)
        if done.any():
            last = [pinfo[i]["terminal_observation"] for i in range(2)]
            expect = np.concatenate([f for f in frames[-3:]] + [np.stack(last)], axis=1)
            assert np.array_equal(np.stack([info[i]["terminal_observation"] for i in range(2)]), expect)
            assert np.array_equal(o, np.tile(p, 4))          # the new episode starts with a fresh history
            break
        frames.append(p)
        assert np.array_equal(o, np.concatenate(([frames[0]] * 4 + frames[1:])[-4:], axis=1))
    else:
        pytest.fail("no episode ended")

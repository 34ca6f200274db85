"""Gymnasium finds SeatSuspension-v0 the two documented ways, from a fresh interpreter in a
project that has not imported seat_env; nothing registers it at interpreter start."""

import subprocess
import sys

import pytest

MODULE_PATH = ("import gymnasium as gym, sys\n"
               "assert 'seat_env' not in sys.modules\n"
               "assert 'SeatSuspension-v0' not in gym.registry, 'registered at interpreter start'\n"
               "env = gym.make('seat_env:SeatSuspension-v0')\n"
               "o, _ = env.reset(seed=1)\n"
               "print(env.unwrapped.__class__.__name__, o.shape, env.spec.max_episode_steps)\n")

REGISTER_ENVS = ("import gymnasium as gym, sys\n"
                 "assert 'SeatSuspension-v0' not in gym.registry, 'registered at interpreter start'\n"
                 "import seat_env\n"
                 "gym.register_envs(seat_env)\n"
                 "env = gym.make('SeatSuspension-v0')\n"
                 "o, _ = env.reset(seed=1)\n"
                 "venv = gym.make_vec('SeatSuspension-v0', num_envs=3)\n"
                 "ov, _ = venv.reset(seed=1)\n"
                 "print(env.unwrapped.__class__.__name__, o.shape, type(venv).__name__, ov.shape)\n")


@pytest.mark.parametrize("code, expected", [
    (MODULE_PATH, "SeatSuspensionEnv (6,) 3000"),
    (REGISTER_ENVS, "SeatSuspensionEnv (6,) SeatSuspensionVectorEnv (3, 6)"),
], ids=["module-path", "register-envs"])
def test_documented_ways_from_a_fresh_interpreter(tmp_path, code, expected):
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == expected


def test_the_docstrings_name_both_ways():
    import seat_env
    import seat_env.registration as reg

    for doc in (seat_env.__doc__, reg.__doc__):
        assert 'gym.make("seat_env:SeatSuspension-v0")' in doc and "gym.register_envs(seat_env)" in doc

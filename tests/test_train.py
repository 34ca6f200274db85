"""Short training runs of every algorithm: TensorBoard events, checkpoints, loadable models."""

import json

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from seat_env.agents.policy import PolicyAgent, read_metadata  # noqa: E402
from seat_env.agents.training import train  # noqa: E402
from seat_env.errors import InputError  # noqa: E402

from conftest import run_main  # noqa: E402

SHORT = ["eval.every_steps=800", "eval.duration_s=4", "eval.loads=[55.0]", "eval.rms=[1.36]",
         "checkpoint_every=800", "env.episode_s=4"]


@pytest.mark.parametrize("algo,extra", [
    ("ppo", ["hyper.n_steps=256", "hyper.batch_size=128", "hyper.n_epochs=2"]),
    ("sac", ["hyper.learning_starts=200", "hyper.buffer_size=5000", "hyper.batch_size=64"]),
    ("td3", ["hyper.learning_starts=200", "hyper.buffer_size=5000", "hyper.batch_size=64"]),
])
def test_short_training_writes_logs_and_a_loadable_model(tmp_path, algo, extra):
    rec = train(algo, overrides=SHORT + extra, total_timesteps=1600, n_envs=2, seed=3, logdir=str(tmp_path / algo),
                progress=False)
    run = tmp_path / algo
    events = list(run.rglob("events.out.tfevents.*"))
    assert events and sum(e.stat().st_size for e in events) > 0
    assert list((run / "checkpoints").glob("*.zip"))
    meta = read_metadata(run / "final.zip")
    assert meta["algo"] == algo and meta["seed"] == 3
    agent = PolicyAgent.load(run / "final.zip")
    a = agent.act(np.zeros(6, np.float32))
    assert agent.u_min <= float(a[0]) <= agent.u_max
    assert rec["evaluations"] and "tfe" in rec["evaluations"][-1]["rows"][0]
    tags = _tb_tags(events)
    assert any(t.startswith("physical/tfe_") for t in tags), tags


def _tb_tags(events):
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    tags = set()
    for e in events:
        acc = EventAccumulator(str(e))
        acc.Reload()
        tags |= set(acc.Tags()["scalars"])
    return tags


def test_training_is_reproducible_under_seed(tmp_path):
    kw = dict(overrides=SHORT + ["hyper.n_steps=128", "hyper.batch_size=64", "hyper.n_epochs=1"],
              total_timesteps=512, n_envs=2, seed=5, progress=False)
    a = train("ppo", logdir=str(tmp_path / "a"), **kw)
    b = train("ppo", logdir=str(tmp_path / "b"), **kw)
    assert a["evaluations"][-1]["rows"] == b["evaluations"][-1]["rows"]


def test_train_cli_and_refusals(tmp_path, capsys):
    res = run_main(capsys, "train", "--algo", "ppo", "--total-timesteps", "512", "--n-envs", "2", "--seed", "1",
                  "--logdir", str(tmp_path / "cli"), "--no-progress",
                  *[f"--set={o}" for o in SHORT + ["hyper.n_steps=128", "hyper.batch_size=64", "hyper.n_epochs=1"]])
    assert res.returncode == 0, res.stderr
    assert (tmp_path / "cli" / "final.zip").exists()
    assert json.loads((tmp_path / "cli" / "train.json").read_text())["total_timesteps"] == 512
    res = run_main(capsys, "train", "--algo", "ppo", "--logdir", str(tmp_path / "cli"))
    assert res.returncode == 2 and "not empty" in res.stderr
    res = run_main(capsys, "train", "--algo", "ppo", "--set", "nonsense")
    assert res.returncode == 2 and "key=value" in res.stderr
    with pytest.raises(InputError):
        train("a2c")


def test_evaluate_cli_takes_a_policy_zip(tmp_path, capsys):
    train("ppo", overrides=SHORT + ["hyper.n_steps=128", "hyper.batch_size=64", "hyper.n_epochs=1"],
          total_timesteps=256, n_envs=2, seed=1, logdir=str(tmp_path / "p"), progress=False)
    out = tmp_path / "e.json"
    res = run_main(capsys, "evaluate", "--agent", str(tmp_path / "p" / "final.zip"), "--load", "55", "--rms", "1.36",
                  "--duration", "12", "--seed", "2", "--json", str(out))
    assert res.returncode == 0, res.stderr
    assert json.loads(out.read_text())["agent"]["algo"] == "ppo"
    bad = tmp_path / "bad.zip"
    bad.write_text("not a zip")
    res = run_main(capsys, "evaluate", "--agent", str(bad), "--load", "55", "--rms", "1", "--duration", "12", "--seed", "1")
    assert res.returncode == 2 and "not a zip" in res.stderr


def test_a_bad_hyperparameter_is_one_line_and_exponents_are_numbers(tmp_path, capsys):
    from seat_env.cli import main
    from seat_env.config import parse_overrides

    assert parse_overrides(["hyper.learning_rate=1e-4"]) == {"hyper": {"learning_rate": 1e-4}}
    assert parse_overrides(["env.plant=paper"]) == {"env": {"plant": "paper"}}
    code = main(["train", "--algo", "ppo", "--set", "hyper.learning_rate=fast", "--n-envs", "1", "--no-progress",
                 "--logdir", str(tmp_path / "run")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "learning_rate" in err[0], err
    assert not (tmp_path / "run").exists()


def test_a_longer_frame_stack_starts_as_the_warm_start_policy(tmp_path):
    """best.zip (frame stack 1) starts a frame-stack-3 run as itself: its input
    weights on the newest frame, zeros on the older ones (no learning here: lr 0)."""
    import gymnasium as gym

    from seat_env.agents.policy import widen_frames

    train("ppo", overrides=SHORT + ["frame_stack=3", "hyper.n_steps=64", "hyper.batch_size=64", "hyper.n_epochs=1",
                                    "hyper.learning_rate=0.0"],
          total_timesteps=128, n_envs=2, seed=3, logdir=str(tmp_path / "fs3"), progress=False,
          warm_start="seat_env/agents/pretrained/best.zip")
    assert read_metadata(tmp_path / "fs3" / "final.zip")["frame_stack"] == 3
    wide = PolicyAgent.load(tmp_path / "fs3" / "final.zip")
    base = PolicyAgent.load("seat_env/agents/pretrained/best.zip")
    env = gym.make("SeatSuspension-v0", episode_s=3.0).unwrapped
    obs, _ = env.reset(seed=7, options={"load_kg": 90.0, "rms_ms2": 1.91})
    u_base, u_wide = [], []
    for _ in range(300):  # the same observations to both (float32 sums may round differently)
        u_base.append(float(base.act(obs)[0]))
        u_wide.append(float(wide.act(obs)[0]))
        obs, _, _, truncated, _ = env.step(np.float32([u_base[-1]]))
        if truncated:
            break
    assert np.ptp(u_base) > 1.0  # the policy does act
    assert np.max(np.abs(np.subtract(u_base, u_wide))) < 1e-5
    with pytest.raises(InputError, match="cannot start"):
        widen_frames({}, {}, 3, 1)


def test_the_memory_estimate_counts_envs_buffer_and_monitoring():
    from seat_env.agents.training.algorithms import algorithm
    from seat_env.agents.training.budget import training_bytes
    from seat_env.memory import VECTOR_BYTES_PER_SAMPLE
    from seat_env.agents.training import load_train_config

    cfg = load_train_config("ppo")
    need, what = training_bytes(algorithm("ppo"), cfg, 8)
    episode = int(round(cfg["env"]["episode_s"] * 1000.0)) + 1
    monitor = len(cfg["eval"]["loads"]) * len(cfg["eval"]["rms"]) * (int(round(cfg["eval"]["duration_s"] * 1000)) + 1)
    buffer = cfg["hyper"]["n_steps"] * 8 * (6 + 7) * 4.0
    assert need == 8 * episode * VECTOR_BYTES_PER_SAMPLE + buffer + monitor * VECTOR_BYTES_PER_SAMPLE
    assert "8 envs x 30 s episodes" in what and "PPO buffer of 8 envs x n_steps 1024" in what
    sac = load_train_config("sac", overrides=["hyper.buffer_size=1000"])
    need_sac, _ = training_bytes(algorithm("sac"), sac, 1)
    assert need_sac - 1000 * (2 * 6 + 4) * 4.0 == (episode + monitor) * VECTOR_BYTES_PER_SAMPLE


def test_the_config_chooses_the_trainer(tmp_path):
    """``trainer`` (default sb3) picks what runs the plan; an unknown one is one line, before any work."""
    from seat_env.agents.training.plan import fresh_plan
    from seat_env.agents.training.sb3_trainer import SB3Trainer
    from seat_env.agents.training.trainer import trainer_for

    assert isinstance(trainer_for(fresh_plan("sac", logdir=str(tmp_path / "a"))), SB3Trainer)
    with pytest.raises(InputError, match="trainer 'fast' is unknown .*use sb3"):
        train("ppo", overrides=["trainer=fast"], logdir=str(tmp_path / "b"), progress=False)
    assert not (tmp_path / "b").exists()


CONFIG_FAULTS = [
    ("eval:\n  every_steps: 0\n", "eval.every_steps must be a whole number >= 1, got 0"),
    ("eval:\n  rms: [1.02, abc]\n", "eval.rms must be a positive number, got 'abc'"),
    ("hyper:\n  gamma: 1.5\n", r"hyper.gamma must be in \(0, 1\], got 1.5"),
    ("obs_scale: [1, 2]\n", "obs_scale must list 6 numbers"),
    ("obs_scale: [2.0, 2.0, 0.0, 0.1, 0.1, 10.0]\n", "obs_scale must be a positive number, got 0.0"),
    ("env:\n  stop_penalti: 1.0\n", r"unknown key 'env.stop_penalti' \(nearest: stop_penalty"),
    ("n_envz: 8\n", r"unknown key 'n_envz' \(nearest: n_envs"),
    ("checkpoint_every: -5\n", "checkpoint_every must be a whole number >= 1, got -5"),
]


@pytest.mark.parametrize("change, needle", CONFIG_FAULTS)
def test_a_config_file_is_checked_whole_before_training(tmp_path, change, needle):
    """A wrong value or key in the config file is one line naming the file and the key, before
    anything is built (no log folder)."""
    import yaml

    from seat_env.agents.training import load_train_config

    cfg = load_train_config("ppo")
    for key, value in yaml.safe_load(change).items():
        cfg[key] = {**cfg[key], **value} if isinstance(value, dict) and isinstance(cfg.get(key), dict) else value
    path = tmp_path / "c.yaml"
    path.write_text(yaml.safe_dump(cfg))
    with pytest.raises(InputError, match=needle) as exc:
        load_train_config("ppo", str(path))
    assert str(path) in str(exc.value) and "\n" not in str(exc.value)

"""Training survives interruption: SIGINT saves interrupted.zip and closes the
TensorBoard file; --resume continues the same run; a bad --set key creates nothing."""

import os
import signal
import subprocess
import sys
import time

import pytest

pytest.importorskip("stable_baselines3")

from seat_env.agents.policy import read_metadata  # noqa: E402
from seat_env.agents.training import train  # noqa: E402
from seat_env.errors import InputError  # noqa: E402

SHORT = ["eval.every_steps=512", "eval.duration_s=3", "eval.loads=[55.0]", "eval.rms=[1.36]",
         "checkpoint_every=100000", "env.episode_s=3", "hyper.n_steps=128", "hyper.batch_size=128",
         "hyper.n_epochs=1"]


def _tb_steps(run_dir):
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    steps = {}
    for e in sorted(run_dir.rglob("events.out.tfevents.*")):
        acc = EventAccumulator(str(e))
        acc.Reload()
        steps[e] = sorted({ev.step for tag in acc.Tags()["scalars"] for ev in acc.Scalars(tag)})
    return steps


@pytest.mark.parametrize("trainer", ["batched", "jax"])
def test_sigint_saves_and_resume_continues_the_run(tmp_path, trainer):
    """ppo.yaml's trainer (batched) and the JAX trainer, whose Adam state lives in the
    torch optimiser that the zip saves."""
    from stable_baselines3.common.callbacks import BaseCallback

    if trainer == "jax":
        pytest.importorskip("jax")

    class CtrlC(BaseCallback):
        def _on_step(self):
            if self.num_timesteps >= 700 and not getattr(self, "sent", False):
                self.sent = True
                os.kill(os.getpid(), signal.SIGINT)  # as Ctrl-C would
            return True

    run = tmp_path / "run"
    rec = train("ppo", overrides=[*SHORT, f"trainer={trainer}"], total_timesteps=1536, n_envs=2, seed=4,
                logdir=str(run), progress=False, callbacks=[CtrlC()])
    assert rec["interrupted"] == "SIGINT" and 700 <= rec["timesteps"] < 1536
    stopped = read_metadata(run / "interrupted.zip")["timesteps"]
    assert stopped == rec["timesteps"] and not (run / "final.zip").exists()
    first = _tb_steps(run)
    assert first and max(max(s) for s in first.values() if s) <= stopped

    again = train(None, progress=False, resume=str(run))
    assert "interrupted" not in again and again["total_timesteps"] == 1536
    assert read_metadata(run / "final.zip")["timesteps"] == 1536
    assert read_metadata(run / "final.zip")["trainer"] == trainer
    assert [p.name for p in run.iterdir() if p.name.startswith("tb")] == ["tb_1"]  # one TensorBoard run
    later = {e: s for e, s in _tb_steps(run).items() if e not in first}
    assert later and min(min(s) for s in later.values() if s) > stopped  # the step axis goes on
    assert [h["timesteps"] for h in again["evaluations"]][:1] == [1024]  # the schedule goes on too
    with pytest.raises(InputError, match=r"already trained for \d+ steps"):
        train(None, progress=False, resume=str(run))


def test_bad_set_key_names_the_nearest_and_creates_nothing(tmp_path):
    with pytest.raises(InputError, match=r"--set hyper.learning_rat: unknown key 'learning_rat' in hyper "
                                         r"\(nearest: learning_rate"):
        train("ppo", overrides=["hyper.learning_rat=1e-4"], total_timesteps=100, logdir=str(tmp_path / "r"))
    assert list(tmp_path.iterdir()) == []


def test_resume_needs_a_run_folder(tmp_path):
    with pytest.raises(InputError, match="no run.json"):
        train(None, resume=str(tmp_path))


@pytest.mark.parametrize("change, needle", [
    ({"total_timesteps": "x"}, "total_timesteps must be a whole number, got 'x'"),
    ({"algo": None}, "lacks algo"),
])
def test_a_hand_edited_run_file_is_one_line(tmp_path, change, needle):
    import json

    record = {"algo": "ppo", "name": "r", "total_timesteps": 1000, "n_envs": 2, "seed": 1, "config": {}}
    record.update(change)
    record = {k: v for k, v in record.items() if v is not None}
    (tmp_path / "run.json").write_text(json.dumps(record))
    with pytest.raises(InputError, match=needle):
        train(None, resume=str(tmp_path))


@pytest.mark.slow
def test_killed_cli_run_resumes(tmp_path):
    exe = os.path.join(os.path.dirname(sys.executable), "seat-env")
    run = tmp_path / "run"
    args = ["train", "--algo", "ppo", "--total-timesteps", "20000", "--n-envs", "2", "--logdir", str(run),
            "--no-progress", *[a for kv in SHORT for a in ("--set", kv)]]
    proc = subprocess.Popen([exe, *args], stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 120
    while time.time() < deadline and not list(run.rglob("events.out.tfevents.*")):
        time.sleep(0.5)
    time.sleep(3.0)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 143 and "Traceback" not in err and "--resume" in err, err
    stopped = read_metadata(run / "interrupted.zip")["timesteps"]
    assert 0 < stopped < 20000
    res = subprocess.run([exe, "train", "--resume", str(run), "--no-progress"], capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    assert read_metadata(run / "final.zip")["timesteps"] == 20000


@pytest.mark.parametrize("name", ["../x", "a/b", ".."])
def test_run_name_cannot_leave_runs(tmp_path, name, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(InputError, match="plain folder name"):
        train("ppo", name=name, total_timesteps=100)
    assert list(tmp_path.iterdir()) == []

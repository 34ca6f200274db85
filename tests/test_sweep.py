"""`seat-env sweep` on a local Ray (2 CPUs): outputs, refusals, the missing-Ray line,
validation scoring against the front benchmark, and the two fault tests (slow).

Which Ray: the end-to-end sweep runs on a machine in the state that used to break
it (a live head started by ``ray start`` and recorded in ``ray_current_cluster``,
``RAY_ADDRESS`` naming a dead address) and must start its own Ray and say so;
``--address`` joins the live head; unreachable addresses, a stale
``ray_current_cluster`` among them, are one line and exit 2.
Every Ray here lives in a private temp dir and is stopped by its test."""

from __future__ import annotations

import csv
import json
import os
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest

from seat_env import schemas
from seat_env.cli import main as cli_main

ray = pytest.importorskip("ray", reason="the sweep extra (Ray Tune) is not installed")

ROOT = Path(__file__).resolve().parents[1]
TINY = {"n_envs": 4, "hyper.n_steps": 256, "hyper.batch_size": 256, "eval.duration_s": 5.0,
        "eval.every_steps": 10 ** 7, "checkpoint_every": 10 ** 7}


#: Validation on two of the six front points (55 kg at the lowest and highest intensity) in 5 s
#: runs: every family's front and the policy's intervals over two seeds, on fewer runs.
TINY_VALIDATION = {"duration_s": 5.0, "seeds": [32001, 32002], "loads": [55.0], "rms": [1.02, 1.91]}


def tiny_config(tmp_path: Path, total: int, trials: int = 2, **extra) -> Path:
    cfg = {"algo": "ppo", "total_timesteps": total, "trials": trials, "set": TINY, "eval_every": 2048,
           "validation": TINY_VALIDATION, **extra}
    p = tmp_path / "tiny.yaml"
    p.write_text(json.dumps(cfg))
    return p


def sweep_cmd(cfg: Path, out: Path, *extra: str) -> list[str]:
    exe = Path(sys.executable).with_name("seat-env")
    return [str(exe), "sweep", str(cfg), "--out", str(out), "--quiet", *extra]


def env(**extra: str) -> dict:
    return {**os.environ, "RAY_USAGE_STATS_ENABLED": "0", **extra}


#: An address where no Ray runs (nothing listens on port 1).
DEAD = "127.0.0.1:1"
LOCAL_LINE = "Ray: local, started for this run, 2 CPUs"


def free_ports(n: int) -> list[int]:
    socks = [socket.socket() for _ in range(n)]
    for s in socks:
        s.bind(("127.0.0.1", 0))
    ports = [s.getsockname()[1] for s in socks]
    for s in socks:
        s.close()
    return ports


def stale_temp_dir(root: Path) -> Path:
    """A Ray temp dir (for RAY_TMPDIR) whose ``ray_current_cluster`` names a dead head, as a
    head that crashed without ``ray stop`` leaves it."""
    (root / "ray").mkdir(parents=True)
    (root / "ray" / "ray_current_cluster").write_text(DEAD)
    return root


@pytest.fixture(scope="module")
def live_head(hermetic_environment):
    """A Ray head as a cluster user starts it (``ray start --head``, 1 CPU), in a private
    temp dir and on free ports; yields ``(its address, its RAY_TMPDIR)`` and is stopped at
    the end (SIGTERM to the blocking ``ray start``, then whatever is left of its session)."""
    root = Path(tempfile.mkdtemp(prefix="head-", dir=hermetic_environment))
    dash, client, agent = free_ports(3)
    cmd = [str(Path(sys.executable).with_name("ray")), "start", "--head", "--block", "--port=0", "--num-cpus=1",
           f"--temp-dir={root / 'ray'}", "--include-dashboard=false", "--disable-usage-stats",
           f"--dashboard-port={dash}", f"--ray-client-server-port={client}", f"--dashboard-agent-listen-port={agent}"]
    with open(root / "head.log", "wb") as log:
        proc = subprocess.Popen(cmd, env=env(RAY_TMPDIR=str(root)), stdout=log, stderr=subprocess.STDOUT,
                                start_new_session=True)
    try:
        recorded = root / "ray" / "ray_current_cluster"
        wait_for(lambda: recorded.is_file() and recorded.read_text().strip(), 240, proc)
        yield recorded.read_text().strip(), root
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=90)
        except subprocess.TimeoutExpired:
            pass
        kill_session(proc)


def kill_session(proc: subprocess.Popen) -> None:
    """SIGKILL every process left in the session ``proc`` leads (its local Ray)."""
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                sid = int((d / "stat").read_text().rsplit(")", 1)[1].split()[3])
            except (OSError, IndexError, ValueError):
                continue
            if sid == proc.pid:
                try:
                    os.kill(int(d.name), signal.SIGKILL)
                except ProcessLookupError:
                    pass


def trial_dirs(out: Path) -> list[Path]:
    return sorted((out / "tune").glob("run_trial_*"))


def reports(trial: Path) -> list[dict]:
    f = trial / "result.json"
    return [json.loads(x) for x in f.read_text().splitlines() if x.strip()] if f.is_file() else []


def wait_for(cond, timeout: float, proc: subprocess.Popen):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        got = cond()
        if got:
            return got
        assert proc.poll() is None, "the sweep ended before the fault could be injected"
        time.sleep(0.2)
    raise AssertionError("timed out waiting for the sweep")


def read_results(out: Path) -> tuple[list[dict], dict]:
    with open(out / "results.csv") as fh:
        rows = list(csv.DictReader(fh))
    return rows, json.loads((out / "results.json").read_text())


def assert_all_done_once(out: Path, n: int) -> dict:
    rows, record = read_results(out)
    assert [r["status"] for r in rows] == ["done"] * n
    assert len({r["trial_id"] for r in rows}) == n and sorted(int(r["seed"]) for r in rows) == list(range(1, n + 1))
    for t in record["trials"]:
        steps = [h["timesteps"] for h in t["history"]]
        assert steps == sorted(set(steps)), steps  # no evaluation reported twice
    return record


# ----------------------------------------------------------------------------- without Ray

def test_import_of_the_package_and_the_sweep_module_loads_neither_ray_nor_torch():
    code = "import sys, seat_env, seat_env.sweep, seat_env.cli; print(int('ray' in sys.modules), int('torch' in sys.modules))"
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert res.stdout.split() == ["0", "0"], res.stdout + res.stderr


def test_missing_ray_is_one_line_naming_the_extra(tmp_path, monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "ray", None)
    out = tmp_path / "out"
    assert cli_main(["sweep", str(tiny_config(tmp_path, 2048)), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and 'pip install -c constraints.txt "seat-env[sweep]"' in err
    assert not out.exists()


@pytest.mark.parametrize("change, words", [
    ({"validation": {"seeds": [31001, 32002]}}, "benchmark seeds"),
    ({"space": {"hyper.learning_rate": {"normal": [0, 1]}}}, "space.hyper.learning_rate"),
    ({"space": {"hyper.learning_rate": {"loguniform": [1e-3, 1e-4]}}}, "lo < hi"),
    ({"metric": "tfe"}, "metric must be one of"),
    ({"trials": 0}, "trials must be an integer"),
    ({"seeds": [1, 2]}, "unknown key(s) seeds"),
    ({"set": {"seed": 3}}, "seeds come from trials"),
    ({"algo": "dqn"}, "algo must be one of"),
])
def test_bad_sweep_configs_are_one_line_and_write_nothing(tmp_path, capsys, change, words):
    cfg = json.loads(tiny_config(tmp_path, 2048).read_text())
    cfg.update(change)
    (tmp_path / "tiny.yaml").write_text(json.dumps(cfg))
    out = tmp_path / "out"
    assert cli_main(["sweep", str(tmp_path / "tiny.yaml"), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and words in err, err
    assert not out.exists()


def test_out_folder_and_resume_refusals(tmp_path, capsys):
    cfg = tiny_config(tmp_path, 2048)
    out = tmp_path / "out"
    assert cli_main(["sweep", str(cfg), "--out", str(out), "--resume"]) == 2
    assert "no sweep to resume" in capsys.readouterr().err
    out.mkdir()
    (out / "keep.txt").write_text("x")
    assert cli_main(["sweep", str(cfg), "--out", str(out)]) == 2
    assert "not empty" in capsys.readouterr().err
    assert sorted(p.name for p in out.iterdir()) == ["keep.txt"]
    assert cli_main(["sweep", str(cfg), "--num-cpus", "2", "--address", "auto", "--out", str(tmp_path / "o2")]) == 2
    assert "--num-cpus applies to a local Ray only" in capsys.readouterr().err


def test_shipped_seed_study_config_is_the_ppo_setting_with_five_seeds():
    from seat_env.sweep.spec import check_against_training, load_spec

    spec = load_spec("ppo-seeds")
    assert spec["trials"] == 5 and spec["algo"] == "ppo" and spec["space"] == {} and spec["set"] == {}
    assert spec["validation"]["seeds"] == list(range(32001, 32009)) and spec["total_timesteps"] == 3_000_000
    assert check_against_training(spec)["total_timesteps"] == 3_000_000
    assert load_spec("ppo-seeds", trials=2, total_timesteps=5000)["trials"] == 2


def test_validation_scoring_matches_the_front_benchmark():
    from seat_env.agents.policy import PolicyAgent
    from seat_env.benchmark.controllers import run_controller_benchmark
    from seat_env.sweep.validation import score

    zip_ = str(ROOT / "seat_env" / "agents" / "pretrained" / "best.zip")
    ref = run_controller_benchmark(policy=zip_, seeds=[32001, 32002], duration_s=8.0, loads=[90.0],
                                   rms_values=[1.02, 1.91], progress=False)
    front = {**ref, "points": [{k: v for k, v in p.items() if k != "policy"} for p in ref["points"]]}
    mine = score(PolicyAgent.load(zip_), front)
    for a, b in zip(mine["points"], ref["points"]):
        assert abs(a["policy"]["tfe"] - b["policy"]["tfe"]) < 1e-4
        assert abs(a["policy"]["s_tx_mm"] - b["policy"]["s_tx_mm"]) < 1e-4
        for name, m in a["policy"]["margins"].items():
            assert abs(b["policy"]["margins"][name]["value"] - m["value"]) < 1e-4
            assert np.allclose(b["policy"]["margins"][name]["ci"], m["ci"], atol=2e-4)
    assert mine["summary"]["points"] == 2


def test_train_continues_from_a_saved_model_and_runs_extra_callbacks(tmp_path):
    from stable_baselines3.common.callbacks import BaseCallback

    from seat_env.agents.training import train

    seen = []

    class Start(BaseCallback):
        def _on_training_start(self):
            seen.append(self.num_timesteps)

        def _on_step(self):
            return True

    sets = [f"{k}={v}" for k, v in TINY.items()]
    first = train("ppo", overrides=sets, total_timesteps=1024, seed=3, logdir=str(tmp_path / "a"),
                  progress=False, callbacks=[Start()])
    train("ppo", overrides=sets, total_timesteps=2048, seed=3, logdir=str(tmp_path / "b"), progress=False,
          callbacks=[Start()], init_model=first["final_model"])
    assert seen == [0, 1024]


# ----------------------------------------------------------------------------- on a local Ray

@pytest.mark.xdist_group("ray")
def test_two_trial_sweep_end_to_end(tmp_path, live_head):
    """On a machine where the latest ``ray start`` is a live head (1 CPU, in the
    ray_current_cluster of RAY_TMPDIR) and RAY_ADDRESS names a dead address, the sweep
    starts its own Ray (2 CPUs, so not the head) and says so first."""
    out = tmp_path / "out"
    machine = env(RAY_TMPDIR=str(live_head[1]), RAY_ADDRESS=DEAD)
    cmd = [c for c in sweep_cmd(tiny_config(tmp_path, 2048, eval_every=1024), out, "--num-cpus", "2") if c != "--quiet"]
    res = subprocess.run(cmd, capture_output=True, text=True, env=machine, timeout=600)
    assert res.returncode == 0, res.stderr[-2000:]
    assert res.stdout.splitlines()[0] == f"{LOCAL_LINE}; RAY_ADDRESS={DEAD} not used (--address auto joins it)"
    progress = [x for x in res.stderr.splitlines() if x.startswith("sweep: ")]  # stderr is no terminal: lines
    assert "\r" not in res.stderr and progress[0] == "sweep: start, 4096 step", res.stderr[-2000:]
    assert progress[-1].startswith("sweep: done, 4096 step in ") and len(progress) <= 11
    record = assert_all_done_once(out, 2)
    schemas.validate(record, "sweep-results")
    assert "2 of 2 trials done" in res.stdout and "| shipped | 2 of 2 |" in res.stdout and " ± " in res.stdout
    for t in record["trials"]:
        assert [h["timesteps"] for h in t["history"]] == [1024, 2048]  # reported at every evaluation
        assert t["attempts"] == 1 and set(t["points"]) == {"55kg_1.02", "55kg_1.91"}  # every validation point
        trial = Path(t["path"])
        assert list(trial.glob("events.out.tfevents.*"))  # Tune's TensorBoard scalars
        assert list((trial / "train-1").glob("tb_*/events.out.tfevents.*"))  # SB3's, per trial
        assert [r["timesteps"] for r in reports(trial)] == [1024, 2048]
    best = record["best"]
    assert best["worst_margin"] == max(t["worst_margin"] for t in record["trials"])
    front = json.loads((out / "front.json").read_text())
    assert front["seeds"] == [32001, 32002] and front["duration_s"] == 5.0
    assert [(p["load_kg"], p["rms_ms2"]) for p in front["points"]] == [(55.0, 1.02), (55.0, 1.91)]
    assert "Model card" in (out / "best.md").read_text()
    from seat_env.agents.policy import PolicyAgent
    from seat_env.sweep.validation import score

    scored = score(PolicyAgent.load(out / "best.zip"), front)
    assert np.isclose(scored["summary"]["envelope"]["worst_margin"], best["worst_margin"], atol=1e-9)


@pytest.mark.xdist_group("ray")
def test_address_auto_joins_a_live_head(live_head):
    """connect (the sweep's): --address auto (from the head's ray_current_cluster) and
    RAY_ADDRESS join the live head (1 CPU). That no address starts a Ray of its own
    beside it is the end-to-end sweep's first line."""
    address, root = live_head
    # one process: the first connection with the head's RAY_TMPDIR; the second with
    # RAY_ADDRESS naming the head and the suite's own RAY_TMPDIR (argv)
    code = ("import os, sys, ray\nfrom seat_env.sweep.cluster import connect\n"
            "for a, n, environ in (('auto', None, {}),\n"
            "                      ('auto', None, {'RAY_ADDRESS': sys.argv[1], 'RAY_TMPDIR': sys.argv[2]})):\n"
            "    os.environ.update(environ)\n"
            "    info = connect(a, n)\n"
            "    print(info.line(), ray.get_runtime_context().gcs_address, sep='|', flush=True)\n"
            "    ray.shutdown()\n")
    res = subprocess.run([sys.executable, "-c", code, address, os.environ["RAY_TMPDIR"]], capture_output=True,
                         text=True, env=env(RAY_TMPDIR=str(root)), timeout=400)
    assert res.returncode == 0, res.stderr[-2000:]
    (joined, joined_gcs), (named, named_gcs) = [line.split("|") for line in res.stdout.splitlines()]
    recorded = root / "ray" / "ray_current_cluster"
    assert joined == f"Ray: cluster at {address} (from {recorded}, read by --address auto), 1 CPU"
    assert joined_gcs == address
    assert named == f"Ray: cluster at {address} (from RAY_ADDRESS, read by --address auto), 1 CPU", res.stderr[-2000:]
    assert named_gcs == address


@pytest.mark.parametrize("flag, environ, says", [
    ("auto", {"RAY_ADDRESS": DEAD}, f"at {DEAD} (from RAY_ADDRESS, read by --address auto)"),
    ("auto", {"RAY_TMPDIR": "STALE"}, f"at {DEAD} (from STALE/ray/ray_current_cluster, read by --address auto)"),
    (DEAD, {}, f"at {DEAD} (from --address)"),
    ("ray://127.0.0.1:1", {"RAY_ADDRESS": "10.0.0.1:6379"}, "at ray://127.0.0.1:1 (from --address)"),
    ("nohost", {}, "'nohost' (from --address) is not HOST:PORT"),
])
def test_an_unreachable_address_is_one_line_naming_it_and_its_source(tmp_path, monkeypatch, capsys, flag, environ,
                                                                       says):
    for k, v in environ.items():
        monkeypatch.setenv(k, str(stale_temp_dir(tmp_path / "t")) if v == "STALE" else v)
        says = says.replace("STALE", str(tmp_path / "t"))
    out = tmp_path / "out"
    assert cli_main(["sweep", str(tiny_config(tmp_path, 2048)), "--address", flag, "--out", str(out)]) == 2
    captured = capsys.readouterr()
    err = captured.err.strip().splitlines()
    assert len(err) == 1 and says in err[0], err
    assert not out.exists() and captured.out == ""


@pytest.mark.slow
@pytest.mark.xdist_group("ray")
def test_a_killed_trial_worker_is_retried_from_its_last_checkpoint(tmp_path):
    out = tmp_path / "out"
    proc = subprocess.Popen(sweep_cmd(tiny_config(tmp_path, 16384), out, "--num-cpus", "2"), env=env(),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        def victim():
            for d in trial_dirs(out):
                r = reports(d)
                if len(r) >= 2 and not r[-1]["finished"]:
                    return d, r[-1]["pid"], r[-1]["timesteps"]
        trial, pid, at = wait_for(victim, 240, proc)
        os.kill(pid, signal.SIGKILL)
        stdout, stderr = proc.communicate(timeout=400)
        assert proc.returncode == 0, stderr[-2000:]
    finally:
        kill_session(proc)
    record = assert_all_done_once(out, 2)
    killed = next(t for t in record["trials"] if Path(t["path"]).name == trial.name)
    other = next(t for t in record["trials"] if t is not killed)
    assert killed["attempts"] == 2 and killed["restored_from"] >= at > 0 and killed["timesteps"] >= 16384
    assert other["attempts"] == 1 and other["restored_from"] == 0
    assert len({r["pid"] for r in reports(trial)}) == 2  # a new worker took over
    assert (trial / "train-2").is_dir()


@pytest.mark.slow
@pytest.mark.xdist_group("ray")
def test_a_killed_driver_resumes_only_the_unfinished_trials(tmp_path):
    cfg = tiny_config(tmp_path, 16384)
    out = tmp_path / "out"
    proc = subprocess.Popen(sweep_cmd(cfg, out, "--num-cpus", "1"), env=env(), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        def second_started():  # one CPU: the trials run one after the other
            ds = trial_dirs(out)
            done = [d for d in ds if reports(d) and reports(d)[-1]["finished"]]
            running = [d for d in ds if reports(d) and not reports(d)[-1]["finished"]]
            return (done[0], running[0]) if len(done) == 1 and running else None
        first, second = wait_for(second_started, 300, proc)
        before = reports(first)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
    finally:
        kill_session(proc)
    assert not (out / "results.csv").exists()
    res = subprocess.run(sweep_cmd(cfg, out, "--num-cpus", "2", "--resume"), capture_output=True, text=True,
                         env=env(), timeout=400)
    assert res.returncode == 0, res.stderr[-2000:]
    record = assert_all_done_once(out, 2)
    by_dir = {Path(t["path"]).name: t for t in record["trials"]}
    assert reports(first) == before  # the finished trial did not run again
    assert by_dir[first.name]["attempts"] == 1 and not (first / "train-2").exists()
    assert by_dir[second.name]["attempts"] == 2 and by_dir[second.name]["restored_from"] > 0


@pytest.mark.slow
@pytest.mark.xdist_group("ray")
def test_ctrl_c_leaves_unfinished_trials_that_resume_continues(tmp_path):
    cfg = tiny_config(tmp_path, 16384)
    out = tmp_path / "out"
    proc = subprocess.Popen(sweep_cmd(cfg, out, "--num-cpus", "2"), env=env(), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        wait_for(lambda: sum(len(reports(d)) for d in trial_dirs(out)) >= 3, 240, proc)
        os.kill(proc.pid, signal.SIGINT)
        _, stderr = proc.communicate(timeout=120)
    finally:
        kill_session(proc)
    assert proc.returncode == 130 and "--resume" in stderr.strip().splitlines()[-1]
    rows, _ = read_results(out)
    assert {r["status"] for r in rows} == {"unfinished"}
    res = subprocess.run(sweep_cmd(cfg, out, "--num-cpus", "2", "--resume"), capture_output=True, text=True,
                         env=env(), timeout=400)
    assert res.returncode == 0, res.stderr[-2000:]
    record = assert_all_done_once(out, 2)
    assert all(t["attempts"] == 2 and t["restored_from"] > 0 for t in record["trials"])


def test_search_space_and_scheduler_are_tunes_own():
    from ray import tune
    from ray.tune.schedulers import ASHAScheduler

    from seat_env.sweep.driver import tune_scheduler, search_space

    spec = {"first_seed": 3, "trials": 2, "total_timesteps": 9000, "eval_every": 1000,
            "space": {"hyper.learning_rate": {"loguniform": [1e-4, 1e-3]}, "env.stop_penalty": {"grid": [0.5, 1]}},
            "scheduler": {"asha": {"grace_steps": 2000, "reduction_factor": 2}}}
    space = search_space(spec, tune)
    assert space["seed"] == tune.grid_search([3, 4])
    assert space["set"]["env.stop_penalty"] == tune.grid_search([0.5, 1])
    assert isinstance(space["set"]["hyper.learning_rate"], tune.search.sample.Float)
    sch = tune_scheduler(spec)
    assert isinstance(sch, ASHAScheduler) and sch._max_t == 9000 and sch._time_attr == "timesteps"
    assert tune_scheduler({**spec, "scheduler": None}) is None

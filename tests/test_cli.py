"""Smoke tests of every command and their refusals (in-process through seat_env.cli.main;
the console script itself in test_console_script and tests/test_messages.py)."""

import json

import pytest

from seat_env.runs import read_run

from conftest import run_cli, run_main

COMMANDS = ["simulate", "replay", "benchmark", "evaluate", "bench", "calibrate", "train", "diagnose", "fit-damper",
            "sweep", "export-policy", "demo"]


@pytest.mark.parametrize("cmd", COMMANDS)
def test_help(cmd, capsys):
    res = run_main(capsys, cmd, "--help")
    assert res.returncode == 0 and "usage: seat-env" in res.stdout


def test_simulate_then_replay(tmp_path, capsys):
    res = run_main(capsys, "simulate", "--plant", "paper", "--load", "55", "--controller", "skyhook", "--rms", "1.36",
                  "--duration", "15", "--seed", "3", "--out", str(tmp_path / "sim"), "--name", "r")
    assert res.returncode == 0, res.stderr
    run = read_run(tmp_path / "sim" / "r")
    assert run.controller["type"] == "skyhook" and run.duration_s == pytest.approx(15.0)
    res = run_main(capsys, "replay", str(tmp_path / "sim" / "r.csv"), "--plant", "paper", "--out", str(tmp_path / "rep"))
    assert res.returncode == 0, res.stderr
    rep = read_run(tmp_path / "rep" / "r")
    assert abs(rep.a_seat - run.a_seat).max() < 1e-6


def test_simulate_with_effect_and_constant(tmp_path, capsys):
    res = run_main(capsys, "simulate", "--load", "90", "--controller", "constant", "--u", "1.5", "--rms", "1.0",
                  "--duration", "12", "--seed", "1", "--out", str(tmp_path), "--name", "c",
                  "--effect", "human_body:body_mass_ratio=0.5,body_f_hz=3", "--effect", "control_delay")
    assert res.returncode == 0, res.stderr
    run = read_run(tmp_path / "c")
    assert run.controller == {"type": "constant", "u": 1.5}
    assert "human_body" not in json.dumps(run.meta["controller"])


@pytest.mark.parametrize("args,needle", [
    (["--controller", "pid"], "invalid choice"),
    (["--rms", "-1"], "positive"),
    (["--plant", "nope"], "no such plant"),
    (["--effect", "warp:x=1"], "unknown effect"),
    (["--effect", "control_delay:delay_s=abc"], "must be a number"),
    (["--effect", "control_delay:speed=1"], "no parameter"),
])
def test_simulate_refusals(tmp_path, args, needle, capsys):
    base = {"--load": "55", "--controller": "skyhook", "--rms": "1.0", "--duration": "12", "--seed": "1",
            "--out": str(tmp_path / "o")}
    argv = ["simulate"]
    for k, v in base.items():
        if k not in args:
            argv += [k, v]
    argv += args
    res = run_main(capsys, *argv)
    assert res.returncode == 2 and needle in res.stderr
    assert "Traceback" not in res.stderr
    assert not (tmp_path / "o").exists()


def test_benchmark_paper_json(tmp_path, capsys):
    out = tmp_path / "b.json"
    res = run_main(capsys, "benchmark", "paper", "--json", str(out), "--seeds", "101", "--duration", "30")
    assert res.returncode == 0, res.stderr
    rows = json.loads(out.read_text())["rows"]
    assert len(rows) == 12
    assert {r["case"] for r in rows} == {"table2-sim", "table2-measured", "table3-passive", "table3-semiactive"}
    need = {"case", "load_kg", "controller", "rms_ms2", "tfe", "s_tx_mm", "paper_tfe", "paper_s_tx_mm"}
    assert all(need <= set(r) for r in rows)
    assert "gap is expected" in res.stdout


@pytest.mark.parametrize("agent", [["constant", "--u", "1.0"], ["skyhook"], ["skyhook", "--g-sky", "100"]])
def test_evaluate(tmp_path, agent, capsys):
    out = tmp_path / "e.json"
    res = run_main(capsys, "evaluate", "--agent", *agent, "--load", "55", "--rms", "1.02,1.91", "--duration", "12",
                  "--seed", "4", "--json", str(out))
    assert res.returncode == 0, res.stderr
    rows = json.loads(out.read_text())["rows"]
    assert [r["rms_ms2"] for r in rows] == [1.02, 1.91]
    assert all({"rms_ms2", "tfe", "s_tx_mm", "mean_reward"} <= set(r) for r in rows)


def test_evaluate_refusals(tmp_path, capsys):
    res = run_main(capsys, "evaluate", "--agent", "missing.zip", "--load", "55", "--rms", "1", "--duration", "12",
                  "--seed", "1", "--json", str(tmp_path / "x.json"))
    assert res.returncode == 2 and "no such policy" in res.stderr and not (tmp_path / "x.json").exists()
    res = run_main(capsys, "evaluate", "--agent", "skyhook", "--u", "2", "--load", "55", "--rms", "1", "--duration", "12",
                  "--seed", "1")
    assert res.returncode == 2 and "--u applies" in res.stderr
    res = run_main(capsys, "evaluate", "--agent", "skyhook", "--load", "55", "--rms", "1,x", "--duration", "12", "--seed", "1")
    assert res.returncode == 2


def test_benchmark_speed_quick(tmp_path, capsys, monkeypatch):
    """The command's figures and goals; its timing windows (0.2 s with --quick) cut to
    0.05 s: the test checks what is reported, not how precisely."""
    import inspect

    from seat_env.benchmark import speed

    def shorter(timed):
        def run(*args, **kwargs):
            bound = inspect.signature(timed).bind(*args, **kwargs)
            bound.arguments["window_s"] /= 4
            return timed(*bound.args, **bound.kwargs)
        return run

    for name in ("env_step_rates", "kernel_rate", "vector_rates"):
        monkeypatch.setattr(speed, name, shorter(getattr(speed, name)))
    out = tmp_path / "s.json"
    res = run_main(capsys, "benchmark", "speed", "--quick", "--json", str(out))
    assert res.returncode == 0, res.stderr
    data = json.loads(out.read_text())
    assert data["env_step"]["raw"]["ratio"] > 0 and data["kernel_plant_steps_per_s"] > 0
    assert data["first_step"]["torch_imported_by_seat_env"] is False
    assert "Pendulum-v1" in res.stdout and "goals:" in res.stdout
    assert set(data["goals"]) >= {"env_step_raw_vs_pendulum", "env_step_make_vs_pendulum", "replay_60s_1khz_ms"}
    assert all(isinstance(g["met"], bool) and g["value"] > 0 for g in data["goals"].values())
    for n, v in data["vector"]["native"].items():
        assert 0 < v["fraction_of_env_kernel"] and v["env_kernel_steps_per_s"] > 0
        assert 0 < v["fraction_of_bare_min"] <= v["fraction_of_bare"] <= v["fraction_of_bare_max"]


def test_calibrate_runs_and_writes_a_preset(tmp_path, capsys):
    out = tmp_path / "cal.yaml"
    res = run_main(capsys, "calibrate", "--target", "passive", "--out", str(out), "--seeds", "21", "--duration", "20",
                  "--maxiter", "4")
    assert res.returncode == 0, res.stderr
    from seat_env.presets import load_params

    p = load_params(str(out))
    assert p.a1 == 0 and "calibrated by" in out.read_text()
    res = run_main(capsys, "calibrate", "--target", "paper", "--seeds", "101", "--maxiter", "2")
    assert res.returncode == 2 and "benchmark" in res.stderr


def test_demo(tmp_path, capsys):
    res = run_main(capsys, "demo", "--out", str(tmp_path / "demo"))
    assert res.returncode == 0, res.stderr
    assert "table3-semiactive" in res.stdout
    assert (tmp_path / "demo" / "benchmark-paper.json").exists()


@pytest.mark.parametrize("args,needle", [
    (["paper", "--policy", "p.zip"], "benchmark paper takes no --policy (its options: --plant, --passive, --seeds, "
                                     "--duration)"),
    (["speed", "--seeds", "1-3", "--duration", "5"], "benchmark speed takes no --duration, --seeds (its options: "
                                                      "--quick)"),
    (["accuracy", "--plant", "passive"], "benchmark accuracy takes no --plant"),
    (["controllers", "--trainers", "sb3", "--full-budget"], "takes no --full-budget, --trainers"),
    (["diagnosis", "--limit", "off"], "benchmark diagnosis takes no --limit"),
    (["training", "--passive", "x"], "takes no --passive (it trains on the config's plant"),
    (["paper", "--seed", "0"], "benchmark paper takes no --seed"),
    (["speed", "--workers", "0"], "benchmark speed takes no --workers"),
])
def test_benchmark_refuses_an_option_it_would_ignore(tmp_path, args, needle, capsys):
    out = tmp_path / "b.json"
    res = run_main(capsys, "benchmark", *args, "--json", str(out))
    assert res.returncode == 2 and needle in res.stderr and len(res.stderr.strip().splitlines()) == 1, res.stderr
    assert not out.exists()


def test_bench_is_the_old_spelling_of_benchmark_with_a_warning(tmp_path, capsys):
    """``seat-env bench speed|accuracy`` runs ``benchmark speed|accuracy`` (here up to its
    --json check) after one line of deprecation warning."""
    res = run_main(capsys, "bench", "accuracy", "--json", str(tmp_path))  # a folder: benchmark's --json check
    err = res.stderr.strip().splitlines()
    assert res.returncode == 2 and len(err) == 2, res.stderr
    assert err[0].startswith("seat-env: warning: 'seat-env bench accuracy' is deprecated")
    assert "use 'seat-env benchmark accuracy'" in err[0]
    assert err[1].startswith("seat-env: error:") and "--json names a folder" in err[1]
    res = run_main(capsys, "bench", "speed", "--json", str(tmp_path))  # its defaults pass benchmark's option check
    assert res.returncode == 2 and "--json names a folder" in res.stderr, res.stderr


def test_console_script(tmp_path):
    """The installed ``seat-env``: its help, its version, a usage error's exit code."""
    res = run_cli("--help", cwd=tmp_path)
    assert res.returncode == 0 and "usage: seat-env" in res.stdout and "benchmark" in res.stdout
    res = run_cli("--version", cwd=tmp_path)
    assert res.returncode == 0 and res.stdout.startswith("seat-env ")
    res = run_cli("simulate", "--load", "x", cwd=tmp_path)
    assert res.returncode == 2 and len(res.stderr.strip().splitlines()) == 1 and "--help" in res.stderr

"""``diagnose --export-plant``: the corrected plant round-trips, and every command takes it.

The commands run in this process (``seat_env.cli.main``, :func:`conftest.run_main`: the same
exit code and output as the console script); the console script's own process behaviour is
tested in tests/test_cli.py."""

from __future__ import annotations

import json

import numpy as np
import pytest

from conftest import run_main
from seat_env.diagnosis import fit, gap, run_diagnosis
from seat_env.excitation import white_noise
from seat_env.params import NOMINAL_KEYS
from seat_env.presets import load_params
from seat_env.plant.effects import apply_effects
from seat_env.runs import write_run
from seat_env.simulate import Controller, simulate

DESIGN = [("fit", "constant", 1.0, 55.0, 1.36), ("fit", "skyhook", None, 90.0, 1.02),
          ("fit", "skyhook", None, 55.0, 1.91), ("fit", "constant", 3.0, 90.0, 1.91),
          ("hold", "skyhook", None, 90.0, 1.36), ("hold", "skyhook", None, 55.0, 1.02)]


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    root = tmp_path_factory.mktemp("export")
    nominal = load_params("paper")
    truth = apply_effects(nominal, {"control_delay": {"delay_s": 0.05}})
    rng = np.random.default_rng(5)
    for i, (sub, kind, u, load, rms) in enumerate(DESIGN):
        ctrl = Controller("constant", u=u) if kind == "constant" else Controller("skyhook")
        run = simulate(truth, load, white_noise(rms, 24.0, 500.0, seed=600 + i), ctrl, name=f"{sub}{i}")
        run.a_seat = run.a_seat + rng.normal(0.0, 0.03, run.a_seat.size)
        run.extra = {}
        write_run(run, root / sub)
    out = root / "corrected.yaml"
    res = run_diagnosis(root / "fit", holdout=root / "hold", progress=False, budget=fit.QUICK,
                        effects=["control_delay", "free_play"], calibrations=["x_stop"], export_plant=out,
                        json_out=root / "d.json")
    return root, out, res


def test_export_round_trips(exported):
    root, out, res = exported
    v = res["verdict"]
    assert v["effect"] == "control_delay" and v["plant_file"] == str(out), res["line"]
    text = out.read_text()
    assert text.startswith("# seat-env plant file") and "fit0" in text and "hold4" in text
    assert "delay_s:" in text and "+-" in text.split("delay_s:")[1].splitlines()[0]
    plant = load_params(out)
    assert abs(plant.delay_s - v["components"][0]["params"]["delay_s"]) < 1e-4
    assert set(NOMINAL_KEYS) <= set(plant.to_dict())
    from seat_env.diagnosis.runs_study import read_runs

    held = [gap.prepare(r) for r in read_runs(root / "hold", "--holdout")]
    comp = gap.compare(held, gap.replay_records([plant] * len(held), held))
    assert abs(comp.gap - v["gap_after_db"]) < 0.01
    assert json.loads((root / "d.json").read_text())["verdict"]["plant_file"] == str(out)


def test_every_command_takes_the_exported_plant(exported, tmp_path, capsys):
    root, out, _ = exported
    p = str(out)
    r = run_main(capsys, "simulate", "--plant", p, "--load", "70", "--controller", "skyhook", "--rms", "1.0",
                "--duration", "10", "--seed", "1", "--out", str(tmp_path / "sim"), "--name", "s")
    assert r.returncode == 0, r.stderr
    r = run_main(capsys, "replay", str(tmp_path / "sim" / "s.csv"), "--plant", p, "--out", str(tmp_path / "rep"))
    assert r.returncode == 0, r.stderr
    r = run_main(capsys, "evaluate", "--agent", "skyhook", "--plant", p, "--load", "70", "--rms", "1.0",
                "--duration", "5", "--seed", "1")
    assert r.returncode == 0, r.stderr
    r = run_main(capsys, "benchmark", "paper", "--plant", p, "--seeds", "101", "--duration", "10",
                "--json", str(tmp_path / "b.json"))
    assert r.returncode == 0, r.stderr
    r = run_main(capsys, "diagnose", str(root / "fit"), "--plant", p, "--holdout", str(root / "hold"), "--effects",
                "control_delay", "--calibrations", "none", "--quick", "--max-components", "1", "--no-progress")
    assert r.returncode == 0, r.stderr
    import gymnasium as gym

    env = gym.make("SeatSuspension-v0", plant=p)
    env.reset(seed=0)
    env.step(np.array([1.0], dtype=np.float32))
    assert env.unwrapped.params == load_params(out)


def test_train_takes_the_exported_plant(exported, tmp_path, capsys):
    pytest.importorskip("stable_baselines3")
    _, out, _ = exported
    r = run_main(capsys, "train", "--algo", "ppo", "--plant", str(out), "--total-timesteps", "256", "--n-envs", "2",
                "--seed", "1", "--logdir", str(tmp_path / "run"), "--no-progress",
                "--set", "hyper.n_steps=64", "--set", "hyper.batch_size=64")
    assert r.returncode == 0, r.stderr
    rec = json.loads((tmp_path / "run" / "train.json").read_text())
    assert rec["config"]["env"]["plant"] == str(out), rec["config"]["env"]

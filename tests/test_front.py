"""The controller fronts (every family, the envelope) and the shipped policy."""

import json

import pytest

from seat_env.benchmark.families import FAMILIES, causal_sweep

from conftest import ROOT, run_main

BEST = ROOT / "seat_env" / "agents" / "pretrained" / "best.zip"


def test_every_family_is_swept_from_the_model_preset(paper):
    entries = causal_sweep(paper)
    assert {e.family for e in entries} == set(FAMILIES)
    assert len(entries) == 150
    mpc = [e for e in entries if e.family == "mpc"]
    assert [e.setting["x_bound"] for e in mpc] == [0.004, 0.005, 0.006, 0.007, 0.008, 0.009, 0.010, 0.012]
    other = causal_sweep(paper.replace(u_max=5.0))       # settings follow the preset's driver range
    assert max(e.setting["u"] for e in other if e.family == "constant") == 5.0


def test_benchmark_controllers_cli(tmp_path, capsys):
    out, png = tmp_path / "f.json", tmp_path / "f.png"
    res = run_main(capsys, "benchmark", "controllers", "--seeds", "31001,31002", "--duration", "6", "--json",
                   str(out), "--plot", str(png), "--limit", "off")
    assert res.returncode == 0, res.stderr
    data = json.loads(out.read_text())
    assert len(data["points"]) == 6 and png.stat().st_size > 10_000
    p = data["points"][0]
    assert {c["family"] for c in p["controllers"]} == set(FAMILIES)
    assert all(len(c["tfe_seeds"]) == 2 for c in p["controllers"])
    mpc = p["families"]["mpc"]["margin_vs_guard"]
    assert set(mpc) >= {"value", "ci", "best"} and len(mpc["ci"]) == 2
    assert "margin over the stroke-guard front" in res.stdout and "run time:" in res.stdout


@pytest.mark.skipif(not BEST.exists(), reason="no shipped policy in this checkout")
def test_policy_margins_carry_intervals(paper):
    pytest.importorskip("stable_baselines3")
    from seat_env.benchmark.controllers import run_controller_benchmark

    res = run_controller_benchmark(policy=str(BEST), seeds=[31001, 31002, 31003], duration_s=10.0, loads=(90.0,),
                                   rms_values=(1.36,), progress=False, limit="off")
    q = res["points"][0]["policy"]
    env = q["margins"]["envelope"]
    assert env["ci"][0] <= env["value"] <= env["ci"][1]
    assert env["front_tfe"] - q["tfe"] == pytest.approx(env["value"])
    # the envelope is the strongest front: the policy's margin over it is the smallest
    assert all(env["value"] <= m["value"] + 1e-12 for m in q["margins"].values())
    assert set(res["summary"]) >= {"meets_bar", "envelope", "classical", "guard"}


@pytest.mark.skipif(not BEST.exists(), reason="no shipped policy in this checkout")
def test_shipped_policy_loads_evaluates_and_has_a_card(tmp_path, capsys):
    assert BEST.stat().st_size < 5_000_000
    assert (BEST.parent / "MODEL_CARD.md").exists()
    out = tmp_path / "e.json"
    res = run_main(capsys, "evaluate", "--agent", str(BEST), "--load", "55", "--rms", "1.02,1.91", "--duration", "12",
                  "--seed", "5", "--json", str(out))
    assert res.returncode == 0, res.stderr
    rows = json.loads(out.read_text())["rows"]
    assert all(0.5 < r["tfe"] < 1.5 for r in rows)


def test_evaluate_runs_a_law_agent(tmp_path, capsys):
    out = tmp_path / "m.json"
    res = run_main(capsys, "evaluate", "--agent", "mpc:x_bound=0.008", "--load", "90", "--rms", "1.36", "--duration", "6",
                  "--seed", "5", "--json", str(out))
    assert res.returncode == 0, res.stderr
    data = json.loads(out.read_text())
    assert data["agent"]["agent"] == "mpc" and data["agent"]["x_bound"] == 0.008
    bad = run_main(capsys, "evaluate", "--agent", "mpc:bound=1", "--load", "90", "--rms", "1.36", "--duration", "6",
                  "--seed", "5")
    assert bad.returncode == 2 and "unknown setting" in bad.stderr and len(bad.stderr.strip().splitlines()) == 1

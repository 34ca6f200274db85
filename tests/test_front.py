"""The controller front and the shipped policy."""

import json

import pytest

from seat_env.benchmark.controllers import front_at, front_or_edge

from conftest import ROOT, run_main

BEST = ROOT / "seat_env" / "agents" / "pretrained" / "best.zip"


def test_front_is_the_lowest_tfe_with_no_more_stroke():
    pts = [{"kind": "constant", "tfe": 1.00, "s_tx_mm": 20.0}, {"kind": "constant", "tfe": 1.05, "s_tx_mm": 15.0},
           {"kind": "skyhook", "tfe": 1.02, "s_tx_mm": 17.0}, {"kind": "guard", "tfe": 0.9, "s_tx_mm": 10.0}]
    kinds = ("constant", "skyhook")
    assert front_at(pts, 16.0, kinds) == 1.05
    assert front_at(pts, 18.0, kinds) == 1.02
    assert front_at(pts, 25.0, kinds) == 1.00
    assert front_at(pts, 12.0, kinds) is None
    assert front_or_edge(pts, 12.0, kinds) == (1.05, True)


def test_benchmark_controllers_cli(tmp_path, capsys):
    out, png = tmp_path / "f.json", tmp_path / "f.png"
    res = run_main(capsys, "benchmark", "controllers", "--seeds", "31001", "--duration", "12", "--json", str(out),
                  "--plot", str(png))
    assert res.returncode == 0, res.stderr
    data = json.loads(out.read_text())
    assert len(data["points"]) == 6 and png.stat().st_size > 10_000
    kinds = {c["kind"] for c in data["points"][0]["classical"]}
    assert kinds == {"constant", "skyhook", "guard", "guard+skyhook"}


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

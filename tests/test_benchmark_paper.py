"""The calibrated presets meet the paper's tables (issue bounds)."""

import pytest

from seat_env.benchmark.paper import run_paper_benchmark


@pytest.fixture(scope="module")
def rows():
    return run_paper_benchmark()["rows"]


def test_table2_simulation_column(rows):
    for r in (r for r in rows if r["case"] == "table2-sim"):
        assert abs(r["tfe_err"]) < 0.03, r
        assert abs(r["s_tx_err"]) < 0.15, r


def test_table3_passive_column(rows):
    for r in (r for r in rows if r["case"] == "table3-passive"):
        assert abs(r["tfe_err"]) < 0.05, r
        assert abs(r["s_tx_err"]) < 0.15, r


def test_semiactive_person_shows_the_rigid_mass_gap(rows):
    semi = [r for r in rows if r["case"] == "table3-semiactive"]
    assert all(r["tfe"] > r["paper_tfe"] for r in semi), "a rigid mass should not reach the person's TFE"

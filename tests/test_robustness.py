"""seat-env benchmark robustness: the front recomputed on each plant, controllers reading the model preset."""

import json

import pytest

from seat_env.benchmark.controllers import run_controller_benchmark
from seat_env.benchmark.front import summarise
from seat_env.benchmark.robustness import default_plants, plants_from, verdict
from seat_env.cli import main
from seat_env.plant.effects import EFFECTS

from conftest import ROOT

BEST = ROOT / "seat_env" / "agents" / "pretrained" / "best.zip"
QUICK = dict(seeds=[31001], duration_s=3.0, loads=(90.0,), rms_values=(1.36,), progress=False, limit="off")


def _tfes(res):
    return [c["tfe"] for p in res["points"] for c in p["controllers"]]


def test_the_swept_controllers_read_the_model_not_the_plant(paper):
    """Every family, the model-based ones included (they are designed on the preset)."""
    base = run_controller_benchmark(**QUICK)
    assert _tfes(run_controller_benchmark(truth=paper, **QUICK)) == _tfes(base)
    # g_sky is a controller setting: a plant file's own g_sky must change nothing
    assert _tfes(run_controller_benchmark(truth=paper.replace(g_sky=1.0), **QUICK)) == _tfes(base)
    delayed = run_controller_benchmark(truth=paper.replace(delay_s=0.04), **QUICK)
    assert _tfes(delayed) != _tfes(base)


def test_default_plants_are_the_nominal_and_each_effect_at_its_typical_value(paper):
    plants = default_plants(paper)
    assert [p[0] for p in plants][0] == "nominal" and len(plants) == 1 + len(EFFECTS)
    assert plants[1][2] != paper and all(name in label for (label, _, _), name in zip(plants[1:], EFFECTS))
    chosen = plants_from(paper, [], ["control_delay:delay_s=0.04", "mount_compliance:k_mount=3e4"])
    assert [p[2].delay_s for p in chosen] == [0.0, 0.04, 0.0] and chosen[2][2].k_mount == 3e4


def _est(value, lo, hi):
    return {"value": value, "ci": [lo, hi]}


def test_verdict_is_the_bar_with_confidence():
    below, unsure, above = _est(0.02, 0.004, 0.03), _est(0.004, -0.002, 0.01), _est(-0.02, -0.03, -0.001)
    assert verdict([below] * 5 + [unsure])["meets_bar"]
    assert not verdict([below] * 5 + [above])["meets_bar"]
    assert not verdict([below] * 4 + [unsure] * 2)["meets_bar"]
    v = verdict([below] * 5 + [_est(0.01, None, None)])
    assert v["points_below_front"] == 5 and v["worst_lower_bound"] is None


@pytest.mark.skipif(not BEST.exists(), reason="no shipped policy in this checkout")
def test_benchmark_robustness_cli(tmp_path, capsys):
    pytest.importorskip("stable_baselines3")
    out, png = tmp_path / "r.json", tmp_path / "r.png"
    assert main(["benchmark", "robustness", "--policy", f"{BEST},{BEST}", "--seeds", "31001", "--duration", "3",
                 "--effects", "control_delay:delay_s=0.04", "--json", str(out), "--plot", str(png)]) == 0
    text = capsys.readouterr().out
    assert "nominal" in text and "control_delay delay_s=0.04" in text and text.count("bar:") == 2
    assert "strongest causal front" in text
    first, second = json.loads(out.read_text())["results"]
    assert first["rows"] == second["rows"]          # the second policy on the shared fronts: the same margins
    data = first
    assert [p["plant"] for p in data["plants"]] == ["nominal", "control_delay delay_s=0.04"]
    assert len(data["rows"]) == 12 and png.stat().st_size > 5000
    row = data["rows"][0]
    assert set(row) >= {"plant", "load_kg", "rms_ms2", "tfe", "s_tx_mm", "front_tfe", "margin", "ci", "margins"}
    assert row["margin"] == pytest.approx(row["front_tfe"] - row["tfe"])
    assert row["ci"] == [None, None]                                 # one seed: no interval
    for argv, words in ((["--seeds", "1"], "needs --policy"),
                        (["--policy", str(BEST), "--effects", "warp:x=1"], "unknown effect")):
        assert main(["benchmark", "robustness", *argv, "--json", str(tmp_path / "x.json")]) == 2
        err = capsys.readouterr().err.strip()
        assert words in err and len(err.splitlines()) == 1 and not (tmp_path / "x.json").exists()


def test_model_card_has_the_robustness_table():
    from seat_env.agents.model_card import robustness_section

    good, bad = _est(0.02, 0.01, 0.03), _est(-0.02, -0.03, -0.01)
    rows = [{"plant": pl, "load_kg": m, "rms_ms2": r, **({"margin": e["value"], "ci": e["ci"]})}
            for pl, e in (("nominal", good), ("control_delay delay_s=0.03", bad)) for m in (55.0, 90.0)
            for r in (1.02, 1.91)]
    res = {"seeds": [41001, 41008], "duration_s": 60.0, "rows": rows,
           "plants": [{"plant": "nominal", **verdict([good] * 4)},
                      {"plant": "control_delay delay_s=0.03", **verdict([bad] * 4)}]}
    text = "\n".join(robustness_section(res, "seat_env/agents/pretrained/robust.zip"))
    cell = "+0.020 [+0.010, +0.030]"
    assert f"| nominal | {cell} | {cell} | {cell} | {cell} | 4/4 | 0 | meets |" in text
    assert "| 0/4 | 4 | **fails** |" in text and "met on 1 of 2 plants" in text


ROBUST = ROOT / "seat_env" / "agents" / "pretrained" / "robust.zip"


@pytest.mark.skipif(not ROBUST.exists(), reason="no shipped robust policy in this checkout")
def test_the_robust_policy_is_randomised_and_beats_the_front_with_a_delay(paper):
    """The README's table in small: with a 40 ms delay, at 90 kg and 1.36 m/s^2 below the classical front
    recomputed on that plant (+0.031 over two 120 s seeds, +0.009 on this 30 s one)."""
    pytest.importorskip("stable_baselines3")
    from seat_env.agents.policy import read_metadata
    from seat_env.benchmark.robustness import run_robustness

    meta = read_metadata(ROBUST)
    assert {"control_delay.delay_s", "mount_compliance.k_mount", "human_body.body_mass_ratio"} <= \
        set(meta["env"]["randomize"]) and meta["frame_stack"] == 1
    plants = plants_from(paper, [], ["control_delay:delay_s=0.04"])[1:]
    res = run_robustness(str(ROBUST), plants=plants, seeds=[31001], duration_s=30.0, loads=(90.0,),
                         rms_values=(1.36,), progress=False)
    (row,) = res["rows"]
    assert row["plant"] == "control_delay delay_s=0.04" and row["margins"]["classical"]["value"] > 0.0, row


def test_a_card_is_rescored_with_intervals_and_keeps_its_header(tmp_path):
    from seat_env.agents.model_card import refresh_card

    card = tmp_path / "CARD.md"
    card.write_text("# Model card: `x.zip`\n\n- **Selection**: by hand\n\n## Evaluation (old)\n\nold table\n")
    m = {"value": 0.02, "ci": [0.01, 0.03], "front_tfe": 1.0, "extrapolated": False}
    low = {"value": -0.004, "ci": [-0.01, 0.002], "front_tfe": 0.95, "extrapolated": True}
    pts = [{"load_kg": 55.0, "rms_ms2": r, "policy": {"tfe": 0.98, "s_tx_mm": 12.0, "gap_share": {"value": 0.4,
                                                                                                  "ci": [0.3, 0.5]},
                                                      "margins": {"envelope": m if r < 1.5 else low, "classical": m,
                                                                  "guard": m}}} for r in (1.02, 1.91)]
    front = {"seeds": list(range(31001, 31009)), "duration_s": 120.0, "control_hz": 100.0, "policy": "x.zip",
             "points": pts, "summary": summarise(pts)}
    (tmp_path / "front.json").write_text(json.dumps(front))
    refresh_card(card, tmp_path / "front.json")
    text = card.read_text()
    assert text.startswith("# Model card: `x.zip`\n\n- **Selection**: by hand\n\n## Evaluation")
    assert "old table" not in text and "| 55 | 1.02 | 0.980 | 12.0 | 1.000 | +0.020 [+0.010, +0.030] |" in text
    assert "0.950 (edge) | -0.004 [-0.010, +0.002]" in text and "| 40% |" in text
    assert "at 1 of 2 points" in text and "**meets** the bar" in text
    card.write_text(text + "\n## Robustness (old)\n\nold plants\n")      # kept when no new robustness JSON
    refresh_card(card, tmp_path / "front.json")
    again = card.read_text()
    assert again.count("## Evaluation") == 1 and again.count("## Robustness (old)\n\nold plants") == 1

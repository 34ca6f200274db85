"""Phase as evidence (seat_env.diagnosis.phase): the phase of the transmissibility beside the
magnitude gap with its own floor, and the recorded command against the controller's law
(a control delay before the command was recorded is named, and added to the plant file)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from seat_env.diagnosis import fit, gap, phase, run_diagnosis
from seat_env.excitation import white_noise
from seat_env.presets import load_params
from seat_env.plant.effects import apply_effects
from seat_env.simulate import Controller, replay_arrays, simulate

from test_diagnosis_blind import FIT_DESIGN, HOLD_DESIGN, write_noisy


def test_command_lag_of_a_shifted_law():
    rng = np.random.default_rng(0)
    fs = 1000.0
    n = 40000
    law = np.clip(np.convolve(rng.normal(size=n), np.ones(50) / 50, mode="same") * 40, 0, 8)
    for k in (0, 7, 23):
        u = np.concatenate([np.full(k, law[0]), law[:n - k]])
        out = phase.command_lag(u, law, fs)
        assert abs(out["lag_s"] - k / fs) < 0.3 / fs and out["interval_s"][0] <= k / fs + 1e-4
        assert out["interval_s"][1] >= k / fs - 1e-4 and out["correlation"] > 0.99


def test_phase_gap_sees_a_delay_that_the_magnitude_gap_hardly_sees(paper):
    """A model whose seat record lags by 6 ms: the magnitude gap stays near its floor, the
    phase gap is far above its own."""
    run = simulate(paper, 55.0, white_noise(1.36, 40.0, 1000.0, seed=2), Controller("skyhook"))
    rng = np.random.default_rng(1)
    run.a_seat = run.a_seat + rng.normal(0.0, 0.05, run.a_seat.size)
    rd = gap.prepare(run)
    rec = replay_arrays(paper, run.load_kg, run.a_base, run.u, run.fs)
    exact = gap.compare([rd], [rec])
    lagged = rec.copy()
    lagged[6:, 0] = rec[:-6, 0]
    late = gap.compare([rd], [lagged])
    assert exact.phase_gap < 2.0 * exact.phase_floor_db + 0.01
    assert late.phase_gap > 10.0 * late.phase_floor_db
    assert late.gap < 3.0 * late.floor
    # the mean signed phase error of the late model is about -360 f 6 ms at the 5 Hz band
    assert late.phase_deg[0][10] == pytest.approx(-360 * 5.0 * 0.006, rel=0.15)


def test_a_delay_before_the_recorded_command(tmp_path):
    """The stand records the command the damper receives, 30 ms after the law: the replay
    needs no delay (the recorded command carries it), the command lags the law, and the
    exported plant holds the delay a closed-loop model needs."""
    nominal = load_params("paper")
    truth = apply_effects(nominal, {"control_delay": {"delay_s": 0.03}})
    rng = np.random.default_rng(77)
    runs = {}
    for sub, design in (("fit", FIT_DESIGN), ("hold", HOLD_DESIGN)):
        runs[sub] = []
        for i, (kind, u, load, rms) in enumerate(design):
            ctrl = Controller("constant", u=u) if kind == "constant" else Controller("skyhook")
            r = simulate(truth, load, white_noise(rms, 30.0, 1000.0, seed=int(rng.integers(2 ** 31))), ctrl,
                         name=f"{sub}-{i}")
            r.u = np.concatenate([np.full(30, r.u[0]), r.u[:-30]])
            runs[sub].append(r)
    fd, hd = write_noisy(runs, tmp_path, rng)
    res = run_diagnosis(fd, holdout=hd, progress=False, budget=fit.QUICK, export_plant=tmp_path / "p.yaml",
                        json_out=tmp_path / "d.json")
    v = res["verdict"]
    print(res["line"])
    assert [(c["name"], c["form"]) for c in v["components"]] == [("control_delay", "command")], res["line"]
    assert v["components"][0]["params"]["delay_s"] == pytest.approx(0.03, abs=1e-3)
    assert res["command"]["delay_before_command"] and "before the recorded command" in res["line"]
    assert load_params(tmp_path / "p.yaml").delay_s == pytest.approx(0.03, abs=1e-3)
    doc = json.loads((tmp_path / "d.json").read_text())
    ph = doc["phase"]["transmissibility"]
    assert len(ph["nominal_deg"]) == len(gap.NOMINAL) and ph["noise_floor_db"] > 0
    assert doc["verdict"]["phase"]["threshold_db"] > 0

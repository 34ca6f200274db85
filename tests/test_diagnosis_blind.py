"""Blind proof of the diagnosis on withheld effects.

For each of the five candidate effects, runs are simulated with the effect
switched on, its parameters drawn at random (seeded here; the tool never sees
the seeds, the draws or the effect's name), then handed to ``run_diagnosis``
as a folder of measured runs plus a folder of held-out runs. The test asserts
that the tool names the effect, locates it in frequency where the effect acts
and shrinks the held-out gap by at least half. The same for ``none`` (nominal
plant + noise) and for a model-form mismatch (a two-mass body, fitted by the
one-mass ``human_body`` candidate).

Design, identical for every case: four fit runs (constant 0 V / 55 kg / 1.36
m/s², sky-hook / 90 kg / 1.02, sky-hook / 55 kg / 1.91, constant 3 V / 90 kg /
1.91) and two held-out runs (sky-hook / 90 kg / 1.36, constant 1 V / 55 kg /
1.02), 40 s each, sampled at 1 kHz or 500 Hz (drawn per case); excitation
seeds drawn. Sensor noise, drawn per run: white Gaussian noise of 0.03-0.08
m/s² RMS plus an offset of up to 0.05 m/s² on ``a_seat``, 0.05-0.2 mm RMS on
``x_rel`` (a MEMS/piezo seat accelerometer and an LVDT of a test stand).

Parameter draws: uniform within the catalogue's documented range (log-uniform
where the range spans a decade or more). A draw whose effect is too small to
be seen at all in such runs is redrawn: the effect's own noise-free gap (the
truth's runs replayed through the nominal model, computed here from the truth)
must be at least :data:`MIN_EFFECT_DB` = 0.08 dB on the fit runs, three times
the noise floor these runs' sensor noise gives (0.02-0.03 dB), so that halving
the held-out gap is possible at all. The share of each range that is redrawn
is what the catalogue's ranges hold below detectability (measured in
diagnosis-results.md; e.g. delays of a few ms and stiction with a Stribeck
velocity well below the guides' ``v_friction``: the kernel multiplies the
Stribeck term by ``tanh(v / v_friction)``).

Compound cases (:data:`COMPOUND`): two effects at once, or an effect with a
wrong nominal value, each part drawn as above and each required to show on its
own (its own noise-free gap, the other parts present, at least
:data:`MIN_EFFECT_DB`); the tool must list every part among its components.
Form-mismatch cases: data made with physics that no template has (a pure
backlash with a rubber contact; a driver that lags the command through a
first-order filter instead of a transport delay): the right cause must come
first and the held-out gap and TFE error must halve.

The file ends with the paper's Table 2 as a summary-level case (verdict
``none`` expected; the standard table budget, about 1.5 min on 2 cores) and
Table 3, both marked slow (``make test-slow``, about 4 min together) to keep
the default suite within its 10-minute budget; the default run covers the
summary-level reader and its refusals (tests/test_diagnosis.py).

Fit budget: :data:`seat_env.diagnosis.fit.QUICK` (start design of 6 points per
parameter, at least 8; two local searches of 6 (n + 1) evaluations), so that
the whole file runs in a few minutes on 2 cores.

"Where the effect acts" (``where.band_hz``), per effect:

* every case: the band overlaps the bands where the effect's own noise-free
  gap (truth vs nominal replayed on the fit runs' inputs, computed here in the
  test from the truth) is at least half its maximum;
* ``human_body``: the band reaches the body mode or above (upper band centre
  >= f_body / sqrt 2): the body absorbs near its mode and decouples from the
  seat above it (the seat's effective mass drops), so it acts at and above f_b;
* ``control_delay``, ``stiction``, ``free_play``, ``mount_compliance``: the
  band lies in the upper part of the range (lower centre >= 2 Hz, upper >= 6.3
  Hz): a delay's phase error grows with f; under a flat base acceleration the
  relative velocity (stiction) and displacement (free play) per band fall as
  1/f and 1/f^2 above the suspension resonance, so sticking and the clearance
  show in the high bands; a mount spring in series takes up the damper's
  motion above k_mount / (2 pi d).
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np
import pytest

from seat_env.diagnosis import fit, gap, run_diagnosis
from seat_env.excitation import white_noise
from seat_env.presets import load_params
from seat_env.plant.effects import EFFECTS, apply_effects
from seat_env.runs import write_run
from seat_env.simulate import Controller, replay_arrays, simulate

FIT_DESIGN = [("constant", 0.0, 55.0, 1.36), ("skyhook", None, 90.0, 1.02),
              ("skyhook", None, 55.0, 1.91), ("constant", 3.0, 90.0, 1.91)]
HOLD_DESIGN = [("skyhook", None, 90.0, 1.36), ("constant", 1.0, 55.0, 1.02)]
DURATION_S = 40.0
#: Smallest noise-free gap (dB, mean over the fit runs) of an accepted draw.
MIN_EFFECT_DB = 0.08
MAX_DRAWS = 50
#: The test's own seeds (never passed to the tool).
CASE_SEEDS = {"human_body": 91001, "control_delay": 91002, "stiction": 91003, "free_play": 91004,
              "mount_compliance": 91005, "none": 91006, "two_mass": 91007}
UPPER_EFFECTS = ("control_delay", "stiction", "free_play", "mount_compliance")
#: Compound cases: effects (drawn as in the single cases) and nominal values off by a factor.
COMPOUND = {"body_and_delay": ("human_body", "control_delay"), "free_play_and_stiction": ("free_play", "stiction"),
            "body_and_wide_stops": ("human_body", "x_stop"), "stiff_spring": ("k_spring",)}
CALIBRATION_DRAWS = {"x_stop": (1.2, 1.5), "k_spring": (2.0, 3.5)}
CASE_SEEDS.update({"body_and_delay": 91011, "free_play_and_stiction": 91012, "body_and_wide_stops": 91013,
                   "stiff_spring": 91014, "backlash_soft_contact": 91021, "driver_lag": 91022})


def draw(effect: str, rng: np.random.Generator) -> dict[str, float]:
    """The template's parameters (the catalogue's ``fit_keys``), within their documented range."""
    out = {}
    eff = EFFECTS[effect]
    for prm in (eff.param(k) for k in eff.fit_keys):
        lo, hi = prm.low, prm.high
        if lo > 0 and hi / lo >= 10:
            out[prm.key] = float(math.exp(rng.uniform(math.log(lo), math.log(hi))))
        else:
            out[prm.key] = float(rng.uniform(lo, hi))
    return out


def clean_runs(truth, rng: np.random.Generator, fs: float) -> dict[str, list]:
    out = {}
    for sub, design in (("fit", FIT_DESIGN), ("hold", HOLD_DESIGN)):
        out[sub] = []
        for i, (kind, u, load, rms) in enumerate(design):
            ctrl = Controller("constant", u=u) if kind == "constant" else Controller("skyhook")
            out[sub].append(simulate(truth, load, white_noise(rms, DURATION_S, fs, seed=int(rng.integers(2 ** 31))),
                                     ctrl, name=f"{sub}-{i}"))
    return out


def effect_profile(nominal, runs) -> tuple[np.ndarray, float]:
    """The effect's own noise-free band gap (and total gap) on the runs: the truth's runs replayed
    through the nominal model (computed here, from the truth; the tool never sees it)."""
    prof, total = [], []
    for r in runs:
        rd = gap.prepare(r)
        db = rd.db_error(replay_arrays(nominal, r.load_kg, r.a_base, r.u, r.fs)[:, 0])
        prof.append(gap.band_abs(rd, db))
        total.append(gap.rms_bands(prof[-1]))
    return np.nanmean(prof, axis=0), float(np.mean(total))


def write_noisy(runs: dict, root: Path, rng: np.random.Generator) -> tuple[Path, Path]:
    for sub, lst in runs.items():
        for run in lst:
            n = run.a_seat.size
            run.a_seat = run.a_seat + rng.normal(0.0, rng.uniform(0.03, 0.08), n) + rng.uniform(-0.05, 0.05)
            run.x_rel = run.x_rel + rng.normal(0.0, rng.uniform(5e-5, 2e-4), n)
            run.extra = {}                      # a stand records the required columns only
            run.meta["notes"] = "test stand run"
            write_run(run, root / sub)
    return root / "fit", root / "hold"


def band_index(centre: float) -> int:
    return int(np.argmin([abs(c - centre) for c in gap.NOMINAL]))


def draw_truth(case: str, rng: np.random.Generator, nominal):
    """The withheld truth of a case: (plant, its values, a transform of the runs or None, and for
    a compound case the plants that lack one of its parts)."""
    if case == "none":
        return nominal, {}, None, []
    if case == "two_mass":
        values = {"body_mass_ratio": rng.uniform(0.25, 0.45), "body_f_hz": rng.uniform(1.0, 3.0),
                  "body_zeta": rng.uniform(0.2, 0.5), "body2_mass_ratio": rng.uniform(0.1, 0.3),
                  "body2_f_hz": rng.uniform(4.0, 8.0), "body2_zeta": rng.uniform(0.2, 0.5)}
        return nominal.replace(**values), values, None, []
    if case in COMPOUND:
        values, effects, cal = {}, {}, {}
        for part in COMPOUND[case]:
            if part in EFFECTS:
                effects[part] = draw(part, rng)
                values.update(effects[part])
            else:
                lo, hi = CALIBRATION_DRAWS[part]
                cal[part] = float(getattr(nominal, part) * rng.uniform(lo, hi))
                values.update(cal)
        lacking = [apply_effects(nominal.replace(**{k: v for k, v in cal.items() if k != part}),
                                 {e: v for e, v in effects.items() if e != part}) for part in COMPOUND[case]]
        return apply_effects(nominal.replace(**cal), effects), values, None, lacking
    if case == "backlash_soft_contact":
        # free play whose physics is not the template's: the piston stays where the last contact
        # left it (pure backlash) and the contact is a rubber stop, not a stiff joint
        values = {"free_play_m": float(np.exp(rng.uniform(np.log(1e-3), np.log(4e-3)))), "free_play_hold": 1.0,
                  "k_mount": float(np.exp(rng.uniform(np.log(3e4), np.log(1.5e5)))), "c_mount": 0.0}
        return nominal.replace(**values), values, None, []
    if case == "driver_lag":
        # the driver answers the command through a first-order lag, not a transport delay
        tau = float(rng.uniform(0.05, 0.12))
        return nominal, {"driver_tau_s": tau}, lambda runs: lagged(runs, nominal, tau), []
    values = draw(case, rng)
    return apply_effects(nominal, {case: values}), values, None, []


def lagged(runs: dict, plant, tau: float) -> dict:
    """The runs as a stand whose driver lags the recorded command by a first-order filter."""
    from scipy.signal import lfilter

    out = {}
    for sub, lst in runs.items():
        out[sub] = []
        for run in lst:
            a = math.exp(-1.0 / (tau * run.fs))
            u_applied = lfilter([1.0 - a], [1.0, -a], run.u, zi=[a * run.u[0]])[0]
            rec = replay_arrays(plant, run.load_kg, run.a_base, u_applied, run.fs)
            run.a_seat, run.x_rel = rec[:, 0].copy(), rec[:, 1].copy()
            out[sub].append(run)
    return out


def blind_case(case: str, tmp_path: Path, max_components: int = 3):
    rng = np.random.default_rng(CASE_SEEDS[case])
    nominal = load_params("paper")
    fs = float(rng.choice([500.0, 1000.0]))
    for n_draw in range(1, MAX_DRAWS + 1):
        truth, values, transform, lacking = draw_truth(case, rng, nominal)
        runs = clean_runs(truth, rng, fs)
        if transform is not None:
            runs = transform(runs)
        prof, effect_db = effect_profile(nominal, runs["fit"])
        # in a compound case every part must show on its own, the others present
        parts_db = [effect_profile(p, runs["fit"])[1] for p in lacking]
        if case == "none" or min([effect_db] + parts_db) >= MIN_EFFECT_DB:
            break
    else:  # pragma: no cover
        pytest.fail(f"{case}: no detectable draw in {MAX_DRAWS}")
    fit_dir, hold_dir = write_noisy(runs, tmp_path, rng)
    t0 = time.perf_counter()
    result = run_diagnosis(fit_dir, plant="paper", holdout=hold_dir, progress=False, budget=fit.QUICK,
                           max_components=max_components)
    elapsed = time.perf_counter() - t0
    v = result["verdict"]
    info = (f"{case} truth {values} (draw {n_draw}, effect {effect_db:.3f} dB) fs {fs:g}: verdict "
            f"{[(c['name'], c['form'], c['params'], c['holdout_gap_db']) for c in v['components']]} "
            f"{v['gap_before_db']} -> {v['gap_after_db']} dB (shrink {v['shrink']}, TFE {v['shrink_tfe']}, "
            f"s_tx {v['shrink_s_tx']}, {v['explained']}, floor {v['noise_floor_db']}, criteria "
            f"{v['criteria']}), where "
            f"{result['where']['band_hz']} Hz {result['where']['controller']}, singles "
            f"{[(c['effect'], c['holdout_gap_db'], c['holdout_criteria_gap_db']) for c in result['candidates'][:5]]}, "
            f"{elapsed:.1f} s")
    print(info)
    return result, prof, values, info


def check_where(result, case, values, prof, info):
    lo_c, hi_c = result["where"]["band_hz"]
    lo, hi = band_index(lo_c), band_index(hi_c)
    acts = set(np.nonzero(prof >= 0.5 * np.nanmax(prof))[0])
    assert acts & set(range(lo, hi + 1)), f"band {lo_c}-{hi_c} Hz misses where the effect acts; {info}"
    if case in ("human_body", "two_mass"):
        assert hi_c >= values["body_f_hz"] / math.sqrt(2) - 1e-9, info
    if case in UPPER_EFFECTS:
        assert lo_c >= 2.0 and hi_c >= 6.3, info


#: Cases run by `make test-slow` only, so that the default suite keeps to its 4-minute budget on
#: two cores: two withheld effects and one compound (``stiff_spring``) stay in the default run.
SLOW = {"driver_lag", "body_and_delay", "body_and_wide_stops", "free_play_and_stiction",
        "backlash_soft_contact", "stiction", "free_play", "mount_compliance"}


def _marks(cases):
    """``cases`` (a case name, or a tuple of arguments starting with it) with the slow ones marked."""
    out = []
    for c in cases:
        args = c if isinstance(c, tuple) else (c,)
        out.append(pytest.param(*args, marks=pytest.mark.slow) if args[0] in SLOW else pytest.param(*args))
    return out


@pytest.mark.parametrize("case", _marks(["human_body", "control_delay", "stiction", "free_play", "mount_compliance"]))
def test_names_withheld_effect(case, tmp_path):
    result, prof, values, info = blind_case(case, tmp_path)
    v = result["verdict"]
    assert v["effect"] == case, info
    assert v["shrink"] >= 0.5, info
    assert result["candidates"][0]["effect"] == case
    check_where(result, case, values, prof, info)
    if case == "control_delay":
        # a delay acts only where the voltage changes: the gap shows in sky-hook runs
        assert result["where"]["controller"] == "skyhook", info
    # holdout rows: one per held-out run, with all three models
    assert [h["run"] for h in result["holdout"]] == ["hold-0", "hold-1"]


def test_nominal_plus_noise_is_none(tmp_path):
    result, _, _, info = blind_case("none", tmp_path)
    v = result["verdict"]
    assert v["effect"] == "none", info
    assert v["gap_after_db"] == v["gap_before_db"] and v["shrink"] == 0.0
    # the nominal gap itself is within what the noise explains
    assert result["gap"]["gap_db"] <= 2 * result["gap"]["noise_floor_db"] + 0.01, info


@pytest.mark.slow
def test_two_mass_body_is_named_by_one_mass_candidate(tmp_path):
    result, prof, values, info = blind_case("two_mass", tmp_path)
    v = result["verdict"]
    assert v["effect"] == "human_body", info
    assert v["shrink"] >= 0.5, info
    check_where(result, "two_mass", values, prof, info)


def _names(v) -> set:
    return {c["name"] for c in v["components"]}


@pytest.mark.parametrize("case", _marks(list(COMPOUND)))
def test_compound_causes(case, tmp_path):
    """Two causes at once, or a wrong nominal value: every cause is among the components, the
    held-out gap and the held-out TFE error shrink by at least half."""
    result, _, values, info = blind_case(case, tmp_path)
    v = result["verdict"]
    assert set(COMPOUND[case]) <= _names(v), info
    assert len(v["components"]) <= 3
    assert v["shrink"] >= 0.5 and v["shrink_tfe"] >= 0.5, info
    kinds = {c["name"]: c["kind"] for c in v["components"]}
    for part in COMPOUND[case]:
        assert kinds[part] == ("effect" if part in EFFECTS else "calibration"), info


@pytest.mark.parametrize("case,named", _marks([("backlash_soft_contact", {"free_play", "mount_compliance"}),
                                               ("driver_lag", {"control_delay"})]))
def test_form_mismatch(case, named, tmp_path):
    """Data made with physics that is not the candidate's template (a backlash with a rubber
    contact: neither a held piston nor a soft contact is in the free-play template; a driver that
    lags the command, not a transport delay): the causes are among the components, the first is
    one of them, and the held-out gap and TFE error shrink by at least half."""
    result, _, values, info = blind_case(case, tmp_path)
    v = result["verdict"]
    assert named <= _names(v) and v["effect"] in named, info
    assert v["shrink"] >= 0.5 and v["shrink_tfe"] >= 0.5, info


# ------------------------------------------------------------------ the paper's tables (summary level)

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.slow
def test_table2_measurement_is_explained_by_noise(tmp_path):
    """Table 2 (rigid 55 kg weights, sky-hook): the preset was calibrated to the paper's simulation
    column, which the paper finds within 0.6-4.9 % (TFE) and 0.7-6.9 % (s_tx) of the measurement; the
    diagnosis must find that within noise and name no effect."""
    res = run_diagnosis(ROOT / "configs/paper/table2-measured.yaml", plant="paper", progress=False,
                        json_out=tmp_path / "t2.json")
    print(res["line"])
    assert res["verdict"]["effect"] == "none", res["verdict"]
    assert res["where"]["band_hz"] is None and len(res["where"]["rms_ms2"]) == 2
    assert res["holdout_method"].startswith("leave-one-row-out")
    assert len(res["holdout"]) == 3


@pytest.mark.slow
def test_table3_gap_is_located(tmp_path):
    """Table 3 (a seated 90 kg person, sky-hook): the rigid-mass model's gap is real (beyond noise in
    both criteria); what explains it is reported in diagnosis-results.md."""
    res = run_diagnosis(ROOT / "configs/paper/table3-semiactive.yaml", plant="paper", progress=False)
    print(res["line"])
    w = res["where"]
    assert w["criterion"] == "both"
    assert res["gap"]["gap_db"] > 2 * res["gap"]["noise_floor_db"]
    assert w["summary"].startswith("the model over-predicts TFE")
    comps = res["verdict"]["components"]
    assert comps and comps[0] == {**comps[0], "kind": "calibration", "name": "x_stop"}, res["verdict"]
    assert comps[0]["params"]["x_stop"] > 1.2 * load_params("paper").x_stop      # wider stops


@pytest.mark.slow
def test_table3_split_is_a_seated_body_with_wider_stops():
    """Table 3 fitted on the 1.02 and 1.91 m/s^2 rows, held out on 1.36: a compound answer, a
    seated body and wider stops (a calibration error), with the held-out gap and TFE error halved."""
    d = ROOT / "configs/paper/splits"
    res = run_diagnosis(d / "table3-semiactive-fit.yaml", holdout=d / "table3-semiactive-holdout.yaml",
                        plant="paper", progress=False)
    print(res["line"])
    v = res["verdict"]
    assert {(c["kind"], c["name"]) for c in v["components"]} >= {("effect", "human_body"),
                                                                  ("calibration", "x_stop")}, v
    assert v["shrink"] >= 0.5 and v["shrink_tfe"] >= 0.5, v

"""Fast checks of the diagnosis: the gap measure, the location, the noise
floor, the JSON schema, and every refusal (one line, exit 2, nothing written).

The blind proof on withheld effects is in ``test_diagnosis_blind.py``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import pytest

from seat_env import metrics
from seat_env.diagnosis import fit, gap, noise, run_diagnosis, where
from seat_env.cli.diagnose import add_parser, cmd_diagnose
from seat_env.cli.main import main
from seat_env.diagnosis.runs_study import self_split
from seat_env.diagnosis.summary import read_table
from seat_env.errors import InputError
from seat_env.excitation import white_noise
from seat_env.presets import load_params
from seat_env.runs import read_run, write_run
from seat_env.simulate import Controller, replay_arrays, simulate

TINY = fit.Budget(init_per_param=2, init_min=3, n_starts=1, ls_per_param=1, name="tiny")


@pytest.fixture(scope="module")
def params():
    return load_params("paper")


def _run(params, kind="skyhook", load=55.0, rms=1.36, dur=30.0, fs=500.0, seed=1, name="r", u=0.0):
    ctrl = Controller("skyhook") if kind == "skyhook" else Controller("constant", u=u)
    run = simulate(params, load, white_noise(rms, dur, fs, seed=seed), ctrl, name=name)
    run.extra = {}
    return run


def _write(runs, folder: Path) -> Path:
    for r in runs:
        write_run(r, folder)
    return folder


# ------------------------------------------------------------------ gap measure

def test_spectra_match_metrics_transmissibility(params):
    run = _run(params, fs=1000.0, dur=40.0)
    rd = gap.prepare(run)
    f, T = metrics.transmissibility(run.a_base, run.a_seat, run.fs, seg_s=gap.SEG_S)
    np.testing.assert_allclose(f[:rd.f.size], rd.f)
    np.testing.assert_allclose(rd.Tm, T[:rd.f.size], rtol=1e-9)


def test_stroke_lowpass_is_scipys_sosfiltfilt(params):
    """The criteria's stroke low-pass (designed once per rate) is ``scipy.signal.sosfiltfilt``
    bit for bit, on a contiguous record and on a column of a trajectory."""
    from scipy.signal import butter, sosfiltfilt

    from seat_env.diagnosis import criteria

    for fs in (500.0, 1000.0, 40.0):
        run = _run(params, dur=14.0, fs=fs) if fs >= 500 else None
        x = run.x_rel if run is not None else np.random.default_rng(0).normal(size=560)
        rd = gap.prepare_arrays("r", fs, 55.0, "skyhook", x * 0 + 0.1, x * 0, x * 0 + 0.2, x)
        rec = np.column_stack([x * 0, x])
        _, xmax, xmin = criteria.model_blocks(rd.crit, rec[:, 0], rec[:, 1])
        ref = sosfiltfilt(butter(4, min(criteria.LP_HZ, 0.4 * fs), fs=fs, output="sos"), x)[rd.crit.n0:]
        edges = rd.crit.edges
        assert np.array_equal(xmax, [ref[a:b].max() for a, b in zip(edges[:-1], edges[1:])])
        assert np.array_equal(xmin, [ref[a:b].min() for a, b in zip(edges[:-1], edges[1:])])




def test_criteria_of_many_runs_equal_each_run_alone(params):
    """``criteria.model_errors`` (runs of one rate and length filtered as one array) gives
    each run's ``criteria.model`` errors bit for bit, beside runs of other rates and lengths
    and a diverged model."""
    from seat_env.diagnosis import criteria

    rng = np.random.default_rng(4)
    runs = [_run(params, fs=fs, dur=dur) for fs, dur in ((1000.0, 20.0), (1000.0, 20.0), (500.0, 20.0),
                                                         (1000.0, 24.0), (1000.0, 20.0))]
    rds = [gap.prepare(r) for r in runs]
    a = [r.a_seat * rng.uniform(0.8, 1.2) for r in runs]
    x = [r.x_rel * rng.uniform(0.8, 1.2) for r in runs]
    a[4] = a[4].copy()
    a[4][100] = np.nan
    got = criteria.model_errors([rd.crit for rd in rds], a, x)
    for rd, ai, xi, g in zip(rds, a, x, got):
        assert np.array_equal(g, criteria.model(rd.crit, ai, xi, with_floor=False).err_db, equal_nan=True)
    assert np.all(np.isnan(got[4])) and np.all(np.isfinite(np.concatenate(got[:4])))
def test_chain_spectra_reuse_the_ideal_ones_exactly(params):
    """Spectra through a chain taken from the record's ideal spectra (what the chain fit does)
    are those computed from scratch, bit for bit; so is the frequency-domain band ratio."""
    from seat_env import kinematics as kin
    from seat_env.diagnosis import chain_fit as cf
    from seat_env.sensor_chain import IDEAL, ChannelChain, SensorChain

    run = _run(params, dur=24.0, fs=500.0)
    cr = cf.prepare("r", run.a_seat, run.a_base, run.x_rel, run.fs)
    for chain in (IDEAL, SensorChain(a_seat=ChannelChain(skew_s=0.004)),
                  SensorChain(a_base=ChannelChain(lowpass_hz=40.0, lowpass_order=3)),
                  SensorChain(a_seat=ChannelChain(highpass_hz=0.5), x_rel=ChannelChain(gain=1.1))):
        a = kin.spectra(cr.a_seat, cr.a_base, cr.x_rel, cr.fs, chain)
        b = kin.spectra(cr.a_seat, cr.a_base, cr.x_rel, cr.fs, chain, cr.xdd, ideal=cr.ideal)
        for k in ("f", "B", "T_s", "T_b", "T_x", "w_seat", "w_base", "w_unsure"):
            assert np.array_equal(getattr(a, k), getattr(b, k)), k
        assert all(np.array_equal(p, q) for p, q in zip(a.bands, b.bands))
        # the band ratio of the screening, against the band-by-band sums it stands for
        rs, rb, rx = cf.responses(cr.ideal.f, cr.fs, chain)
        Bc = np.conj(cr.ideal.B)
        cs = rs * ((Bc * cr.ideal.T_s).sum(0) * cr.ideal.w_seat)
        cb = rb * ((Bc * cr.ideal.T_b).sum(0) * cr.ideal.w_base)
        cx = rx * (Bc * cr.ideal.T_x).sum(0)
        want = np.full(len(cr.ideal.bands), np.nan + 0j)
        for j, band in enumerate(cr.ideal.bands):
            if band.size:
                k = cs[band].sum() / (cb[band].sum() + cx[band].sum())
                want[j] = np.log(max(abs(k), 1e-300)) + 1j * np.angle(k)
        assert np.array_equal(cr.z(chain, exact=False), want, equal_nan=True)


def test_bands_are_the_third_octaves_0p5_to_10_hz():
    assert gap.NB == 14
    np.testing.assert_allclose(gap.CENTRES, 10 ** (np.arange(-3, 11) / 10))
    assert gap.NOMINAL[0] == 0.5 and gap.NOMINAL[-1] == 10.0
    # contiguous bands
    np.testing.assert_allclose(gap.EDGES[1:, 0], gap.EDGES[:-1, 1])


def test_gap_of_identical_runs_is_zero(params, tmp_path):
    run = _run(params)
    rd = gap.prepare(run)
    rec = replay_arrays(params, run.load_kg, run.a_base, run.u, run.fs)
    assert gap.run_gap(rd, rec[:, 0]) < 1e-9
    # also through the files (9 significant digits)
    write_run(run, tmp_path)
    rd2 = gap.prepare(read_run(tmp_path / "r"))
    rec2 = replay_arrays(params, rd2.load_kg, rd2.a_base, rd2.u, rd2.fs)
    c = gap.compare([rd2], [rec2])
    assert c.gap < 1e-4
    assert np.all(c.band_abs < 1e-4)


def _with_band_gain(a: np.ndarray, fs: float, lo: float, hi: float, db: float) -> np.ndarray:
    """``a`` with a smooth gain of ``db`` between ``lo`` and ``hi`` Hz (zero-phase, in the FFT)."""
    A = np.fft.rfft(a)
    f = np.fft.rfftfreq(a.size, 1 / fs)
    g = np.ones_like(f)
    inside = (f >= lo) & (f <= hi)
    g[inside] = 10 ** (db / 20)
    return np.fft.irfft(A * g, a.size)


def test_gap_sits_in_the_band_where_the_measurement_differs(params):
    run = _run(params, kind="constant", fs=1000.0, dur=60.0)
    model = replay_arrays(params, run.load_kg, run.a_base, run.u, run.fs)
    c4 = gap.CENTRES[9]                                       # the 4 Hz band
    lo, hi = gap.EDGES[9]
    run.a_seat = _with_band_gain(run.a_seat, run.fs, lo + 0.1, hi - 0.1, 3.0)
    rd = gap.prepare(run)
    c = gap.compare([rd], [model])
    b = c.band_abs[0]
    assert abs(b[9] - 3.0) < 0.6, b
    others = np.delete(b, [8, 9, 10])
    assert np.all(others < 0.1), b
    assert c.band_signed[0][9] < -2.0                        # the model under-predicts there
    prof, fl = where.band_profile(c.band_abs, c.band_floor)
    assert where.locate_band(prof, fl) == (9, 9)
    assert abs(c4 - 3.98) < 0.01


def test_noise_floor_follows_sensor_noise(params):
    rng = np.random.default_rng(0)
    base = _run(params, fs=1000.0, dur=40.0)
    model = replay_arrays(params, base.load_kg, base.a_base, base.u, base.fs)
    floors, gaps = [], []
    for sigma in (0.02, 0.1, 0.3):
        run = _run(params, fs=1000.0, dur=40.0)
        run.a_seat = run.a_seat + rng.normal(0, sigma, run.a_seat.size)
        c = gap.compare([gap.prepare(run)], [model])
        floors.append(c.floor)
        gaps.append(c.gap)
    assert floors[0] < floors[1] < floors[2]
    # the exact model's gap is what the floor predicts (within a factor 2)
    for g, f in zip(gaps, floors):
        assert 0.5 * f < g < 2.0 * f, (gaps, floors)
    assert noise.verdict_threshold(floors[1]) == pytest.approx(max(0.01, 0.5 * floors[1]))


def test_time_window_sees_a_growing_gap(params):
    run = _run(params, fs=500.0, dur=80.0)
    model = replay_arrays(params, run.load_kg, run.a_base, run.u, run.fs)[:, 0]
    rd = gap.prepare(run)
    assert where.locate_time([rd], [model])[0] is None       # exact model: nothing grows
    t = np.arange(run.a_seat.size) / run.fs
    drift = run.a_seat * (1.0 + 0.4 * t / t[-1])              # a seat that gains 40 % through the run
    run.a_seat = drift
    span, info = where.locate_time([gap.prepare(run)], [model])
    assert span is not None, info
    assert 0.0 <= span[0] < span[1] <= 80.0


def test_controller_location():
    names = ["constant", "constant", "skyhook", "skyhook"]
    gaps = np.array([0.02, 0.021, 0.3, 0.25])
    floors = np.array([0.02, 0.02, 0.02, 0.02])
    assert where.locate_controller(names, gaps, floors)[0] == "skyhook"
    assert where.locate_controller(names, np.array([0.3, 0.2, 0.3, 0.25]), floors)[0] == "all"
    assert where.locate_controller(names, np.array([0.3, 0.2, 0.02, 0.021]), floors)[0] == "constant"


def test_self_split_is_stratified(params):
    runs = [_run(params, kind=k, rms=r, seed=i, name=f"r{i}", dur=12.0)
            for i, (k, r) in enumerate([("constant", 1.0), ("constant", 1.4), ("constant", 1.9),
                                        ("skyhook", 1.0), ("skyhook", 1.9), ("skyhook", 1.4)])]
    rds = [gap.prepare(r) for r in runs]
    fit_idx, hold_idx, desc = self_split(rds)
    assert sorted(fit_idx + hold_idx) == list(range(6))
    assert {rds[i].controller for i in hold_idx} == {"constant", "skyhook"}
    assert {rds[i].controller for i in fit_idx} == {"constant", "skyhook"}
    assert "split" in desc
    with pytest.raises(InputError, match="one run"):
        self_split(rds[:1])


def test_parameter_space_round_trip():
    for name in ("human_body", "control_delay", "stiction", "free_play", "mount_compliance"):
        sp = fit.Space.of(name)
        x = np.linspace(0.1, 0.9, sp.n)
        np.testing.assert_allclose(sp.unit(sp.values(x)), x, atol=1e-12)
        p = sp.phys(np.zeros(sp.n)), sp.phys(np.ones(sp.n))
        np.testing.assert_allclose(p[0], sp.lo)
        np.testing.assert_allclose(p[1], sp.hi)
    assert fit.Space.of("control_delay").log[0]              # 2-120 ms spans more than a decade
    assert not fit.Space.of("human_body").log.any()


# ------------------------------------------------------------------ end to end (small)

def test_schema_and_outputs(params, tmp_path):
    rng = np.random.default_rng(3)
    runs = [_run(params, kind=k, rms=r, seed=10 + i, name=f"r{i}", u=2.0)
            for i, (k, r) in enumerate([("constant", 1.02), ("skyhook", 1.36), ("constant", 1.91),
                                        ("skyhook", 1.91)])]
    for r in runs:
        r.a_seat = r.a_seat + rng.normal(0, 0.05, r.a_seat.size)
    d = _write(runs, tmp_path / "runs")
    out = tmp_path / "out" / "diag.json"
    rep = tmp_path / "rep"
    res = run_diagnosis(d, holdout=None, json_out=out, report_dir=rep, progress=False, budget=TINY,
                        effects=["control_delay", "free_play"], workers=1)
    doc = json.loads(out.read_text())
    assert doc == json.loads(json.dumps(res))
    assert doc["schema"] == "seat-env/diagnosis/2"
    w = doc["where"]
    assert set(w) >= {"band_hz", "runs", "controller", "time_s", "summary"}
    assert len(w["band_hz"]) == 2 and w["band_hz"][0] <= w["band_hz"][1]
    assert w["controller"] in ("constant", "skyhook", "all")
    assert isinstance(w["summary"], str) and w["summary"]
    assert [c["effect"] for c in doc["candidates"]] and all(
        set(c) >= {"effect", "params", "fit_gap_db", "holdout_gap_db"} for c in doc["candidates"])
    gaps = [c["holdout_gap_db"] for c in doc["candidates"]]
    assert gaps == sorted(gaps)
    v = doc["verdict"]
    assert set(v) >= {"effect", "gap_before_db", "gap_after_db", "shrink"}
    assert v["effect"] == "none"                             # the data are nominal
    assert v["components"] == [] and v["explained"] == "none" and v["residual_above_noise_db"] == 0.0
    assert v["shrink"] == 0.0 and v["shrink_tfe"] == 0.0 and v["shrink_s_tx"] == 0.0
    assert v["gap_after_db"] == v["gap_before_db"]
    assert {c["kind"] for c in doc["candidates"]} == {"effect", "calibration"}
    assert doc["holdout_method"].startswith("split")
    assert len(doc["holdout"]) == len(doc["holdout_runs"]) >= 1
    for h in doc["holdout"]:
        for k in ("measured", "nominal", "augmented"):
            assert set(h[k]) == {"tfe", "s_tx_mm"}
    assert (rep / "report.md").is_file()
    for png in ("transmissibility.png", "psd.png", "gap_bands.png", "ranking.png"):
        assert (rep / png).stat().st_size > 1000
    assert "Verdict" in (rep / "report.md").read_text()
    assert not list(tmp_path.glob("**/*.tmp"))


def test_cmd_diagnose_is_callable_directly(params, tmp_path, capsys):
    runs = [_run(params, kind=k, seed=30 + i, name=f"r{i}", dur=20.0) for i, k in enumerate(["constant", "skyhook"])]
    d = _write(runs, tmp_path / "runs")
    hold = _write([_run(params, seed=40, name="h0", dur=20.0)], tmp_path / "hold")
    ns = argparse.Namespace(runs=str(d), plant="paper", holdout=str(hold), json=str(tmp_path / "o.json"),
                            report=None, effects="control_delay", quick=True, workers=1, no_progress=True)
    assert cmd_diagnose(ns) == 0
    assert "verdict" in capsys.readouterr().out
    assert json.loads((tmp_path / "o.json").read_text())["holdout_runs"] == ["h0"]
    ap = argparse.ArgumentParser()
    add_parser(ap.add_subparsers())                          # the handler wires into any parser


# ------------------------------------------------------------------ refusals

@pytest.fixture(scope="module")
def good_runs(tmp_path_factory, params):
    d = tmp_path_factory.mktemp("good")
    _write([_run(params, kind=k, seed=50 + i, name=f"g{i}", dur=12.0) for i, k in enumerate(["constant", "skyhook"])],
           d)
    return d


def _refused(argv, capsys, must_contain: str, written: list[Path] = ()):
    code = main(["diagnose", *argv])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    errors = [ln for ln in err if ln.startswith("seat-env: error:")]
    assert len(errors) == 1 and "Traceback" not in "\n".join(err), err
    assert must_contain in errors[0], errors[0]
    for p in written:
        assert not Path(p).exists(), p


def test_refuses_missing_and_empty_folders(tmp_path, good_runs, capsys):
    out = tmp_path / "o.json"
    empty = tmp_path / "empty"
    empty.mkdir()
    _refused([str(tmp_path / "nope"), "--json", str(out)], capsys, "no such folder", [out])
    _refused([str(empty), "--json", str(out)], capsys, "holds no runs", [out])
    _refused([str(good_runs), "--holdout", str(empty), "--json", str(out)], capsys, "--holdout", [out])
    _refused([str(good_runs), "--holdout", str(good_runs), "--json", str(out)], capsys, "RUNS_DIR itself", [out])
    _refused([str(good_runs), "--json", str(tmp_path)], capsys, "names a folder", [])
    _refused([str(good_runs), "--plant", "nosuch", "--json", str(out)], capsys, "nosuch", [out])
    _refused([str(good_runs), "--effects", "gremlins", "--json", str(out)], capsys, "unknown effect", [out])


def test_refuses_bad_runs(tmp_path, params, capsys):
    run = _run(params, dur=12.0, name="bad")
    out = tmp_path / "o.json"
    rep = tmp_path / "rep"

    def folder(name, mutate_csv=None, mutate_meta=None, drop=None):
        d = tmp_path / name
        write_run(run, d)
        _write([_run(params, kind="constant", dur=12.0, name="ok", seed=9)], d)
        csv, js = d / "bad.csv", d / "bad.json"
        if mutate_csv:
            csv.write_text(mutate_csv(csv.read_text()))
        if mutate_meta:
            meta = json.loads(js.read_text())
            mutate_meta(meta)
            js.write_text(json.dumps(meta))
        if drop:
            (d / drop).unlink()
        return d

    def nan_value(text):
        lines = text.splitlines()
        cells = lines[5].split(",")
        cells[2] = "nan"
        lines[5] = ",".join(cells)
        return "\n".join(lines) + "\n"

    def mm_stroke(text):
        lines = text.splitlines()
        hdr = lines[0].split(",")
        j = hdr.index("x_rel")
        out_lines = [lines[0]]
        for ln in lines[1:]:
            c = ln.split(",")
            c[j] = repr(float(c[j]) * 1000 + 1.0)
            out_lines.append(",".join(c))
        return "\n".join(out_lines) + "\n"

    def drop_col(text):
        return "\n".join(",".join(c for k, c in enumerate(ln.split(",")) if k != 4) for ln in text.splitlines()) + "\n"

    def short(text):
        return "\n".join(text.splitlines()[:3000]) + "\n"

    def jitter_t(text):
        lines = text.splitlines()
        c = lines[100].split(",")
        c[0] = repr(float(c[0]) + 0.0007)
        lines[100] = ",".join(c)
        return "\n".join(lines) + "\n"

    cases = [
        (folder("a", drop="bad.json"), "missing JSON half"),
        (folder("b", drop="bad.csv"), "missing CSV half"),
        (folder("c", mutate_csv=nan_value), "not finite"),
        (folder("d", mutate_csv=mm_stroke), "values must be SI"),
        (folder("e", mutate_csv=drop_col), "missing required column"),
        (folder("f", mutate_csv=short), "at least 10 s"),
        (folder("g", mutate_csv=jitter_t), "non-uniform sampling"),
        (folder("h", mutate_meta=lambda m: m["controller"].update(type="pid")), "unknown controller type"),
        (folder("i", mutate_meta=lambda m: m.update(load_kg=0.0)), "load_kg is 0"),
    ]
    for d, msg in cases:
        _refused([str(d), "--json", str(out), "--report", str(rep)], capsys, msg, [out, rep])


def test_refuses_bad_tables(tmp_path, capsys):
    out = tmp_path / "o.json"
    good = "load_kg,controller,rms_ms2,tfe,s_tx_mm\n55,skyhook,1.02,1.018,14.8\n55,skyhook,1.36,1.016,21.5\n"
    cases = {
        "missing.csv": ("load_kg,controller,rms_ms2,tfe\n55,skyhook,1.02,1.0\n", "missing column 's_tx_mm'"),
        "ctrl.csv": ("load_kg,controller,rms_ms2,tfe,s_tx_mm\n55,pid,1.02,1.0,14\n", "unknown controller 'pid'"),
        "nan.csv": ("load_kg,controller,rms_ms2,tfe,s_tx_mm\n55,skyhook,1.02,abc,14\n", "is not a number"),
        "metres.csv": ("load_kg,controller,rms_ms2,tfe,s_tx_mm\n55,skyhook,1.02,1.0,0.0148\n", "metres"),
        "zero.csv": ("load_kg,controller,rms_ms2,tfe,s_tx_mm\n0,skyhook,1.02,1.0,14\n", "load_kg"),
        "empty.yaml": ("rows: []\n", "holds no rows"),
        "notrows.yaml": ("foo: 1\n", "rows"),
        "yctrl.yaml": ("- {load_kg: 90, controller: lqr, rms_ms2: 1.0, tfe: 0.9, s_tx_mm: 20}\n", "row 1"),
        "u.yaml": ("- {load_kg: 90, controller: skyhook, rms_ms2: 1.0, tfe: 0.9, s_tx_mm: 20, u: 2}\n", "'u'"),
        "typo.yaml": ("- {load_kg: 90, controller: constant, rms_ms2: 1.0, tfe: 0.9, s_tx_mm: 20, U: 2}\n",
                      "row 1: unknown column 'U'"),
        "twice.yaml": ("- {load_kg: 55, load_kg: 90, controller: skyhook, rms_ms2: 1.0, tfe: 0.9, s_tx_mm: 20}\n",
                       "appears twice"),
        "typo.csv": ("load_kg,controller,rms_ms2,tfe,s_tx_mm,sxt\n55,skyhook,1.02,1.0,14,1\n", "unknown column 'sxt'"),
    }
    for name, (text, msg) in cases.items():
        p = tmp_path / name
        p.write_text(text)
        _refused([str(p), "--json", str(out)], capsys, msg, [out])
    g = tmp_path / "good.csv"
    g.write_text(good)
    _refused([str(g), "--holdout", str(tmp_path), "--json", str(out)], capsys, "--holdout must be a table", [out])
    one = tmp_path / "one.csv"
    one.write_text(good.splitlines()[0] + "\n" + good.splitlines()[1] + "\n")
    _refused([str(one), "--json", str(out)], capsys, "one row", [out])
    # a run's CSV is not a table
    run_csv = tmp_path / "run.csv"
    run_csv.write_text("t,a_base,a_seat,x_rel,u\n0,0,0,0,0\n")
    _refused([str(run_csv), "--json", str(out)], capsys, "measured run's CSV", [out])


def test_read_tables_csv_and_yaml(tmp_path):
    c = tmp_path / "t.csv"
    c.write_text("controller,load_kg,rms_ms2,tfe,s_tx_mm,u\nconstant,90,1.02,1.05,18.2,0\nskyhook,90,1.02,0.88,21.1,\n")
    rows = read_table(c)
    assert [r.controller for r in rows] == ["constant", "skyhook"]
    assert rows[0].u == 0.0 and rows[1].u is None
    assert len({r.name for r in rows}) == 2
    t2 = read_table(Path(__file__).resolve().parents[1] / "configs/paper/table2-measured.yaml")
    assert [(r.load_kg, r.controller, r.rms_ms2) for r in t2] == [(55.0, "skyhook", x) for x in (1.02, 1.36, 1.91)]
    assert [r.tfe for r in t2] == [1.018, 1.016, 1.012] and [r.s_tx_mm for r in t2] == [14.8, 21.5, 30.6]
    t3 = read_table(Path(__file__).resolve().parents[1] / "configs/paper/table3-semiactive.yaml")
    assert [(r.load_kg, r.tfe, r.s_tx_mm) for r in t3] == [(90.0, 0.881, 21.1), (90.0, 0.857, 34.2),
                                                          (90.0, 0.862, 39.4)]


def test_leave_one_run_out(params, tmp_path):
    rng = np.random.default_rng(4)
    runs = [_run(params, kind=k, seed=60 + i, name=f"r{i}", dur=30.0) for i, k in
            enumerate(["constant", "skyhook", "skyhook"])]
    for r in runs:
        r.a_seat = r.a_seat + rng.normal(0, 0.05, r.a_seat.size)
    d = _write(runs, tmp_path / "runs")
    res = run_diagnosis(d, progress=False, budget=TINY, effects=["control_delay"], calibrations=["x_stop"],
                       self_holdout="loro", workers=1)
    assert res["holdout_method"].startswith("leave-one-run-out")
    assert sorted(res["holdout_runs"]) == ["r0", "r1", "r2"]
    assert len(res["candidates"][0]["fold_params"]) == 3
    assert res["verdict"]["effect"] == "none"


def test_table_path_end_to_end(tmp_path):
    """A two-row table through the summary-level path (one candidate, a tiny budget)."""
    t = tmp_path / "t.csv"
    t.write_text("load_kg,controller,rms_ms2,tfe,s_tx_mm\n55,skyhook,1.02,1.018,14.8\n55,skyhook,1.36,1.016,21.5\n")
    out = tmp_path / "t.json"
    res = run_diagnosis(t, json_out=out, report_dir=tmp_path / "rep", progress=False, budget=TINY,
                        effects=["control_delay"], calibrations=[], workers=1)
    doc = json.loads(out.read_text())
    assert doc["schema"] == "seat-env/diagnosis/2" and doc["input"]["kind"] == "table"
    w = doc["where"]
    assert w["band_hz"] is None and w["time_s"] is None and len(w["rms_ms2"]) == 2
    assert w["controller"] in ("constant", "skyhook", "all") and w["summary"]
    assert doc["holdout_method"].startswith("leave-one-row-out")
    assert [h["run"] for h in doc["holdout"]] == ["skyhook-55kg-1.02ms2", "skyhook-55kg-1.36ms2"]
    for h in doc["holdout"]:
        assert set(h["measured"]) == set(h["nominal"]) == set(h["augmented"]) == {"tfe", "s_tx_mm"}
    v = doc["verdict"]
    assert v["effect"] in ("none", "control_delay")
    assert [c["name"] for c in v["components"]] == ([] if v["effect"] == "none" else ["control_delay"])
    assert doc["gap"]["gap_db"] > 0 and doc["noise"]["fit_rows_db"] > 0
    assert (tmp_path / "rep" / "criteria.png").is_file() and (tmp_path / "rep" / "report.md").is_file()
    assert res["candidates"][0]["effect"] == "control_delay"

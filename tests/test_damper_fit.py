"""``fit-damper``: identification of the paper's MR-damper model (seat_env.damper)."""

from __future__ import annotations

import argparse
import gzip
import json
import os
from pathlib import Path

import numpy as np
import pytest

from seat_env.cli import fit_damper as CLI
from seat_env.damper import data as DD
from seat_env.damper import fit as DF
from seat_env.damper import output as DO
from seat_env.damper.kernels import paper_force, paper_states
from seat_env.damper.signals import Signals, nrmse
from seat_env.errors import InputError
from seat_env.plant import kernel as K

ROOT = Path(__file__).resolve().parents[1]
SHARED = Path(os.environ.get("SEAT_ENV_SHARED", ROOT.parent / "shared"))
DYKE = SHARED / "data" / "mr-damper-dyke" / "ranran_50_converted.csv.gz"

#: The synthetic damper: eqs. (2)-(5) with z normalised (delta = beta + gamma), k_mr = 1.
TRUE = dict(t_mr=0.006, beta=1500.0, gamma=500.0, a1=400.0, a0=800.0, c=2000.0,
            b2=-15.0, b1=200.0, b0=80.0, f0=-25.0)
FS = 2000.0


def _P(p: dict) -> np.ndarray:
    P = np.zeros(K.PARAM.size)
    P[K.PARAM.delta] = p["beta"] + p["gamma"]
    P[K.PARAM.beta], P[K.PARAM.gamma] = p["beta"], p["gamma"]
    P[K.PARAM.a1], P[K.PARAM.a0], P[K.PARAM.c] = p["a1"], p["a0"], p["c"]
    P[K.PARAM.b2], P[K.PARAM.b1], P[K.PARAM.b0], P[K.PARAM.f0] = p["b2"], p["b1"], p["b0"], p["f0"]
    P[K.PARAM.inv_t_mr], P[K.PARAM.k_mr] = 1.0 / p["t_mr"], 1.0
    return P


def synthetic(n: int = 30000, seed: int = 3, noise: float = 0.005):
    """Random displacement (0.3-15 Hz, 3 mm RMS), a random multi-level command
    and the paper model's force with white noise of ``noise`` x its std."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) / FS
    f = rng.uniform(0.3, 15.0, 40)
    ph = rng.uniform(0, 2 * np.pi, 40)
    amp = 1.0 / (1.0 + f)
    x = (amp * np.sin(2 * np.pi * f * t[:, None] + ph)).sum(1)
    v = (amp * 2 * np.pi * f * np.cos(2 * np.pi * f * t[:, None] + ph)).sum(1)
    k = 0.003 / x.std()
    x, v = x * k, v * k
    u = np.empty(n)
    j = 0
    while j < n:
        dwell = max(1, int(rng.exponential(0.05) * FS))
        u[j:j + dwell] = rng.choice([0.0, rng.uniform(0.0, 2.5), 2.5])
        j += dwell
    P = _P(TRUE)
    z, i, F = np.empty(n), np.empty(n), np.empty(n)
    paper_states(x, v, u, P, 1.0 / FS, z, i)
    paper_force(x, v, z, i, P, F)
    F = F + noise * F.std() * rng.standard_normal(n)
    return t, x, v, u, F


def write_csv(path: Path, cols: dict[str, np.ndarray], gz: bool = False) -> Path:
    names = list(cols)
    data = np.column_stack([cols[k] for k in names])
    lines = [",".join(f'"{k}"' for k in names)] + [",".join(f"{v:.10g}" for v in row) for row in data]
    text = "\n".join(lines) + "\n"
    if gz:
        path.write_bytes(gzip.compress(text.encode()))
    else:
        path.write_text(text)
    return path


@pytest.fixture(scope="module")
def synth_csv(tmp_path_factory) -> Path:
    """The synthetic record as a .csv.gz with x in cm, v in mm/s, force in kN, columns shuffled."""
    t, x, v, u, F = synthetic()
    d = tmp_path_factory.mktemp("synth")
    return write_csv(d / "synth.csv.gz", {"F_kN": F / 1e3, "volt": u, "t": t, "xcm": x * 100,
                                          "junk": np.zeros_like(t), "vmm": v * 1e3}, gz=True)


def ns(**kw) -> argparse.Namespace:
    return argparse.Namespace(**kw)


# ----------------------------------------------------------------------------- identification


def test_synthetic_paper_model_is_recovered(synth_csv, tmp_path, capsys):
    out = tmp_path / "fit.json"
    rc = CLI.run(ns(file=str(synth_csv), x="xcm:cm", v="vmm:mm/s", u="volt", force="F_kN:kN",
                              model="paper", json=str(out), quiet=True))
    assert rc == 0
    res = json.loads(out.read_text())
    assert res["model"] == "paper" and "_traces" not in res
    assert res["n_samples"] == 30000 and res["fs_hz"] == pytest.approx(FS, rel=1e-6)
    # the noise floor is 0.005: the force is recovered within it
    assert res["nrmse_fit"] < 0.01 and res["nrmse_holdout"] < 0.01
    assert res["beats_baseline"] and res["baseline_nrmse_holdout"] > 5 * res["nrmse_holdout"]
    p = res["params"]
    assert p["delta"] == pytest.approx(p["beta"] + p["gamma"])
    assert p["k_mr"] == 1.0
    for key in ("t_mr", "beta", "gamma", "a1", "a0", "c", "b2", "b1", "b0", "f0"):
        assert p[key] == pytest.approx(TRUE[key], rel=0.01), key
    assert "wrote" in capsys.readouterr().out


def test_synthetic_spencer_model_is_recovered():
    from seat_env.damper.kernels import NOUT, SPENCER_NL, spencer_1997_start, spencer_sim

    t, x, v, u, _ = synthetic(n=20000)
    true = spencer_1997_start()
    true.update(n=1.5, r=0.3, eta_up=300.0, eta_down=80.0, c1c=2000.0, ac=30.0, delay=1.0, skew=0.5, lam=3000.0)
    rec = DD.DamperRecord("synthetic", 1.0 / FS, x, v, u, np.zeros_like(x))
    s = Signals.of(rec)
    out = np.empty((s.n, NOUT))
    assert spencer_sim(s.x, s.v, s.vc, s.a, s.u, np.array([true[k] for k in SPENCER_NL]), s.h, out)
    F = out[:, 0] + 500.0 * out[:, 1] - 20.0
    rec.force = F + 0.005 * F.std() * np.random.default_rng(0).standard_normal(F.size)
    res = DF.fit_record(rec, model="spencer", quick=True)
    assert res["model"] == "spencer" and res["nrmse_holdout"] < 0.01
    p = res["params"]
    for key in ("lam", "r", "n", "eta_up", "eta_down", "delay", "skew", "aa", "ab", "c0a"):
        assert p[key] == pytest.approx(true[key], rel=0.03), key
    assert p["k1"] == pytest.approx(500.0, rel=0.1) and p["f0"] == pytest.approx(-20.0, abs=1.0)


def test_fit_record_on_arrays_and_plot(tmp_path):
    t, x, v, u, F = synthetic(n=12000, seed=5)
    rec = DD.DamperRecord("synthetic", 1.0 / FS, x, v, u, F)
    res = DF.fit_record(rec, holdout=0.25, model="paper", quick=True)
    assert res["n_fit"] == 9000 and res["n_holdout"] == 3000
    assert res["nrmse_holdout"] < 0.02
    assert set(res["models"]) == {"baseline", "paper"}
    png = tmp_path / "fit.png"
    DO.plot_fit(png, rec, res)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_nrmse_definition():
    m = np.array([1.0, 2.0, 3.0, 4.0])
    assert nrmse(m, m) == 0.0
    assert nrmse(np.full(4, m.mean()), m) == pytest.approx(1.0)


def test_parser_registers_the_command():
    ap = argparse.ArgumentParser(prog="seat-env")
    CLI.add_parser(ap.add_subparsers(dest="command"))
    a = ap.parse_args(["fit-damper", "f.csv.gz", "--x", "D:cm", "--v", "V:cm/s", "--u", "Y", "--force", "F"])
    assert a.func is CLI.run
    assert (a.file, a.x, a.v, a.u, a.force, a.holdout, a.model) == ("f.csv.gz", "D:cm", "V:cm/s", "Y", "F", 0.3,
                                                                     "best")
    assert a.json is None and a.plot is None and a.fs is None and a.t_col is None


# ----------------------------------------------------------------------------- refusals


@pytest.fixture()
def small(tmp_path):
    """A valid small record (2000 samples) and a writer of broken copies of it."""
    t, x, v, u, F = synthetic(n=2000, seed=7)
    cols = {"t": t, "x": x * 100, "v": v * 100, "u": u, "F": F}

    def make(name="rec.csv", **change):
        c = dict(cols)
        for k, val in change.items():
            if val is None:
                c.pop(k)
            else:
                c[k] = val
        return write_csv(tmp_path / name, c)

    return make


def _refused(tmp_path, file, match, **kw):
    out = tmp_path / "out" / "fit.json"
    png = tmp_path / "out" / "fit.png"
    args = dict(file=str(file), x="x:cm", v="v:cm/s", u="u", force="F", json=str(out), plot=str(png), quiet=True)
    args.update(kw)
    with pytest.raises(InputError, match=match) as ei:
        CLI.run(ns(**args))
    msg = str(ei.value)
    assert "\n" not in msg and msg.strip() == msg and len(msg) < 300
    assert not out.exists() and not png.exists() and not (tmp_path / "out").exists()
    return msg


def test_refuses_missing_column(small, tmp_path):
    msg = _refused(tmp_path, small(), r"no column 'G' \(--force\)", force="G")
    assert "rec.csv" in msg and "columns: t, x, v, u, F" in msg


def test_refuses_bad_unit(small, tmp_path):
    _refused(tmp_path, small(), r"--x 'x:inch': unknown unit 'inch' \(use m, cm, mm\)", x="x:inch")
    _refused(tmp_path, small(), r"--force 'F:lbf': unknown unit", force="F:lbf")


def test_refuses_inconsistent_units(small, tmp_path):
    # v given in cm/s but read as SI m/s: 100 x dx/dt
    _refused(tmp_path, small(), r"--v 'v' has 100 x the RMS of dx/dt", v="v")


def test_refuses_nan(small, tmp_path):
    t, x, v, u, F = synthetic(n=2000, seed=7)
    F = F.copy()
    F[500] = np.nan
    _refused(tmp_path, small(F=F), r"line 502: column 'F': value 'nan' is not finite")


def test_refuses_non_numeric(small, tmp_path):
    f = small()
    lines = f.read_text().splitlines()
    cells = lines[10].split(",")
    cells[3] = "abc"
    lines[10] = ",".join(cells)
    f.write_text("\n".join(lines) + "\n")
    _refused(tmp_path, f, r"line 11: column 'u': value 'abc' is not a number")
    cells[3] = ""
    lines[10] = ",".join(cells)
    f.write_text("\n".join(lines) + "\n")
    _refused(tmp_path, f, r"line 11: column 'u' is empty")


def test_refuses_too_short(small, tmp_path):
    t, x, v, u, F = synthetic(n=2000, seed=7)
    f = write_csv(tmp_path / "short.csv", {"t": t[:900], "x": x[:900] * 100, "v": v[:900] * 100, "u": u[:900],
                                           "F": F[:900]})
    _refused(tmp_path, f, r"only 900 samples; at least 1429 needed")


def test_refuses_bad_time(small, tmp_path):
    t = np.arange(2000) / FS
    t2 = t.copy()
    t2[100] = t2[99]
    _refused(tmp_path, small(t=t2), r"line 102: column 't': time does not increase")
    t3 = t.copy()
    t3[1000:] += 0.01
    _refused(tmp_path, small(t=t3), r"column 't': non-uniform sampling")
    _refused(tmp_path, small(t=None), r"no time column 't'; name it with --t COL or give the sample rate with --fs")
    _refused(tmp_path, small(), r"gives 2000 Hz but --fs says 1000 Hz", fs=1000.0)


def test_refuses_bad_options(small, tmp_path):
    f = small()
    _refused(tmp_path, f, r"--holdout: expected a fraction between 0.05 and 0.8", holdout=0.95)
    _refused(tmp_path, f, r"--plot writes PNG", plot=str(tmp_path / "out" / "fit.pdf"))
    _refused(tmp_path, tmp_path / "absent.csv", r"absent.csv: no such file")
    (tmp_path / "bin.csv").write_bytes(b"\xff\xfe\x00garbage")
    _refused(tmp_path, tmp_path / "bin.csv", r"not a text file")


def test_file_without_time_column_uses_fs(small, tmp_path):
    rec = DD.read_damper_csv(small(t=None), "x:cm", "v:cm/s", "u", "F", fs=FS)
    assert rec.h == pytest.approx(1.0 / FS) and rec.n == 2000
    assert rec.columns == {"x": "x:cm", "v": "v:cm/s", "u": "u:V", "force": "F:N"}


# ----------------------------------------------------------------------------- the real record


def _dyke() -> Path:
    if not DYKE.exists():
        pytest.skip(f"../shared/data absent: {DYKE} is only on development and CI machines")
    return DYKE


def test_dyke_record_holdout(tmp_path):
    """Dyke's white-noise test of the Spencer et al. damper: the selected model
    reaches NRMSE <= 0.12 on the last 30 % and beats the baseline. Quick mode (a
    smaller iteration budget; the same full-rate record) keeps this under a
    minute; ``test_dyke_record_cli_default`` runs the command's own budget."""
    out = tmp_path / "dyke.json"
    rc = CLI.run(ns(file=str(_dyke()), x="D:cm", v="V:cm/s", u="Y", force="F", json=str(out),
                              quiet=True, quick=True))
    assert rc == 0
    res = json.loads(out.read_text())
    assert res["n_samples"] == 74068 and res["fs_hz"] == pytest.approx(3004.8, rel=1e-3)
    assert res["nrmse_holdout"] <= 0.12
    assert res["nrmse_holdout"] < res["baseline_nrmse_holdout"] and res["beats_baseline"]
    assert res["model"] == "spencer"      # chosen on the inner validation, not the hold-out
    m = res["models"]
    assert m["spencer"]["nrmse_inner_validation"] < m["paper"]["nrmse_inner_validation"]
    assert m["paper"]["nrmse_holdout"] < m["baseline"]["nrmse_holdout"]


@pytest.mark.slow
def test_dyke_record_cli_default(tmp_path):
    out = tmp_path / "dyke.json"
    assert CLI.run(ns(file=str(_dyke()), x="D:cm", v="V:cm/s", u="Y", force="F", json=str(out),
                                plot=str(tmp_path / "dyke.png"), quiet=True)) == 0
    res = json.loads(out.read_text())
    assert res["nrmse_holdout"] <= 0.12 and res["beats_baseline"]


def test_the_fit_estimates_its_memory_from_the_samples(monkeypatch):
    """Past the budget, the fit is refused in one line before anything is allocated."""
    t, x, v, u, F = synthetic(n=2000, seed=7)
    rec = DD.DamperRecord("rec.csv", float(t[1] - t[0]), x, v, u, F)
    monkeypatch.setenv("SEAT_ENV_MEMORY_BUDGET", "1M")
    with pytest.raises(InputError, match=r"fit-damper: rec.csv \(2000 samples\) needs about 2.4 MB .*budget"):
        DF.fit_record(rec, quick=True)


def test_refuses_a_row_with_a_value_missing_or_extra(small, tmp_path):
    """A row of the wrong length would shift its values into other columns: refused even
    where the columns read are all present in it."""
    f = small()
    lines = f.read_text().splitlines()
    n = len(lines[0].split(","))
    lines[10] = lines[10] + ",0.0"
    f.write_text("\n".join(lines) + "\n")
    _refused(tmp_path, f, rf"line 11: {n + 1} values for {n} columns")

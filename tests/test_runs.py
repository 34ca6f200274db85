"""The measured-run contract: reading, writing and every refusal (library and CLI)."""

import json
import shutil
import warnings

import numpy as np
import pytest

from seat_env.errors import RunFormatError
from seat_env.excitation import white_noise
from seat_env.runs import RunWarning, read_run, write_run
from seat_env.simulate import Controller, simulate

from conftest import run_main


@pytest.fixture(scope="module")
def good_run(tmp_path_factory, paper):
    d = tmp_path_factory.mktemp("runs")
    run = simulate(paper, 55.0, white_noise(1.36, 32.0, 500.0, seed=2), Controller("skyhook"), name="r1")
    write_run(run, d)
    return d / "r1"


def copy_run(src, dst_dir, name="r1"):
    for ext in (".csv", ".json"):
        shutil.copy(f"{src}{ext}", dst_dir / f"{name}{ext}")
    return dst_dir / name


def test_round_trip(good_run, tmp_path):
    run = read_run(good_run)
    assert run.fs == pytest.approx(500.0)
    assert run.load_kg == 55.0 and run.controller["type"] == "skyhook"
    write_run(run, tmp_path)
    again = read_run(tmp_path / "r1.csv")
    for col in ("t", "a_base", "a_seat", "x_rel", "u"):
        np.testing.assert_allclose(again.column(col), run.column(col), rtol=1e-8, atol=1e-12)
    assert set(again.extra) >= {"i", "f_damper", "v_rel", "v_abs"}


def test_columns_in_any_order_and_unknown_columns_kept(good_run, tmp_path):
    stem = copy_run(good_run, tmp_path)
    lines = (tmp_path / "r1.csv").read_text().splitlines()
    header = lines[0].split(",")
    order = list(reversed(range(len(header))))
    rows = [",".join(ln.split(",")[j] for j in order) + ",7" for ln in lines[1:]]
    (tmp_path / "r1.csv").write_text(",".join(header[j] for j in order) + ",extra_sensor\n" + "\n".join(rows))
    run = read_run(stem)
    assert np.all(run.extra["extra_sensor"] == 7)
    np.testing.assert_allclose(run.a_seat, read_run(good_run).a_seat)


def test_spreadsheet_exports_are_read(good_run, tmp_path):
    """Windows line ends, a UTF-8 byte-order mark (CSV and JSON) and quoted column names."""
    stem = copy_run(good_run, tmp_path)
    lines = (tmp_path / "r1.csv").read_text().splitlines()
    header = ",".join(f'"{n}"' for n in lines[0].split(","))
    (tmp_path / "r1.csv").write_bytes(("\ufeff" + "\r\n".join([header] + lines[1:]) + "\r\n").encode())
    (tmp_path / "r1.json").write_bytes(b"\xef\xbb\xbf" + (tmp_path / "r1.json").read_bytes())
    run = read_run(stem)
    np.testing.assert_array_equal(run.a_seat, read_run(good_run).a_seat)
    assert run.load_kg == 55.0


def _mutate_csv(path, fn):
    lines = path.read_text().splitlines()
    path.write_text("\n".join(fn(lines)) + "\n")


def _set_cell(lines, row, col, value):
    header = lines[0].split(",")
    cells = lines[row].split(",")
    cells[header.index(col)] = value
    lines[row] = ",".join(cells)
    return lines


BAD_CSV = {
    "missing column": (lambda L: [",".join(c for c in L[0].split(",") if c != "x_rel")] +
                       [",".join(v for j, v in enumerate(r.split(",")) if L[0].split(",")[j] != "x_rel")
                        for r in L[1:]], "x_rel"),
    "non-numeric": (lambda L: _set_cell(L, 50, "a_seat", "abc"), "line 51"),
    "nan": (lambda L: _set_cell(L, 60, "u", "nan"), "not finite"),
    "inf": (lambda L: _set_cell(L, 61, "a_base", "inf"), "not finite"),
    "non-increasing t": (lambda L: _set_cell(L, 100, "t", "0.1"), "does not increase"),
    "non-uniform t": (lambda L: _set_cell(L, 100, "t", str(98 / 500 + 0.0011)), "non-uniform"),
    "too short": (lambda L: L[:2000], "at least 10 s"),
    "x_rel in mm": (lambda L: [L[0]] + [",".join(str(float(v) * 1000) if L[0].split(",")[j] == "x_rel" else v
                                        for j, v in enumerate(r.split(","))) for r in L[1:]], "SI"),
    "ragged row": (lambda L: L[:10] + [L[10] + ",3"] + L[11:], "line 11"),
    "t in ms": (lambda L: [L[0]] + [",".join(str(float(v) * 1000) if j == 0 else v
                                    for j, v in enumerate(r.split(","))) for r in L[1:]], "sample rate"),
}


@pytest.mark.parametrize("case", sorted(BAD_CSV))
def test_bad_csv_is_refused_with_one_line_and_nothing_written(good_run, tmp_path, case, capsys):
    fn, needle = BAD_CSV[case]
    stem = copy_run(good_run, tmp_path)
    _mutate_csv(tmp_path / "r1.csv", fn)
    with pytest.raises(RunFormatError, match=needle):
        read_run(stem)
    out = tmp_path / "out"
    res = run_main(capsys, "replay", f"{stem}.csv", "--out", str(out))
    assert res.returncode == 2
    err = res.stderr.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("seat-env: error:") and "r1" in err[0], res.stderr
    assert "Traceback" not in res.stderr
    assert not out.exists() or not any(out.iterdir())


BAD_JSON = {
    "unknown controller": ({"load_kg": 55, "controller": {"type": "fuzzy"}}, "unknown controller type"),
    "no load": ({"controller": {"type": "constant", "u": 0}}, "load_kg"),
    "no controller": ({"load_kg": 55}, "controller"),
    "constant without u": ({"load_kg": 55, "controller": {"type": "constant"}}, "'u'"),
    "negative load": ({"load_kg": -3, "controller": {"type": "constant", "u": 0}}, "load_kg"),
    "NaN anywhere": ({"load_kg": 55, "controller": {"type": "constant", "u": 0}, "excitation": {"rms_ms2": float("nan")}},
                     "NaN is not a JSON number"),
    "load beyond any float": ({"load_kg": 10 ** 400, "controller": {"type": "constant", "u": 0}}, "load_kg"),
    "excitation rms not a number": ({"load_kg": 55, "controller": {"type": "constant", "u": 0},
                                     "excitation": {"rms_ms2": "x"}}, "excitation field 'rms_ms2'"),
    "negative sky-hook gain": ({"load_kg": 55, "controller": {"type": "skyhook", "g_sky": -10}}, "'g_sky' must be >= 0"),
    "notes not text": ({"load_kg": 55, "controller": {"type": "constant", "u": 0}, "notes": 5}, "'notes' must be a string"),
}


@pytest.mark.parametrize("case", sorted(BAD_JSON))
def test_bad_sidecar_is_refused(good_run, tmp_path, case):
    meta, needle = BAD_JSON[case]
    stem = copy_run(good_run, tmp_path)
    (tmp_path / "r1.json").write_text(json.dumps(meta))
    with pytest.raises(RunFormatError, match=needle):
        read_run(stem)


def test_a_key_given_twice_in_the_sidecar_is_refused(good_run, tmp_path):
    stem = copy_run(good_run, tmp_path)
    (tmp_path / "r1.json").write_text('{"load_kg": 55, "load_kg": 60, "controller": {"type": "constant", "u": 0}}')
    with pytest.raises(RunFormatError, match="key 'load_kg' appears twice"):
        read_run(stem)


def test_invalid_json_names_the_line(good_run, tmp_path):
    stem = copy_run(good_run, tmp_path)
    (tmp_path / "r1.json").write_text('{\n "load_kg": 55,\n oops\n}')
    with pytest.raises(RunFormatError, match="line 3"):
        read_run(stem)


@pytest.mark.parametrize("missing", [".csv", ".json"])
def test_missing_half(good_run, tmp_path, missing, capsys):
    stem = copy_run(good_run, tmp_path)
    (tmp_path / f"r1{missing}").unlink()
    with pytest.raises(RunFormatError, match="missing (CSV|JSON) half"):
        read_run(stem)
    res = run_main(capsys, "replay", f"{stem}.csv", "--out", str(tmp_path / "o"))
    assert res.returncode == 2 and len(res.stderr.strip().splitlines()) == 1


def test_short_run_is_read_with_a_warning(paper, tmp_path):
    run = simulate(paper, 55.0, white_noise(1.0, 12.0, 500.0, seed=1), Controller("constant", u=1.0), name="s")
    write_run(run, tmp_path)
    with pytest.warns(RunWarning, match="only 12"):
        read_run(tmp_path / "s")


def test_noisy_run_is_read_with_a_warning(good_run, tmp_path):
    run = read_run(good_run)
    run.a_seat = run.a_seat + np.random.default_rng(0).normal(0, 2.0, run.a_seat.size)
    write_run(run, tmp_path)
    with pytest.warns(RunWarning, match="noisy"):
        read_run(tmp_path / "r1")


def test_writer_refuses_non_finite_and_writes_nothing(good_run, tmp_path):
    run = read_run(good_run)
    run.x_rel = run.x_rel.copy()
    run.x_rel[10] = np.nan
    with pytest.raises(RunFormatError):
        write_run(run, tmp_path / "w")
    assert not (tmp_path / "w").exists()


def test_clean_run_reads_without_warnings(good_run):
    with warnings.catch_warnings():
        warnings.simplefilter("error", RunWarning)
        read_run(good_run)

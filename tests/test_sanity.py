"""Physical sanity of measured runs (README "Measured runs"), the reader's messages,
and its memory: each case of issue 11 as a user meets it."""

import json
import shutil
import tracemalloc
import warnings

import numpy as np
import pytest

from seat_env.errors import InputError, RunFormatError
from seat_env.excitation import white_noise
from seat_env.runs import READ_MEMORY_FACTOR, RunWarning, check_disjoint, read_run, read_runs, write_run
from seat_env.simulate import Controller, simulate

from conftest import run_cli

pytestmark = pytest.mark.filterwarnings("ignore:.*spectra will be coarse:seat_env.runs.RunWarning")


def bytes_read() -> int | None:
    """Bytes this process has read through system calls so far (Linux; None elsewhere)."""
    try:
        with open("/proc/self/io") as fh:
            return int(next(x for x in fh if x.startswith("rchar:")).split()[1])
    except (OSError, StopIteration):
        return None


@pytest.fixture(scope="module")
def runs_dir(tmp_path_factory, paper):
    d = tmp_path_factory.mktemp("sane")
    for seed, ctrl in ((1, Controller("skyhook")), (2, Controller("constant", u=2.0))):
        write_run(simulate(paper, 55.0, white_noise(1.3, 12.0, 200.0, seed=seed), ctrl, name=f"r{seed}"), d)
    return d


def edited(runs_dir, tmp_path, fn=None, meta=None, name="r1"):
    """A copy of run ``name`` with its columns changed by ``fn(cols)`` or its sidecar by ``meta``."""
    run = read_run(runs_dir / name)
    if fn is not None:
        fn(run)
    if meta is not None:
        run.meta = meta(dict(run.meta))
    names = ["t", "a_base", "a_seat", "x_rel", "u"]
    data = np.column_stack([run.column(c) for c in names])
    np.savetxt(tmp_path / f"{name}.csv", data, delimiter=",", header=",".join(names), comments="", fmt="%.10g")
    (tmp_path / f"{name}.json").write_text(json.dumps(run.meta))
    return tmp_path / name


@pytest.mark.parametrize("col", ["a_base", "a_seat", "x_rel"])
def test_dead_channel_is_refused(runs_dir, tmp_path, col):
    stem = edited(runs_dir, tmp_path, lambda r: setattr(r, col, np.zeros_like(r.t)))
    with pytest.raises(RunFormatError, match=f"column '{col}' is constant.*dead sensor"):
        read_run(stem)


def test_replay_of_a_dead_base_is_one_line_and_writes_nothing(runs_dir, tmp_path):
    stem = edited(runs_dir, tmp_path, lambda r: setattr(r, "a_base", np.zeros_like(r.t)))
    res = run_cli("replay", f"{stem}.csv", "--out", str(tmp_path / "o"))
    err = res.stderr.strip().splitlines()
    assert res.returncode == 2 and len(err) == 1 and "'a_base' is constant" in err[0], res.stderr
    assert not (tmp_path / "o").exists()


def _swap(r):
    r.a_seat, r.a_base = r.a_base.copy(), r.a_seat.copy()


def _in_g(r):
    r.a_seat, r.a_base = r.a_seat / 9.81, r.a_base / 9.81


@pytest.mark.parametrize("fn,needle", [(_swap, "swapped"), (_in_g, "in g"),
                                       (lambda r: setattr(r, "x_rel", -r.x_rel), "opposite sign")])
def test_kinematic_identity_catches_mixed_up_sensors(runs_dir, tmp_path, fn, needle):
    stem = edited(runs_dir, tmp_path, fn)
    with pytest.raises(RunFormatError, match=f"kinematic identity.*{needle}"):
        read_run(stem)


@pytest.mark.parametrize("fn", [lambda r: setattr(r, "a_seat", 0.9 * r.a_seat),
                                lambda r: setattr(r, "x_rel", np.concatenate([np.zeros(2), r.x_rel[:-2]]))])
def test_a_measurement_chain_fault_is_a_warning(runs_dir, tmp_path, fn):
    """A sensitivity error or a skew breaks the identity beyond the record's noise: a warning
    that names the measurement chain (the diagnosis fits it), not a refusal."""
    stem = edited(runs_dir, tmp_path, fn)
    with pytest.warns(RunWarning, match="kinematic identity .* beyond their noise.*measurement chain"):
        read_run(stem)


def test_gravity_offset_is_a_warning(runs_dir, tmp_path):
    stem = edited(runs_dir, tmp_path, lambda r: (setattr(r, "a_seat", r.a_seat + 9.81),
                                                 setattr(r, "a_base", r.a_base + 9.81)))
    with pytest.warns(RunWarning, match="about 1 g"):
        read_run(stem)


def test_weak_excitation_is_a_warning(runs_dir, tmp_path):
    stem = edited(runs_dir, tmp_path, lambda r: (setattr(r, "a_base", r.a_base * 0.01),
                                                 setattr(r, "a_seat", r.a_seat * 0.01),
                                                 setattr(r, "x_rel", r.x_rel * 0.01)))
    with pytest.warns(RunWarning, match="barely excited"):
        read_run(stem)


def test_u_outside_the_driver_range(runs_dir, tmp_path):
    stem = edited(runs_dir, tmp_path, lambda r: r.u.__setitem__(slice(100, 110), 12.0))
    with pytest.raises(RunFormatError, match=r"line 102: column 'u': 12 V is outside 0-10 V, the sidecar"):
        read_run(stem)
    stem = edited(runs_dir, tmp_path, lambda r: r.u.__setitem__(slice(100, 110), 12.0),
                  meta=lambda m: {**m, "controller": {"type": "other", "name": "x"}})
    with pytest.warns(RunWarning, match="outside 0-10 V, the driver's default range"):
        read_run(stem)


def test_sane_runs_read_without_sanity_warnings(runs_dir):
    with warnings.catch_warnings():
        warnings.filterwarnings("error", category=RunWarning)
        warnings.filterwarnings("ignore", message=".*spectra will be coarse", category=RunWarning)
        assert len(read_runs(runs_dir)) == 2


def test_the_same_run_twice_in_a_folder_is_refused(runs_dir, tmp_path):
    for ext in (".csv", ".json"):
        shutil.copy(runs_dir / f"r1{ext}", tmp_path / f"r1{ext}")
        shutil.copy(runs_dir / f"r1{ext}", tmp_path / f"copy{ext}")
    with pytest.raises(RunFormatError, match="r1.csv: holds the same samples as .*copy.csv"):
        read_runs(tmp_path)


def test_holdout_copies_of_fit_runs_are_refused(runs_dir, tmp_path):
    fit = read_runs(runs_dir)
    held = tmp_path / "held"
    held.mkdir()
    for ext in (".csv", ".json"):
        shutil.copy(runs_dir / f"r2{ext}", held / f"renamed{ext}")
    with pytest.raises(RunFormatError, match="renamed.csv: this hold-out run holds the same samples as the fit "
                                             "run .*r2.csv"):
        check_disjoint(fit, read_runs(held), "hold-out")
    check_disjoint(fit[:1], fit[1:], "hold-out")


def _write_text_run(tmp_path, runs_dir, transform):
    lines = (runs_dir / "r1.csv").read_text().splitlines()
    (tmp_path / "r1.csv").write_text("\n".join(transform(lines)) + "\n")
    shutil.copy(runs_dir / "r1.json", tmp_path / "r1.json")
    return tmp_path / "r1"


def test_a_decimal_comma_is_named(runs_dir, tmp_path):
    def fn(lines):
        cells = lines[10].split(",")
        cells[2] = cells[2].replace(".", ",", 1) if "." in cells[2] else "0,5"
        return lines[:10] + [",".join(cells)] + lines[11:]
    with pytest.raises(RunFormatError, match=r"line 11: \d+ values for \d+ columns \(a decimal comma\?\)"):
        read_run(_write_text_run(tmp_path, runs_dir, fn))


def test_nul_bytes_past_the_first_block_are_named(runs_dir, tmp_path):
    stem = _write_text_run(tmp_path, runs_dir, lambda lines: lines + ["\x00\x00\x00"])
    with pytest.raises(RunFormatError, match=r"line \d+: not a text file \(it holds NUL bytes\)"):
        read_run(stem)


def test_line_numbers_count_blank_and_comment_lines(runs_dir, tmp_path):
    def fn(lines):
        cells = lines[50].split(",")
        cells[2] = "abc"
        return [lines[0], "# stand export v2", ""] + lines[1:50] + ["", ",".join(cells)] + lines[51:]
    with pytest.raises(RunFormatError, match=r"line 54: column 'a_seat': value 'abc' is not a number"):
        read_run(_write_text_run(tmp_path, runs_dir, fn))

    def back(lines):
        cells = lines[100].split(",")
        cells[0] = "0.1"
        return [lines[0], "# comment", ""] + lines[1:100] + [",".join(cells)] + lines[101:]
    with pytest.raises(RunFormatError, match=r"line 103: column .t.: time does not increase \(0.49 s then 0.1 s\)") as exc:
        read_run(_write_text_run(tmp_path, runs_dir, back))
    assert "np.float64" not in str(exc.value)


def test_semicolons_and_decimal_commas_are_named(runs_dir, tmp_path):
    stem = _write_text_run(tmp_path, runs_dir, lambda L: [ln.replace(",", ";").replace(".", ",") for ln in L])
    with pytest.raises(RunFormatError, match="separated by ';'.*decimal point"):
        read_run(stem)


def test_exactly_ten_seconds_at_200_hz_is_read(paper, tmp_path):
    run = simulate(paper, 55.0, white_noise(1.0, 10.0, 200.0, seed=4), Controller("constant", u=1.0), name="ten")
    assert run.t.size == 2000
    write_run(run, tmp_path)
    assert read_run(tmp_path / "ten").duration_s == pytest.approx(10.0)
    short = simulate(paper, 55.0, white_noise(1.0, 9.99, 200.0, seed=4), Controller("constant", u=1.0), name="s")
    short.meta = dict(short.meta)
    with pytest.raises(RunFormatError, match="only 9.99 s of data"):
        write_run(short, tmp_path)


def test_a_binary_file_is_refused_at_once(tmp_path, runs_dir):
    with open(tmp_path / "r1.csv", "wb") as fh:
        fh.truncate(200 << 20)  # 200 MB of NULs (sparse)
    shutil.copy(runs_dir / "r1.json", tmp_path / "r1.json")
    before = bytes_read()
    tracemalloc.start()
    with pytest.raises(RunFormatError, match="not a text file"):
        read_run(tmp_path / "r1")
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert peak < 5 << 20
    if before is not None:  # at once: the reader looked at the head of the file only
        assert bytes_read() - before < 5 << 20


def test_reading_stays_within_the_stated_multiple_of_the_file_size(paper, tmp_path):
    run = simulate(paper, 55.0, white_noise(1.0, 120.0, 1000.0, seed=5), Controller("skyhook"), name="big")
    write_run(run, tmp_path)
    size = (tmp_path / "big.csv").stat().st_size
    tracemalloc.start()
    read_run(tmp_path / "big")
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert peak < READ_MEMORY_FACTOR * size, (peak, size)


def test_memory_budget_refuses_in_one_line_naming_the_option(runs_dir, monkeypatch, capsys):
    from seat_env.cli import main

    monkeypatch.setenv("SEAT_ENV_MEMORY_BUDGET", "100k")
    with pytest.raises(InputError, match="more than the budget of 102 kB .*SEAT_ENV_MEMORY_BUDGET=100k.*split"):
        read_run(runs_dir / "r1")
    monkeypatch.delenv("SEAT_ENV_MEMORY_BUDGET")
    code = main(["simulate", "--load", "55", "--controller", "skyhook", "--rms", "1", "--duration", "1e5",
                 "--seed", "1", "--out", str(runs_dir / "none")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "--duration" in err[0] and "budget" in err[0]
    assert not (runs_dir / "none").exists()
    assert main(["benchmark", "paper", "--duration", "1e6"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--seeds" in err[0] and "budget" in err[0]


@pytest.mark.parametrize("argv, words", [
    (["benchmark", "controllers", "--duration", "1e6"], "--duration"),
    (["benchmark", "robustness", "--policy", "seat_env/agents/pretrained/best.zip", "--duration", "1e6"], "--duration"),
    (["train", "--algo", "ppo", "--n-envs", "100000000", "--no-progress"], "--n-envs"),
])
def test_commands_estimate_their_memory_before_allocating(argv, words, tmp_path, capsys, monkeypatch):
    """Each refuses in one line, at once (no excitation drawn, no simulation run, no
    training env built), naming the option that would help."""
    from seat_env.agents.training import sb3_trainer
    from seat_env.benchmark import front
    from seat_env.cli import main

    work = []
    for owner, name in ((front, "benchmark_excitations"), (front, "tally_criteria"),
                        (sb3_trainer, "make_vec_env")):
        monkeypatch.setattr(owner, name, lambda *a, _name=name, **k: work.append(_name))
    tracemalloc.start()
    assert main(argv + (["--logdir", str(tmp_path / "run")] if argv[0] == "train" else [])) == 2
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and words in err[0] and "budget" in err[0], err
    assert peak < 200 << 20 and work == []
    assert not (tmp_path / "run").exists()


def test_fit_damper_and_diagnose_refuse_past_the_budget(runs_dir, tmp_path, monkeypatch, capsys):
    import gzip

    from seat_env.cli import main

    rows = "t,x,v,u,F\n" + "0.001,0.001,0.01,1.0,10.0\n" * 20000
    (tmp_path / "d.csv").write_text(rows)
    (tmp_path / "d.csv.gz").write_bytes(gzip.compress(rows.encode()))
    monkeypatch.setenv("SEAT_ENV_MEMORY_BUDGET", "2M")
    for name in ("d.csv", "d.csv.gz"):
        code = main(["fit-damper", str(tmp_path / name), "--x", "x", "--v", "v", "--u", "u", "--force", "F",
                     "--json", str(tmp_path / "fit.json")])
        err = capsys.readouterr().err.strip().splitlines()
        assert code == 2 and len(err) == 1 and "budget" in err[0] and name in err[0], err
    assert not (tmp_path / "fit.json").exists()
    monkeypatch.setenv("SEAT_ENV_MEMORY_BUDGET", "5M")
    code = main(["diagnose", str(runs_dir), "--json", str(tmp_path / "d.json")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and "budget" in err[-1] and "--workers" in err[-1], err
    assert not (tmp_path / "d.json").exists()

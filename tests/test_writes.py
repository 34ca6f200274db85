"""Output files: atomic replacement with the umask's mode, symlinks followed, devices
and FIFOs written directly, runs never clobbered or mixed, names kept inside --out."""

import json
import multiprocessing as mp
import os
import stat
import threading
import types

import numpy as np
import pytest

from seat_env.atomic import atomic_write, write_json
from seat_env.errors import InputError, RunFormatError
from seat_env.runs import MeasuredRun, read_run, write_run

pytestmark = pytest.mark.filterwarnings("ignore::seat_env.runs.RunWarning")


def small_run(name="r", tag=0.0, seconds=10.0, fs=200.0):
    """A 10 s run obeying the kinematic identity (a_seat - a_base = x_rel'')."""
    t = np.arange(int(seconds * fs)) / fs
    w = 2 * np.pi * 3.0
    x = 0.004 * np.sin(w * t)
    a_base = 1.0 * np.sin(2 * np.pi * 2.0 * t)
    a_seat = a_base - w * w * x
    return MeasuredRun(name=name, t=t, a_base=a_base, a_seat=a_seat, x_rel=x, u=np.full(t.size, 1.0),
                       meta={"load_kg": 55.0, "controller": {"type": "constant", "u": 1.0}, "notes": f"w{tag:g}"},
                       extra={"tag": np.full(t.size, tag)})


def test_new_file_gets_the_umask_mode(tmp_path):
    old = os.umask(0o027)
    try:
        write_json(tmp_path / "a.json", {"x": 1})
        write_run(small_run(), tmp_path / "runs")
    finally:
        os.umask(old)
    assert stat.S_IMODE(os.stat(tmp_path / "a.json").st_mode) == 0o640
    assert stat.S_IMODE(os.stat(tmp_path / "runs" / "r.csv").st_mode) == 0o640
    assert stat.S_IMODE(os.stat(tmp_path / "runs" / "r.json").st_mode) == 0o640
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []


def test_symlink_is_followed_and_its_target_replaced(tmp_path):
    target = tmp_path / "real.json"
    target.write_text("old")
    link = tmp_path / "link.json"
    link.symlink_to(target)
    write_json(link, {"new": True})
    assert link.is_symlink() and json.loads(target.read_text()) == {"new": True}


def test_device_and_fifo_are_written_directly(tmp_path):
    write_json("/dev/null", {"x": 1})
    assert stat.S_ISCHR(os.stat("/dev/null").st_mode)
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    got = []
    reader = threading.Thread(target=lambda: got.append(open(fifo).read()))
    reader.start()
    atomic_write(fifo, lambda fh: fh.write("through the pipe"))
    reader.join(10)
    assert got == ["through the pipe"] and stat.S_ISFIFO(os.stat(fifo).st_mode)


def test_json_to_dev_stdout_prints_it(tmp_path, monkeypatch, capfd):
    """In this process: the descriptor capture stands for the terminal stdout is."""
    from seat_env.cli import main

    monkeypatch.chdir(tmp_path)
    code = main(["evaluate", "--agent", "constant", "--u", "0", "--load", "55", "--rms", "1", "--duration", "3",
                 "--seed", "1", "--json", "/dev/stdout"])
    out, err = capfd.readouterr()
    assert code == 0, err
    body = out[out.index("{"):]
    assert json.loads(body)["agent"] and out.index("rms 1.00") < out.index("{")  # the table first, then the JSON
    assert os.path.exists("/dev/stdout") and list(tmp_path.iterdir()) == []


def test_dev_stdout_redirected_to_a_file_keeps_what_was_printed(tmp_path):
    import subprocess
    import sys

    code = "from seat_env.atomic import write_json; print('table'); write_json('/dev/stdout', {'x': 1})"
    with open(tmp_path / "out.txt", "w") as fh:
        subprocess.run([sys.executable, "-c", code], stdout=fh, check=True)
    text = (tmp_path / "out.txt").read_text()
    assert text.startswith("table\n") and json.loads(text[len("table\n"):]) == {"x": 1}


def test_existing_run_is_refused_unless_overwrite(tmp_path):
    write_run(small_run(tag=1), tmp_path)
    with pytest.raises(RunFormatError, match="already exists.*--overwrite"):
        write_run(small_run(tag=2), tmp_path)
    assert read_run(tmp_path / "r").meta["notes"] == "w1"
    write_run(small_run(tag=2), tmp_path, overwrite=True)
    assert read_run(tmp_path / "r").meta["notes"] == "w2"


def _visible(folder):
    return sorted(p.name for p in folder.iterdir() if not p.name.startswith("."))


@pytest.mark.parametrize("dies_at", ["csv-write", "json-write", "csv-rename", "json-rename"])
def test_a_crash_while_replacing_a_run_never_leaves_a_mismatched_pair(tmp_path, monkeypatch, dies_at):
    """Overwriting a run, the process dies (KeyboardInterrupt stands for SIGKILL or a power
    cut) while a half is written or between the renames: what is left is the old run
    whole, or an incomplete run that is refused, never a new CSV beside an old JSON."""
    import seat_env.runs as runs_mod

    write_run(small_run(tag=1), tmp_path)
    real_replace, real_write_csv = os.replace, runs_mod._write_csv

    def replace(src, dst):
        if str(dst).endswith(".csv" if dies_at == "csv-rename" else ".json") and dies_at.endswith("rename"):
            raise KeyboardInterrupt
        real_replace(src, dst)

    def write_csv(fh, names, data):
        if dies_at == "csv-write":  # half the samples written, then the end
            real_write_csv(fh, names, data[:5])
            raise KeyboardInterrupt
        real_write_csv(fh, names, data)

    def dumps(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(runs_mod.os, "replace", replace)
    monkeypatch.setattr(runs_mod, "_write_csv", write_csv)
    if dies_at == "json-write":
        monkeypatch.setattr(runs_mod, "json", types.SimpleNamespace(dumps=dumps))
    with pytest.raises(KeyboardInterrupt):
        write_run(small_run(tag=2), tmp_path, overwrite=True)
    monkeypatch.undo()
    if dies_at.endswith("write"):  # nothing was renamed: the old run, whole
        run = read_run(tmp_path / "r")
        assert run.meta["notes"] == "w1" and float(run.extra["tag"][0]) == 1.0
        assert _visible(tmp_path) == ["r.csv", "r.json"]
    else:
        with pytest.raises(RunFormatError, match="r.json"):
            read_run(tmp_path / "r")
        assert _visible(tmp_path) == ["r.csv"]
        tag = float(np.loadtxt(tmp_path / "r.csv", delimiter=",", skiprows=1)[0, -1])
        assert tag == (1.0 if dies_at == "csv-rename" else 2.0)
    assert [p.name for p in tmp_path.iterdir() if p.name.endswith(".tmp")] == []  # no temporary file left
    write_run(small_run(tag=3), tmp_path, overwrite=True)  # and the next write completes the run
    assert read_run(tmp_path / "r").meta["notes"] == "w3"


def test_cli_refuses_to_overwrite_a_run(tmp_path, capsys):
    from seat_env.cli import main

    args = ["simulate", "--load", "55", "--controller", "skyhook", "--rms", "1", "--duration", "10", "--seed", "1",
            "--fs", "200", "--out", str(tmp_path), "--name", "r"]
    assert main(args) == 0
    before = (tmp_path / "r.csv").read_bytes()
    capsys.readouterr()
    assert main(args + ["--seed", "2"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "already exists" in err[0] and "--overwrite" in err[0]
    assert (tmp_path / "r.csv").read_bytes() == before
    assert main(args + ["--seed", "3", "--overwrite"]) == 0
    assert (tmp_path / "r.csv").read_bytes() != before


@pytest.mark.parametrize("name", ["../x", "a/b", "..", ".", "", ".hidden", "x\ny", "a\\b"])
def test_names_cannot_leave_the_folder(tmp_path, name):
    out = tmp_path / "out"
    with pytest.raises(RunFormatError, match="plain file name"):
        write_run(small_run(), out, name=name)
    assert list(tmp_path.iterdir()) == []


def _writer(folder, tag, n):
    for _ in range(n):
        write_run(small_run(tag=tag), folder, overwrite=True)


def test_two_writers_never_mix_halves(tmp_path):
    write_run(small_run(tag=0), tmp_path)
    ctx = mp.get_context("fork")  # the writers only write text: no OpenMP in the child
    procs = [ctx.Process(target=_writer, args=(tmp_path, tag, 25)) for tag in (1, 2)]
    for p in procs:
        p.start()
    seen = set()
    while any(p.is_alive() for p in procs):
        run = read_run(tmp_path / "r")
        tag = float(run.extra["tag"][0])
        assert run.meta["notes"] == f"w{tag:g}", "a CSV beside another writer's JSON"
        seen.add(tag)
    for p in procs:
        p.join()
        assert p.exitcode == 0
    run = read_run(tmp_path / "r")
    assert run.meta["notes"] == f"w{float(run.extra['tag'][0]):g}"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.csv", "r.json"]


def test_an_output_never_replaces_or_adds_to_an_input(tmp_path):
    from seat_env.atomic import check_apart

    runs = tmp_path / "runs"
    runs.mkdir()
    (runs / "r1.csv").write_text("t\n")
    table = tmp_path / "t.csv"
    table.write_text("x\n")
    with pytest.raises(InputError, match=r"--json would write into the input folder"):
        check_apart({"--json": runs / "d.json"}, [runs])
    with pytest.raises(InputError, match=r"--json would replace the input"):
        check_apart({"--json": table}, [table])
    with pytest.raises(InputError, match=r"--export-plant and --json name the same file"):
        check_apart({"--json": tmp_path / "a", "--export-plant": tmp_path / "a"}, [runs])
    check_apart({"--json": tmp_path / "d.json", "--report": tmp_path / "rep", "--out": "/dev/stdout"}, [runs, None])


def test_diagnose_refuses_its_json_inside_the_runs_folder(tmp_path, capsys):
    from seat_env.cli import main

    runs = tmp_path / "runs"
    runs.mkdir()
    (runs / "r1.csv").write_text("t\n")
    (runs / "r1.json").write_text("{}")
    assert main(["diagnose", str(runs), "--json", str(runs / "r1.json"), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "would write into the input folder" in err[0]
    assert (runs / "r1.json").read_text() == "{}"

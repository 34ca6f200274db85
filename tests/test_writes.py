"""Output files: atomic replacement with the umask's mode, symlinks followed, devices
and FIFOs written directly, runs never clobbered or mixed, names kept inside --out."""

import json
import multiprocessing as mp
import os
import stat
import threading

import numpy as np
import pytest

from seat_env.atomic import atomic_write, write_json
from seat_env.errors import RunFormatError
from seat_env.runs import MeasuredRun, read_run, write_run

from conftest import run_cli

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


def test_json_to_dev_stdout_prints_it(tmp_path):
    res = run_cli("evaluate", "--agent", "constant", "--u", "0", "--load", "55", "--rms", "1", "--duration", "3",
                  "--seed", "1", "--json", "/dev/stdout", cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    body = res.stdout[res.stdout.index("{"):]
    assert json.loads(body)["agent"]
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


def test_a_crash_between_the_renames_never_leaves_a_mismatched_pair(tmp_path, monkeypatch):
    """Overwriting: the process dies after the CSV's rename, before the sidecar's."""
    import seat_env.runs as runs_mod

    write_run(small_run(tag=1), tmp_path)
    real = os.replace

    def dies_at_the_sidecar(src, dst):
        if str(dst).endswith(".json"):
            raise KeyboardInterrupt  # stands for SIGKILL or a power cut
        real(src, dst)

    monkeypatch.setattr(runs_mod.os, "replace", dies_at_the_sidecar)
    with pytest.raises(KeyboardInterrupt):
        write_run(small_run(tag=2), tmp_path, overwrite=True)
    monkeypatch.undo()
    with pytest.raises(RunFormatError, match="r.json"):
        read_run(tmp_path / "r")
    assert sorted(p.name for p in tmp_path.iterdir() if not p.name.startswith(".")) == ["r.csv"]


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

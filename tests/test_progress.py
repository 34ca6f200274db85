"""Progress output for people and for logs (seat_env.progress): a bar on a terminal,
a few plain lines elsewhere, nothing with --quiet. A diagnosis with its stderr in a
file writes no carriage return; the cheapest command with a bar, on a pseudo-terminal,
into a file and with --quiet."""

from __future__ import annotations

import io
import os
import re
import subprocess
import sys
import threading
from pathlib import Path

import pytest

from seat_env.progress import Progress


class Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_plain_lines_at_start_each_tenth_and_end():
    out = io.StringIO()
    with Progress(200, "fit", "sim", stream=out) as bar:
        for _ in range(200):
            bar.update(1)
    lines = out.getvalue().splitlines()
    assert "\r" not in out.getvalue()
    assert lines[0] == "fit: start, 200 sim" and re.fullmatch(r"fit: done, 200 sim in \d+:\d\d", lines[-1])
    assert [int(re.match(r"fit: (\d+)% \((\d+) of 200 sim, ", x).group(1)) for x in lines[1:-1]] == \
        list(range(10, 100, 10))


def test_a_jump_prints_one_line_and_the_note_rides_along():
    out = io.StringIO()
    bar = Progress(10, "benchmark", "point", stream=out)
    bar.note("55 kg")
    bar.update(7)
    bar.update(0)
    bar.close()
    bar.close()
    lines = out.getvalue().splitlines()
    assert len(lines) == 3 and lines[1].startswith("benchmark: 70% (7 of 10 point, ") and lines[1].endswith("; 55 kg")
    assert lines[2].startswith("benchmark: done, 7 point in ")


def test_quiet_and_lazy_print_nothing():
    out = io.StringIO()
    with Progress(5, "x", enabled=False, stream=out) as bar:
        bar.update(5)
    lazy = Progress(5, "x", stream=out, lazy=True)
    lazy.close()  # refused before any work: no line at all
    assert out.getvalue() == "" and bar.mode == "off" and bar.n == 5
    lazy = Progress(5, "y", stream=out, lazy=True)
    lazy.update(5)
    lazy.close()
    assert out.getvalue().splitlines()[0] == "y: start, 5 it"


def test_a_terminal_gets_a_bar():
    out = Terminal()
    with Progress(4, "fit", "sim", stream=out, mininterval=0) as bar:
        bar.update(2)
        bar.note("best 0.1")
        bar.update(2)
    assert bar.mode == "bar" and "\r" in out.getvalue() and "4/4" in out.getvalue() and "best 0.1" in out.getvalue()


def seat_env(*args: str) -> list[str]:
    return [str(Path(sys.executable).with_name("seat-env")), *args]


def on_terminal(argv: list[str]) -> tuple[subprocess.CompletedProcess, str]:
    """Run ``argv`` with stderr on a pseudo-terminal of 100 x 24; returns what it showed there."""
    import fcntl
    import pty
    import struct
    import termios

    master, slave = pty.openpty()
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 100, 0, 0))
    chunks: list[bytes] = []

    def read():
        while True:
            try:
                data = os.read(master, 4096)
            except OSError:  # the terminal's other end closed
                return
            if not data:
                return
            chunks.append(data)

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    try:
        res = subprocess.run(argv, stdout=subprocess.PIPE, stderr=slave, timeout=600)
    finally:
        os.close(slave)
        reader.join(timeout=30)
        os.close(master)
    return res, b"".join(chunks).decode(errors="replace")


def test_a_diagnosis_with_stderr_in_a_file_writes_plain_lines(tmp_path, monkeypatch):
    from seat_env.diagnosis.core import run_diagnosis
    from seat_env.diagnosis.fit import Budget

    table = tmp_path / "t.csv"
    table.write_text("load_kg,controller,rms_ms2,tfe,s_tx_mm\n55,skyhook,1.02,1.018,14.8\n55,skyhook,1.36,1.016,21.5\n")
    log = tmp_path / "stderr.log"
    with open(log, "w") as fh:
        monkeypatch.setattr(sys, "stderr", fh)
        run_diagnosis(table, progress=True, budget=Budget(init_per_param=2, init_min=3, n_starts=1, ls_per_param=1,
                                                          name="tiny"),
                      effects=["control_delay"], calibrations=[], workers=1)
        monkeypatch.undo()
    text = log.read_text()
    assert "\r" not in text and "\x1b" not in text
    assert_plain_progress(text.splitlines(), "fitting candidates")


def assert_plain_progress(lines: list[str], desc: str) -> None:
    assert lines and all(x.startswith(f"{desc}: ") for x in lines), lines
    starts = sum(" start, " in x for x in lines)
    assert starts == sum(" done, " in x for x in lines) >= 1 and len(lines) <= 11 * starts  # start, tenths, end


BENCH = ["benchmark", "controllers", "--seeds", "31001", "--duration", "3"]


def test_a_command_with_a_bar_on_a_terminal_in_a_file_and_quiet(tmp_path, monkeypatch, capsys):
    """The cheapest command with a bar: a bar on a terminal, plain lines in a file, nothing
    with --quiet; its output the same each time. The terminal and --quiet runs are the
    console script (a pseudo-terminal; a whole process's stderr), the file run is
    ``seat_env.cli.main`` in this process with its stderr a file."""
    from seat_env.cli import main

    res, shown = on_terminal(seat_env(*BENCH))
    assert res.returncode == 0, shown[-2000:]
    frames = re.findall(r"benchmark controllers: +\d+%\|[^\r]*\| \d/6 ", shown)
    assert re.search(r"\r(?!\n)", shown) and len(frames) >= 2 and " start, " not in shown, shown
    log = tmp_path / "stderr.log"
    capsys.readouterr()
    with open(log, "w") as fh:
        monkeypatch.setattr(sys, "stderr", fh)
        code = main(BENCH)
        monkeypatch.undo()
    lines = subprocess.CompletedProcess(BENCH, code, capsys.readouterr().out.encode())
    assert lines.returncode == 0 and b"\r" not in log.read_bytes()
    assert_plain_progress(log.read_text().splitlines(), "benchmark controllers")
    quiet = subprocess.run(seat_env(*BENCH, "--quiet"), capture_output=True, timeout=600)
    assert quiet.returncode == 0 and quiet.stderr == b""
    def table(out: bytes) -> bytes:     # the output without its run-time line
        return b"\n".join(ln for ln in out.splitlines() if not ln.startswith(b"run time: "))

    assert table(quiet.stdout) == table(lines.stdout) == table(res.stdout)


@pytest.mark.slow
def test_a_diagnosis_run_redirected_to_a_file_writes_no_carriage_returns(tmp_path):
    """Issue 22's check as a user makes it: `seat-env diagnose ... 2> log`."""
    table = tmp_path / "t.csv"
    table.write_text("load_kg,controller,rms_ms2,tfe,s_tx_mm\n55,skyhook,1.02,1.018,14.8\n55,skyhook,1.36,1.016,21.5\n")
    log = tmp_path / "stderr.log"
    with open(log, "wb") as fh:
        res = subprocess.run(seat_env("diagnose", str(table), "--effects", "control_delay", "--calibrations", "none",
                                      "--quick", "--max-components", "1"), stdout=subprocess.PIPE, stderr=fh,
                             timeout=900)
    assert res.returncode == 0, log.read_text()[-2000:]
    assert b"\r" not in log.read_bytes()
    assert_plain_progress(log.read_text().splitlines(), "fitting candidates")

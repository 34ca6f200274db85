"""Shared fixtures. Tests that need ../shared (the paper, the specs, real data) skip
with a reason where it is absent; nothing the package ships reads it."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
SHARED = Path(os.environ.get("SEAT_ENV_SHARED", ROOT.parent / "shared"))


def shared_path(*parts: str) -> Path:
    p = SHARED.joinpath(*parts)
    if not p.exists():
        pytest.skip(f"{p} absent: the shared data/spec folder is only on development and CI machines")
    return p


@pytest.fixture(scope="session")
def paper():
    from seat_env.params import load_params

    return load_params("paper")


def run_cli(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    """The installed console script, as a user runs it (a new process: keep it for what
    needs one, the console script itself, exit codes of a process, signals)."""
    exe = Path(sys.executable).with_name("seat-env")
    cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "seat_env.cli"]
    return subprocess.run(cmd + list(args), capture_output=True, text=True, cwd=cwd)


def sine_response(a_seat: np.ndarray, t: np.ndarray, f: float) -> complex:
    """Complex amplitude of the ``f`` Hz component (least squares on sin/cos)."""
    w = 2 * np.pi * f
    A = np.column_stack([np.cos(w * t), np.sin(w * t), np.ones_like(t)])
    c, *_ = np.linalg.lstsq(A, a_seat, rcond=None)
    return complex(c[0], -c[1])


def run_main(capsys, *args: str) -> subprocess.CompletedProcess:
    """``seat-env ARGS`` in this process (``seat_env.cli.main``): the same exit code,
    stdout and stderr as :func:`run_cli` without a new interpreter's start-up."""
    from seat_env.cli import main

    capsys.readouterr()
    try:
        code = main(list(args))
    except SystemExit as exc:  # argparse: --help, --version, usage errors
        code = exc.code if isinstance(exc.code, int) else 0 if exc.code is None else 2
    out, err = capsys.readouterr()
    return subprocess.CompletedProcess(["seat-env", *args], code, out, err)

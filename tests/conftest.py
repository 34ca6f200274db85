"""Shared fixtures. Tests that need ../shared (the paper, the specs, real data) skip
with a reason where it is absent; nothing the package ships reads it.

The suite is hermetic: what runs on the machine and the user's environment never
change a result. At import (before any test module imports numba, Ray or
matplotlib, which read their settings then) this file removes the variables that
steer those libraries, the thread pools, tqdm and seat-env itself
(:data:`SCRUBBED_PREFIXES`), points Ray's temp dir (where ``ray start`` leaves
``ray_current_cluster``), matplotlib's, Stable-Baselines3's (the ``SB3-*`` log folder a
``learn`` without TensorBoard makes) and the XDG config and cache folders at a
private temp dir, and gives Ray a token of the session's own (not the user's
``~/.ray/auth_token``); the session fixture :func:`hermetic_environment` removes the
folder at the end (or at exit). Subprocesses the tests start inherit all of this.
"""

from __future__ import annotations

import atexit
import hashlib
import os
import re
import secrets
import shutil
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
SHARED = Path(os.environ.get("SEAT_ENV_SHARED", ROOT.parent / "shared"))

#: Variables that change what numba, Ray/Tune, SB3's logger, the BLAS and OpenMP pools, tqdm, Python's
#: warnings and seat-env do; removed for the suite (SEAT_ENV_SHARED, where the shared data
#: lives, stays).
SCRUBBED_PREFIXES = ("RAY_", "TUNE_", "NUMBA_", "OMP_", "GOMP_", "KMP_", "MKL_", "OPENBLAS_", "TQDM_",
                     "SEAT_ENV_", "SB3_", "MPL", "XDG_", "PYTHONWARNINGS", "COLUMNS", "LINES")
KEPT = ("SEAT_ENV_SHARED",)


def _hermetic_environment() -> Path:
    """Scrub ``os.environ`` and point the caches at a new private folder (returned; short,
    because Ray's socket paths under it must stay below the Unix limit)."""
    for name in [k for k in os.environ if k.startswith(SCRUBBED_PREFIXES) and k not in KEPT]:
        del os.environ[name]
    root = Path(tempfile.mkdtemp(prefix="se-", dir="/tmp" if os.path.isdir("/tmp") else None))
    for name, sub in (("RAY_TMPDIR", "r"), ("MPLCONFIGDIR", "mpl"), ("SB3_LOGDIR", "sb3"), ("XDG_CACHE_HOME", "cache"),
                      ("XDG_CONFIG_HOME", "config"), ("XDG_DATA_HOME", "data")):
        (root / sub).mkdir()
        os.environ[name] = str(root / sub)
    # Ray's token otherwise comes from (and a local Ray writes) the user's ~/.ray/auth_token
    os.environ.update(MPLBACKEND="Agg", RAY_USAGE_STATS_ENABLED="0", RAY_AUTH_TOKEN=secrets.token_hex(32),
                      COLUMNS="100")
    atexit.register(shutil.rmtree, root, True)  # also in an xdist controller, which runs no fixture
    return root


HERMETIC_ROOT = _hermetic_environment()

#: What makes a source file part of the compiled kernels: a jitted function, or a layout
#: whose offsets the kernels read as constants.
KERNEL_SOURCE = re.compile(rb"\bnjit\b|\bLayout\(|\bintrinsic\b")


def kernel_sources_digest(package: Path) -> str:
    """SHA-256 over the package's kernel sources (:data:`KERNEL_SOURCE`), paths and bytes."""
    digest = hashlib.sha256()
    for path in sorted(package.rglob("*.py")):
        text = path.read_bytes()
        if KERNEL_SOURCE.search(text):
            digest.update(path.relative_to(package).as_posix().encode() + b"\0" + text + b"\0")
    return digest.hexdigest()


def drop_stale_kernel_caches(package: Path) -> bool:
    """numba checks a cached kernel against its own source file only, while the kernel holds
    the code of the jitted functions it calls and the layout offsets it read, from other files.
    When any kernel source changed since the last run (the digest in ``__pycache__``), remove
    every cached kernel of ``package``; returns whether it did."""
    stamp = package / "__pycache__" / "kernel-sources.sha256"
    digest = kernel_sources_digest(package)
    if stamp.is_file() and stamp.read_text() == digest:
        return False
    for cached in [*package.rglob("*.nbi"), *package.rglob("*.nbc")]:
        cached.unlink(missing_ok=True)
    stamp.parent.mkdir(exist_ok=True)
    stamp.write_text(digest)
    return True


if "PYTEST_XDIST_WORKER" not in os.environ:  # once per run, before any worker starts
    drop_stale_kernel_caches(ROOT / "seat_env")


@pytest.fixture(scope="session", autouse=True)
def hermetic_environment():
    """The private folder of this test process (see the module docstring); removed at the end."""
    assert "RAY_ADDRESS" not in os.environ and os.environ["RAY_TMPDIR"].startswith(str(HERMETIC_ROOT))
    yield HERMETIC_ROOT
    shutil.rmtree(HERMETIC_ROOT, ignore_errors=True)


def shared_path(*parts: str) -> Path:
    p = SHARED.joinpath(*parts)
    if not p.exists():
        pytest.skip(f"{p} absent: the shared data/spec folder is only on development and CI machines")
    return p


@pytest.fixture(scope="session")
def paper():
    from seat_env.presets import load_params

    return load_params("paper")


def run_cli(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    """The installed console script, as a user runs it (a new process: keep it for what
    needs one, the console script itself, exit codes of a process, signals)."""
    exe = Path(sys.executable).with_name("seat-env")
    cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "seat_env.cli"]
    return subprocess.run(cmd + list(args), capture_output=True, text=True, cwd=cwd)


def one_line_refusal(read, path: Path, needle: str) -> str:
    """``read(path)`` refuses the file with one :class:`~seat_env.errors.InputError` line that
    names it and says ``needle``; returns the line."""
    from seat_env.errors import InputError

    with pytest.raises(InputError) as exc:
        read(path)
    msg = str(exc.value)
    assert needle in msg and str(path) in msg and "\n" not in msg, msg
    return msg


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


# ----------------------------------------------------------------------------- compiling once
def _warm_env_step():
    """The env step, and with it the closed-loop control step that the rollouts share."""
    from seat_env.env import SeatSuspensionEnv

    env = SeatSuspensionEnv(episode_s=3.0)
    env.reset(seed=0)
    env.step(np.array([1.0], dtype=np.float32))


def _warm_laws():
    """Every control law's dispatch (:func:`seat_env.control.law_u`, the MPC's among them)."""
    from seat_env.control import LAW, law_start, law_u
    from seat_env.sensors import OBS

    L, obs, X = np.zeros(LAW.size), np.zeros(OBS.size), np.zeros(0)
    law_start(L, obs, X)
    law_u(L, obs, X)


def _warm_rollout():
    from seat_env.agents.skyhook import SkyHookAgent
    from seat_env.excitation import white_noise
    from seat_env.presets import load_params
    from seat_env.simulate import Setup, rollout_criteria

    p = load_params("paper")
    a = white_noise(1.4, 3.0, 1000.0, seed=1).a_base
    rollout_criteria(p, [70.0], [a], [SkyHookAgent.from_params(p).controller], Setup(fs=1000.0, control_hz=100.0))


def _warm_front():
    """The front's tallies of every family (also what a sweep's driver computes first)."""
    from seat_env.benchmark.front import run_front_benchmark

    run_front_benchmark(loads=[55.0], rms_values=[1.02], seeds=[32001], duration_s=2.2, progress=False)


def _warm_integrate():
    from seat_env.presets import load_params
    from seat_env.simulate.replay import replay_arrays

    replay_arrays(load_params("paper"), 70.0, np.zeros(10), np.zeros(10), 1000.0)


def _warm_adjoint():
    from seat_env.benchmark import adjoint
    from seat_env.presets import load_params

    n, spc = 21, 10
    M = adjoint.model_params(load_params("paper"), 90.0)
    u, a, Y, Z = np.zeros(2), np.zeros(n), np.zeros((n, 4)), np.zeros((n, adjoint.NSTAGE))
    adjoint.forward(u, a, spc, 1e-3, M, Y, np.zeros(n), Z)
    adjoint.backward(u, a, spc, 1e-3, M, Y, Z, np.zeros(n), np.zeros(n), np.zeros(2))


#: The kernels that tests on both workers (and the subprocesses they start) compile:
#: name -> (warm-up, the warm-ups whose kernels it calls, compiled before it), in the
#: order a worker takes them.
WARM_UPS = {
    "env_step": (_warm_env_step, ()),
    "laws": (_warm_laws, ()),
    "rollout": (_warm_rollout, ("env_step", "laws")),
    "front": (_warm_front, ("rollout",)),
    "integrate": (_warm_integrate, ()),
    "adjoint": (_warm_adjoint, ()),
}


def _take_warm_up(shared: Path, pending: dict) -> bool:
    """Run the first pending warm-up whose needs are compiled and that the other worker
    is not running (a lock each; a marker file once compiled); False if none is free."""
    import fcntl

    for name, (warm, needs) in pending.items():
        if not all((shared / f"compiled-{n}").exists() for n in needs):
            continue
        with open(shared / f"compile-{name}.lock", "w") as lock:
            try:
                fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                continue
            done = shared / f"compiled-{name}"
            if not done.exists():
                try:
                    warm()
                except Exception as exc:  # the tests of that kernel report it, each on its own
                    warnings.warn(f"compiled_once: {name} failed: {exc}", stacklevel=1)
                done.touch()
        del pending[name]
        return True
    return False


@pytest.fixture(scope="session", autouse=True)
def compiled_once(request, tmp_path_factory):
    """Under xdist, over a whole run: the workers share out the :data:`WARM_UPS`, each
    compiled by one of them, after those it needs, and load the others' kernels from
    numba's cache, so that no kernel is compiled twice. Until every warm-up is done a
    worker runs no test (one would compile what the other is compiling). Without xdist,
    or for a few tests, nothing is done here."""
    if not os.environ.get("PYTEST_XDIST_WORKER", "").startswith("gw") or len(request.session.items) < 100:
        return
    shared = tmp_path_factory.getbasetemp().parent  # the run's folder, shared by its workers
    pending = dict(WARM_UPS)
    while pending:
        if not _take_warm_up(shared, pending):
            time.sleep(0.1)  # the rest are under way on the other worker


#: Module fixtures that take seconds (an ONNX export, a diagnosis): (test module, fixture).
#: xdist builds a module fixture once in every worker that runs one of its tests, so the
#: tests that use one of these run in one worker (an xdist group each, unless a test has its own).
BUILT_ONCE = {("test_export", "exported"), ("test_diagnosis_export", "exported"),
              ("test_schemas", "diagnosis_outputs"), ("test_schemas", "benchmark_diagnosis_doc")}


def pytest_collection_modifyitems(config, items):
    for item in (i for i in items if i.get_closest_marker("xdist_group") is None):
        module = getattr(item.module, "__name__", "").rpartition(".")[2]
        for fixture in item.fixturenames:
            if (module, fixture) in BUILT_ONCE:
                item.add_marker(pytest.mark.xdist_group(f"{module}.{fixture}"))

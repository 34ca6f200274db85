"""Issue 11's tracebacks and wrong messages: each is now one line naming what is
wrong, exit 2 on bad input and 130 on Ctrl-C, for the console command and
``python -m``."""

import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from seat_env.env import SeatSuspensionEnv
from seat_env.errors import InputError, UnstablePlantError



def test_step_before_reset_says_so():
    with pytest.raises(RuntimeError, match="before the first reset"):
        SeatSuspensionEnv().step([1.0])


@pytest.mark.parametrize("options,needle", [({"load_kg": "heavy"}, "'load_kg' must be a number, got 'heavy'"),
                                            ({"rms_ms2": [1, 2]}, "'rms_ms2' must be a number"),
                                            ({"excitation_seed": -1}, "whole number >= 0"),
                                            ({"excitation_seed": 1.5}, "whole number >= 0")])
def test_reset_options_of_the_wrong_type(options, needle):
    with pytest.raises(InputError, match=needle):
        SeatSuspensionEnv().reset(seed=0, options=options)


def test_zero_base_with_normalize_wd_is_refused():
    env = SeatSuspensionEnv(normalize_wd=True)
    with pytest.raises(InputError, match="Wd-weighted RMS of a_base, which is zero"):
        env.reset(options={"a_base": np.zeros(3001)})


def test_non_finite_plant_is_named_in_one_short_line(paper):
    env = SeatSuspensionEnv(plant=paper.replace(k_stop=1e12, x_stop=0.0005), internal_hz=1000.0, rms_ms2=2.0)
    env.reset(seed=0)
    with pytest.raises(RuntimeError) as exc:
        for _ in range(3000):
            env.step([0.0])
    msg = str(exc.value)
    assert "became non-finite at t = " in msg and len(msg) < 200 and "\n" not in msg
    assert isinstance(exc.value, UnstablePlantError)          # the command line's one-line error


def test_evaluate_on_an_unstable_plant_is_one_line_and_writes_nothing(tmp_path, capsys):
    from seat_env.cli import main

    out = tmp_path / "e.json"
    assert main(["evaluate", "--agent", "skyhook", "--load", "55", "--rms", "1000", "--duration", "3", "--seed", "1",
                 "--json", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "became non-finite" in err[0] and not out.exists()


def test_env_effects_outside_the_catalogue(paper):
    with pytest.raises(InputError, match="body_f_hz = 100 Hz is outside its documented range"):
        SeatSuspensionEnv(effects={"human_body": {"body_f_hz": 100.0}})
    assert SeatSuspensionEnv(effects={"human_body": {"body_f_hz": 100.0}}, allow_out_of_range=True) \
        .params.body_f_hz == 100.0


@pytest.mark.parametrize("cmd", [["seat-env"], [sys.executable, "-m", "seat_env"]])
def test_bad_input_is_one_line_and_exit_2(tmp_path, cmd):
    exe = cmd if cmd[0] != "seat-env" else [os.path.join(os.path.dirname(sys.executable), "seat-env")]
    res = subprocess.run(exe + ["simulate", "--load", "55", "--controller", "skyhook", "--rms", "1", "--duration",
                                "10", "--seed", "-1", "--out", str(tmp_path / "o")], capture_output=True, text=True)
    err = res.stderr.strip().splitlines()
    assert res.returncode == 2 and len(err) == 1 and "--seed" in err[0] and "Traceback" not in res.stderr
    assert list(tmp_path.iterdir()) == []


def test_diagnose_bad_input_is_one_line(tmp_path):
    res = subprocess.run([sys.executable, "-m", "seat_env", "diagnose", str(tmp_path / "none")],
                         capture_output=True, text=True)
    assert res.returncode == 2 and len(res.stderr.strip().splitlines()) == 1, res.stderr


def wait_until_numba_loaded(proc: subprocess.Popen, limit_s: float = 300.0) -> None:
    """Return once ``proc`` has mapped llvmlite: numba loads only inside a command
    that simulates, so the command is running then (Linux; elsewhere a fixed wait)."""
    maps = f"/proc/{proc.pid}/maps"
    if not os.path.exists(maps):
        time.sleep(4.0)
        return
    t0 = time.monotonic()
    while time.monotonic() - t0 < limit_s:
        assert proc.poll() is None, "the command ended before the interrupt"
        with open(maps) as fh:
            if "llvmlite" in fh.read():
                return
        time.sleep(0.1)
    raise AssertionError(f"the command did not load numba in {limit_s:g} s")


def test_ctrl_c_is_exit_130_without_traceback(tmp_path):
    exe = os.path.join(os.path.dirname(sys.executable), "seat-env")
    # a terminal's process gets SIGINT at its default; a test runner's worker may ignore it, and an
    # ignored SIGINT is inherited (Python then never raises KeyboardInterrupt)
    proc = subprocess.Popen([exe, "benchmark", "paper", "--duration", "600"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True, cwd=tmp_path,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    wait_until_numba_loaded(proc)  # inside the command, however long a busy machine takes to get there
    os.killpg(proc.pid, signal.SIGINT)  # as a terminal's Ctrl-C: the whole process group
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130 and err.strip().splitlines() == ["seat-env: interrupted"], err


@pytest.mark.parametrize("argv", [["train", "--algo", "ppo", "--seed", "-1"],
                                  ["evaluate", "--agent", "skyhook", "--load", "55", "--rms", "1", "--duration", "3",
                                   "--seed", "-1"],
                                  ["benchmark", "paper", "--seeds", "-3"]])
def test_negative_seeds_are_refused_in_one_line(capsys, argv):
    from seat_env.cli import main

    with pytest.raises(SystemExit) as exc:
        main(argv)
    err = capsys.readouterr().err.strip().splitlines()
    assert exc.value.code == 2 and len(err) == 1 and "seed" in err[0]

"""``seat-env benchmark speed``: speed figures against references measured in the same run.

Machines are shared and noisy, so every ratio is taken round by round (ours,
then the reference, then ours...) and the median of the rounds is reported.
"""

from __future__ import annotations

import statistics
import subprocess
import sys
import time
from typing import Callable

import numpy as np


def _rate(fn: Callable[[], int], window_s: float) -> float:
    """Units per second of ``fn`` (which returns how many units it did) over ``window_s``."""
    done = 0
    t0 = time.perf_counter()
    while True:
        done += fn()
        el = time.perf_counter() - t0
        if el >= window_s:
            return done / el


def _env_stepper(env, action, chunk: int = 200) -> Callable[[], int]:
    env.reset(seed=0)

    def run() -> int:
        for _ in range(chunk):
            _, _, term, trunc, _ = env.step(action)
            if term or trunc:
                env.reset()
        return chunk

    return run


def env_step_rates(rounds: int, window_s: float) -> dict:
    import gymnasium as gym

    import seat_env  # noqa: F401  (registers the env)

    seat = gym.make("SeatSuspension-v0")
    pend = gym.make("Pendulum-v1")
    out = {}
    for label, wrap in (("raw", lambda e: e.unwrapped), ("make", lambda e: e)):
        s_run = _env_stepper(wrap(seat), np.array([2.0], dtype=np.float32))
        p_run = _env_stepper(wrap(pend), np.array([0.5], dtype=np.float32))
        s_run(), p_run()
        seat_r, pend_r = [], []
        for _ in range(rounds):
            seat_r.append(_rate(s_run, window_s))
            pend_r.append(_rate(p_run, window_s))
        ratios = [a / b for a, b in zip(seat_r, pend_r)]
        out[label] = {"seat_steps_per_s": statistics.median(seat_r),
                      "pendulum_steps_per_s": statistics.median(pend_r),
                      "ratio": statistics.median(ratios), "ratio_min": min(ratios), "ratio_max": max(ratios)}
    return out


def kernel_rate(window_s: float) -> float:
    """Bare-kernel RK4 plant steps per second (one plant, one core)."""
    from ..presets import load_params
    from ..plant import kernel as K

    P = K.pack(load_params("paper"), 55.0)
    S = K.new_state(P, 1e-3)
    n = 200_000

    def run() -> int:
        S[:] = 0.0
        S[K.STATE.v] = 0.05
        K.rk4_steps(S, P, 0.3, 2.0, 5e-4, n)
        return n

    run()
    return _rate(run, window_s)


def replay_time(repeats: int) -> dict:
    """Time to replay a 60 s run at 1 kHz (open loop, recorded u), after warm-up."""
    from ..excitation import white_noise
    from ..presets import load_params
    from ..simulate import Controller, replay, simulate

    params = load_params("paper")
    run = simulate(params, 55.0, white_noise(1.36, 60.0, 1000.0, seed=3), Controller("skyhook"))
    replay(params, run)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        replay(params, run)
        times.append(time.perf_counter() - t0)
    return {"median_ms": 1e3 * statistics.median(times), "best_ms": 1e3 * min(times)}


_FIRST_STEP = r"""
import sys, time
t0 = time.perf_counter()
import seat_env
torch_loaded = "torch" in sys.modules
import gymnasium as gym
env = gym.make("SeatSuspension-v0")
env.reset(seed=0)
env.step(env.action_space.sample())
print(time.perf_counter() - t0, int(torch_loaded), int("torch" in sys.modules))
"""


def first_step_time() -> dict:
    """Import plus first step in a fresh process (numba cache warm: run once before)."""
    subprocess.run([sys.executable, "-c", _FIRST_STEP], check=True, capture_output=True)
    t0 = time.perf_counter()
    res = subprocess.run([sys.executable, "-c", _FIRST_STEP], check=True, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    inner, torch_import, torch_after = res.stdout.split()
    return {"import_first_step_s": float(inner), "process_wall_s": wall,
            "torch_imported_by_seat_env": bool(int(torch_import)),
            "torch_imported_after_first_step": bool(int(torch_after))}


#: The vector env's size that the speed goal is set at, and the goal (plant steps
#: over the bare batched RK4 kernel's).
GOAL_N, GOAL_FRACTION = 256, 0.70


def _native_stepper(n: int) -> tuple[Callable[[], int], Callable[[], int], int]:
    """The native vector env of ``n`` sub-envs, warmed up: a window of its steps,
    a window of its step kernel alone (no Python) and its RK4 steps per env step."""
    from ..vector import SeatSuspensionVectorEnv

    venv = SeatSuspensionVectorEnv(n)
    venv.reset(seed=0)
    actions = np.full((n, 1), 2.0, dtype=np.float32)
    chunk = max(1, 2000 // n)

    def run() -> int:
        for _ in range(chunk):
            venv.step(actions)
        return chunk * n

    run()
    kernel_steps, rk4_per_step = venv.kernel_stepper()

    def env_kernel() -> int:
        return kernel_steps(chunk)

    env_kernel()
    return run, env_kernel, rk4_per_step


def _bare_batched(n: int) -> Callable[[], int]:
    """A window of the bare batched RK4 kernel on ``n`` plants, warmed up."""
    from ..presets import load_params
    from ..plant import kernel as K

    P = np.tile(K.pack(load_params("paper"), 55.0), (n, 1))
    S = K.new_state(P, 1e-3)
    m = max(1, 2_000_000 // n)

    def bare() -> int:
        S[:] = 0.0
        S[:, K.STATE.v] = 0.05
        K.rk4_steps_batch(S, P, 0.3, 2.0, 5e-4, m)
        return m * n

    bare()
    return bare


def _native_rates(n: int, window_s: float, rounds: int) -> dict:
    run, env_kernel, rk4_per_step = _native_stepper(n)
    bare = _bare_batched(n)
    env_r, bare_r, kern_r = [], [], []
    for _ in range(rounds):
        env_r.append(_rate(run, window_s))
        bare_r.append(_rate(bare, window_s))
        kern_r.append(_rate(env_kernel, window_s))
    # each round's ratio pairs windows next to each other in time: the host's drift cancels
    fractions = [e * rk4_per_step / b for e, b in zip(env_r, bare_r)]
    e, b, kk = statistics.median(env_r), statistics.median(bare_r), statistics.median(kern_r)
    return {"env_steps_per_s": e, "rk4_per_env_step": rk4_per_step,
            "plant_steps_per_s": e * rk4_per_step, "bare_batched_plant_steps_per_s": b,
            "fraction_of_bare": statistics.median(fractions), "fraction_of_bare_min": min(fractions),
            "fraction_of_bare_max": max(fractions), "rounds": len(fractions),
            "env_kernel_steps_per_s": kk,
            "fraction_of_env_kernel": statistics.median(a / c for a, c in zip(env_r, kern_r))}


def _sync_rate(n: int, window_s: float) -> dict:
    import gymnasium as gym

    import seat_env  # noqa: F401

    sync = gym.make_vec("SeatSuspension-v0", num_envs=n, vectorization_mode="sync")
    sync.reset(seed=0)
    actions = np.full((n, 1), 2.0, dtype=np.float32)

    def run_sync() -> int:
        for _ in range(20):
            sync.step(actions)
        return 20 * n

    run_sync()
    return {"env_steps_per_s": _rate(run_sync, window_s)}


def vector_rates(window_s: float, sizes=(1, 16, 256, 1024), sync_sizes=(16, 64), goal_rounds: int = 7) -> dict:
    """Env-steps/s of the native vector env at several N, against the bare batched
    kernel (RK4 plant steps/s on the same threads) and Gymnasium's SyncVectorEnv.
    The fraction of the bare kernel is the median of per-round ratios (``goal_rounds``
    rounds at ``GOAL_N``, three elsewhere); each window holds whole episodes' resets
    in proportion."""
    return {"native": {n: _native_rates(n, window_s, goal_rounds if n == GOAL_N else 3) for n in sizes},
            "sync": {n: _sync_rate(n, window_s) for n in sync_sizes}}


def run_speed(quick: bool = False) -> dict:
    window = 0.2 if quick else 1.0
    rounds = 2 if quick else 5
    result = {"env_step": env_step_rates(rounds, window), "kernel_plant_steps_per_s": kernel_rate(window),
              "replay_60s_1khz": replay_time(5 if quick else 20), "first_step": first_step_time(),
              "vector": vector_rates(window, sizes=(1, 16) if quick else (1, 16, 256, 1024),
                                     sync_sizes=(16,) if quick else (16, 64))}
    result["goals"] = goals(result)
    return result


def goals(r: dict) -> dict:
    """Each goal: the figure, its bound and whether this run met it."""
    out = {"env_step_raw_vs_pendulum": (r["env_step"]["raw"]["ratio"], ">=", 3.0),
           "env_step_make_vs_pendulum": (r["env_step"]["make"]["ratio"], ">=", 2.5),
           "replay_60s_1khz_ms": (r["replay_60s_1khz"]["median_ms"], "<", 10.0),
           "import_first_step_s": (r["first_step"]["import_first_step_s"], "<", 3.0)}
    if GOAL_N in r["vector"]["native"]:
        out[f"vector_n{GOAL_N}_fraction_of_bare"] = (r["vector"]["native"][GOAL_N]["fraction_of_bare"], ">=",
                                                     GOAL_FRACTION)
    return {k: {"value": v, "goal": f"{op} {b:g}", "met": bool(v >= b if op == ">=" else v < b)}
            for k, (v, op, b) in out.items()}


def format_speed(r: dict) -> str:
    lines = []
    for label in ("raw", "make"):
        e = r["env_step"][label]
        lines.append(f"env.step ({'unwrapped' if label == 'raw' else 'gymnasium.make wrappers'}): "
                     f"SeatSuspension-v0 {e['seat_steps_per_s']:,.0f}/s, Pendulum-v1 "
                     f"{e['pendulum_steps_per_s']:,.0f}/s, ratio {e['ratio']:.2f}x "
                     f"(rounds {e['ratio_min']:.2f}-{e['ratio_max']:.2f}; goal >= "
                     f"{'3x, aim 4x' if label == 'raw' else '2.5x'})")
    k = r["kernel_plant_steps_per_s"]
    lines.append(f"bare kernel: {k:,.0f} RK4 plant steps/s ({1e9 / k:.0f} ns per step)")
    rp = r["replay_60s_1khz"]
    lines.append(f"replay of a 60 s run at 1 kHz: {rp['median_ms']:.1f} ms median, {rp['best_ms']:.1f} ms best "
                 f"(goal < 10 ms)")
    fs = r["first_step"]
    lines.append(f"import + first step, fresh process: {fs['import_first_step_s']:.2f} s "
                 f"(process wall {fs['process_wall_s']:.2f} s; goal < 3 s); torch imported by seat_env: "
                 f"{'yes' if fs['torch_imported_by_seat_env'] else 'no'}")
    v = r["vector"]
    for n, e in v["native"].items():
        lines.append(f"vector env N={n:>4}: {e['env_steps_per_s']:>12,.0f} env-steps/s = "
                     f"{e['plant_steps_per_s']:>13,.0f} RK4 plant steps/s, {100 * e['fraction_of_bare']:.0f} % of the "
                     f"bare batched RK4 ({e['bare_batched_plant_steps_per_s']:,.0f}/s; median of {e['rounds']} rounds, "
                     f"{100 * e['fraction_of_bare_min']:.0f}-{100 * e['fraction_of_bare_max']:.0f} %; goal at "
                     f"N={GOAL_N} >= {100 * GOAL_FRACTION:.0f} %), "
                     f"{100 * e['fraction_of_env_kernel']:.0f} % of its own batched step kernel without Python "
                     f"({e['env_kernel_steps_per_s']:,.0f} env-steps/s)")
    best = max(v["native"].values(), key=lambda e: e["env_steps_per_s"])["env_steps_per_s"]
    for n, e in v["sync"].items():
        lines.append(f"SyncVectorEnv N={n:>3}: {e['env_steps_per_s']:>10,.0f} env-steps/s "
                     f"(native best is {best / e['env_steps_per_s']:.1f}x)")
    g = r.get("goals", {})
    lines.append("goals: " + ", ".join(f"{k} {v['value']:.3g} ({v['goal']}: {'met' if v['met'] else 'MISSED'})"
                                      for k, v in g.items()))
    return "\n".join(lines)

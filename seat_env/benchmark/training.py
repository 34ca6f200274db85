"""``seat-env benchmark training``: the PPO trainers side by side.

Each row (:data:`TRAINERS`: SB3's own PPO loops on ``configs/train/ppo.yaml``, the
baseline, on numba's default or one env thread; :mod:`seat_env.agents.training.batched_ppo`'s
loops on the same settings; both on ``ppo-fast.yaml``; the batched loops on ``ppo-wide.yaml``;
those loops with the JAX update, :mod:`seat_env.agents.training.jax_ppo`, on ``ppo-jax.yaml``) is one
``seat-env train`` run from a fresh start, with the same env, reward and seed, and:

- **env-steps/s end to end**: timesteps over the training's wall time (model and
  env built, every rollout, update, TensorBoard record and checkpoint; the
  validation scoring below is not in it);
- **the split** between collecting (rollouts, SB3's ``on_rollout_start`` to
  ``on_rollout_end``) and updating (the rest), wall and CPU seconds;
- **the reference**: the bare native vector env of the same size stepping random
  voltages, measured in the same process before and after the run (the machine is
  shared: a figure is read as a ratio to what the env gives at that moment);
- **time-to-front**: every ``eval_every`` steps the clock stops, the policy is
  saved and scored on the validation seeds (32001-32002, never the benchmark's
  31001-31008) against the classical front with the criteria of ``seat-env
  benchmark controllers`` (:func:`seat_env.benchmark.policy_score.classical_bar`: more than 0.005 below the
  front at all but one of the 6 points and nowhere worse than -0.01); the
  time-to-front is the training wall time up to the first policy that does.

The front is computed once, before any trainer runs, and is not in any timing.
"""

from __future__ import annotations

import os
import statistics
import tempfile
import time
from pathlib import Path
from typing import Any, Sequence

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

from ..errors import InputError
from .controllers import FRONT_DURATION_S, FRONT_LOADS, FRONT_RMS, run_controller_benchmark
from .families import CLASSICAL

#: Validation excitation seeds: the first two of the sweeps' 32001-32008 (the benchmark seeds
#: 31001-31008 stay unseen).
VALIDATION_SEEDS = (32001, 32002)
#: The rows: a training config and its ``--set`` overrides. ``sb3``: SB3's own loops on
#: ``configs/train/ppo.yaml`` with the env's kernels on numba's default threads (the
#: baseline); ``sb3-1t``: the same on one env thread;
#: ``wide``: ``ppo-wide.yaml`` (ppo.yaml's update on 64 envs x 128 steps);
#: ``batched``: ppo.yaml's settings through
#: ``seat_env.agents.training.batched_ppo`` (the same policy, bit for bit); ``fast``: ``ppo-fast.yaml``;
#: ``jax``: ``ppo-jax.yaml`` (``ppo-wide.yaml`` with the update compiled by JAX: the same PPO up to rounding);
#: ``jax-ppo``: ``ppo.yaml`` on the JAX trainer.
TRAINERS: dict[str, tuple[str, list[str]]] = {
    "sb3": ("ppo", ["trainer=sb3", "env_threads=0"]),
    "sb3-1t": ("ppo", ["trainer=sb3"]),
    "batched": ("ppo", ["trainer=batched"]),
    "sb3-fast": ("ppo-fast", ["trainer=sb3"]),
    "fast": ("ppo-fast", ["trainer=batched"]),
    "wide": ("ppo-wide", ["trainer=batched"]),
    "jax": ("ppo-jax", ["trainer=jax"]),
    "jax-ppo": ("ppo", ["trainer=jax"]),
}
#: What each row is, for the table.
TRAINER_NOTES = {"sb3": "SB3 PPO loops, ppo.yaml (8 envs x 1024 steps, batch 512, 10 epochs), env on numba's "
                        "default threads",
                 "sb3-1t": "SB3 PPO loops, ppo.yaml, env on one thread",
                 "batched": "BatchedPPO, ppo.yaml",
                 "sb3-fast": "SB3 PPO loops, ppo-fast.yaml (128 envs x 64 steps, batch 2048, 5 epochs)",
                 "fast": "BatchedPPO, ppo-fast.yaml",
                 "wide": "BatchedPPO, ppo-wide.yaml (64 envs x 128 steps, batch 512, 10 epochs)",
                 "jax": "JaxPPO (BatchedPPO, update in JAX), ppo-jax.yaml (ppo-wide's settings)",
                 "jax-ppo": "JaxPPO, ppo.yaml"}
#: The rows a plain ``seat-env benchmark training`` runs (:func:`default_trainers`: and ``jax`` where JAX is installed).
DEFAULT_TRAINERS = ("sb3", "batched", "fast")


def default_trainers() -> tuple[str, ...]:
    """:data:`DEFAULT_TRAINERS`, and the ``jax`` row where the ``jax`` extra is installed."""
    from ..agents.training.jax_trainer import jax_installed

    return DEFAULT_TRAINERS + (("jax",) if jax_installed() else ())


class FrontClock(BaseCallback):
    """Times a training's rollouts and updates and, every ``eval_every`` steps with the
    clock stopped, scores the policy on ``front``; stops the training at the first
    policy that beats the front when ``stop_at_front``."""

    def __init__(self, front: dict, cfg: dict, seed: int, eval_every: int, stop_at_front: bool = True):
        super().__init__()
        self.front, self.cfg, self.seed = front, cfg, seed
        self.every, self.stop_at_front = int(eval_every), stop_at_front
        self.start()
        self.paused_s = self.scoring_cpu_s = 0.0
        self.collect = [0.0, 0.0]  # wall, CPU seconds in rollouts (scoring excluded)
        self.mark: tuple[float, float] | None = None
        self.scores: list[dict[str, Any]] = []
        self.front_at: dict[str, Any] | None = None

    def start(self) -> None:
        """The training starts now (model and env not built yet)."""
        self.t_start, self.cpu0 = time.perf_counter(), time.process_time()

    def wall(self) -> float:
        """Training wall time so far, scoring excluded."""
        return time.perf_counter() - self.t_start - self.paused_s

    def _on_training_start(self) -> None:
        self.next = (self.num_timesteps // self.every + 1) * self.every
        self.setup = (self.wall(), time.process_time() - self.cpu0)

    def _on_training_end(self) -> None:
        if self.mark is not None:  # stopped inside a rollout
            self._on_rollout_end()
        self.end = (self.wall(), time.process_time() - self.cpu0 - self.scoring_cpu_s)

    def _on_rollout_start(self) -> None:
        self.mark = (time.perf_counter(), time.process_time())

    def _on_rollout_end(self) -> None:
        w, c = self.mark
        self.mark = None
        self.collect[0] += time.perf_counter() - w
        self.collect[1] += time.process_time() - c

    def _on_step(self) -> bool:
        if self.num_timesteps < self.next:
            return True
        self.next = (self.num_timesteps // self.every + 1) * self.every
        wall = self.wall()
        t0, c0 = time.perf_counter(), time.process_time()
        scored = self.score(wall)
        dt, dc = time.perf_counter() - t0, time.process_time() - c0
        self.paused_s += dt
        self.collect[0] -= dt  # the scoring ran inside a rollout
        self.collect[1] -= dc
        self.scoring_cpu_s += dc
        if scored["beats_front"] and self.front_at is None:
            self.front_at = scored
        return not (self.stop_at_front and self.front_at is not None)

    def score(self, wall: float) -> dict[str, Any]:
        """Save the policy, load it as every command does (tensors only) and score it.
        Loading builds a network, which draws from torch's generator: the generators
        are put back afterwards, so that the training goes on as if unscored."""
        import torch

        from ..agents.policy import PolicyAgent
        from ..agents.training.saving import save_policy
        from .policy_score import classical_bar, score

        rng = torch.get_rng_state(), np.random.get_state()
        with tempfile.TemporaryDirectory(prefix="seat-env-bench-") as d:
            path = Path(d) / "policy.zip"
            save_policy(self.model, path, self.cfg, self.training_env, self.num_timesteps, self.seed)
            scored = score(PolicyAgent.load(path), self.front, fronts=("classical",))
        torch.set_rng_state(rng[0])
        np.random.set_state(rng[1])
        s = classical_bar(scored)
        row = {"timesteps": int(self.num_timesteps), "wall_s": wall, "beats_front": bool(s["beats_front"]),
               "worst_margin": s["worst_margin"], "points_below_front": s["points_below_front"],
               "margins": s["margins"]}
        self.scores.append(row)
        return row


def bare_env_rate(n_envs: int, env_kwargs: dict, window_s: float = 1.0, rounds: int = 3) -> float:
    """Env-steps/s of the native vector env of ``n_envs`` stepping uniform random
    voltages (median of ``rounds`` windows) on one numba thread, as the trainers
    step it (``env_threads: 1``): what the env allows."""
    import numba

    from ..vector import SeatSuspensionVectorEnv

    numba.set_num_threads(1)
    kw = {k: v for k, v in env_kwargs.items() if k != "randomize"}
    venv = SeatSuspensionVectorEnv(n_envs, autoreset_mode="same_step", **kw)
    venv.reset(seed=0)
    volts = np.random.default_rng(0).uniform(venv.params.u_min, venv.params.u_max, (64, n_envs, 1))
    for k in range(20):
        venv.step(volts[k])
    rates = []
    for _ in range(rounds):
        k, t0 = 0, time.perf_counter()
        while time.perf_counter() - t0 < window_s:
            venv.step(volts[k % 64])
            k += 1
        rates.append(k * n_envs / (time.perf_counter() - t0))
    return statistics.median(rates)


def run_trainer(name: str, front: dict, max_steps: int, eval_every: int, seed: int, stop_at_front: bool = True,
                extra: Sequence[str] = ()) -> dict[str, Any]:
    """One row: a fresh ``seat-env train`` of trainer ``name`` up to the first
    policy that beats ``front`` (or ``max_steps``), timed and split."""
    from ..agents.training import load_train_config, train

    config, own = TRAINERS[name]
    overrides = [*own, *extra]
    cfg = load_train_config("ppo", config, overrides)
    n_envs = int(cfg.get("n_envs", 8))
    ref_before = bare_env_rate(n_envs, dict(cfg.get("env", {})))
    clock = FrontClock(front, cfg, seed, eval_every, stop_at_front)
    with tempfile.TemporaryDirectory(prefix="seat-env-bench-train-") as d:
        clock.start()
        train("ppo", config, overrides, total_timesteps=max_steps, seed=seed, logdir=str(Path(d) / name),
                        progress=False, callbacks=[clock])
    ref_after = bare_env_rate(n_envs, dict(cfg.get("env", {})))
    (wall, cpu), (setup_wall, setup_cpu) = clock.end, clock.setup
    steps = int(clock.num_timesteps)
    sps = steps / wall
    hit = clock.front_at
    return {"trainer": name, "note": TRAINER_NOTES[name], "config": config, "overrides": overrides, "n_envs": n_envs,
            "timesteps": steps, "wall_s": wall, "cpu_s": cpu, "steps_per_s": sps,
            "setup_wall_s": setup_wall, "collect_wall_s": clock.collect[0],
            "update_wall_s": wall - setup_wall - clock.collect[0], "setup_cpu_s": setup_cpu,
            "collect_cpu_s": clock.collect[1], "update_cpu_s": cpu - setup_cpu - clock.collect[1],
            "bare_env_steps_per_s": [ref_before, ref_after],
            "fraction_of_bare_env": sps / statistics.mean([ref_before, ref_after]),
            "scoring_s": clock.paused_s, "time_to_front_s": None if hit is None else hit["wall_s"],
            "steps_to_front": None if hit is None else hit["timesteps"], "scores": clock.scores}


def validation_front(progress: bool = True) -> dict[str, Any]:
    """The classical front (constant and sky-hook) on this benchmark's validation seeds
    (:data:`VALIDATION_SEEDS`), by the front benchmark limited to the classical families."""
    if progress:
        import sys

        print(f"classical front on validation seeds {list(VALIDATION_SEEDS)} (not timed) ...", file=sys.stderr,
              flush=True)
    return run_controller_benchmark(policy=None, plant="paper", seeds=list(VALIDATION_SEEDS),
                                    duration_s=FRONT_DURATION_S, loads=FRONT_LOADS, rms_values=FRONT_RMS,
                                    progress=False, limit="off", families=CLASSICAL)


def run_training_benchmark(trainers: Sequence[str] = DEFAULT_TRAINERS, max_steps: int = 3_000_000,
                           eval_every: int = 100_000, seed: int = 1, stop_at_front: bool = True,
                           progress: bool = True, front: dict | None = None,
                           extra: Sequence[str] = ()) -> dict[str, Any]:
    """Every row of ``trainers`` (:data:`TRAINERS`), one after the other, each from a
    fresh start, against one validation front (``front``: one computed
    before, e.g. a shorter one in a test). ``extra``: ``--set`` overrides for every
    row, after each trainer's own."""
    unknown = [t for t in trainers if t not in TRAINERS]
    if unknown:
        raise InputError(f"unknown trainer {unknown[0]!r} (use {', '.join(TRAINERS)})")
    if max_steps <= 0 or eval_every <= 0:
        raise InputError("--total-timesteps and --eval-every must be positive")
    if any("trainer=jax" in TRAINERS[t][1] for t in trainers):
        from ..agents.training.jax_trainer import check_jax

        check_jax()
    front = front if front is not None else validation_front(progress)
    load_before = os.getloadavg()[0]
    rows = []
    for name in trainers:
        if progress:
            import sys

            print(f"training {name} (up to {max_steps} steps, scored every {eval_every}) ...", file=sys.stderr,
                  flush=True)
        rows.append(run_trainer(name, front, max_steps, eval_every, seed, stop_at_front, extra))
    base = rows[0]["steps_per_s"]
    for r in rows:
        r["speedup_vs_first"] = r["steps_per_s"] / base
    return {"seed": seed, "max_steps": max_steps, "eval_every": eval_every, "validation_seeds": list(VALIDATION_SEEDS),
            "load_average": [load_before, os.getloadavg()[0]], "cpus": os.cpu_count(), "rows": rows,
            "note": "front computed once on the validation seeds before any trainer, outside every timing; "
                    "scoring time excluded from wall and time-to-front"}


def format_training(result: dict[str, Any]) -> str:
    """The side-by-side table of :func:`run_training_benchmark`."""
    load = result.get("load_average", [float("nan")] * 2)
    lines = [f"PPO trainers, seed {result['seed']}, scored every "
             f"{result['eval_every']} steps on validation seeds {result['validation_seeds']} (front not timed); "
             f"load average {load[0]:.1f} -> {load[1]:.1f} on {result.get('cpus')} CPUs",
             f"{'trainer':>8} {'config':>9} {'envs':>5} {'steps/s':>9} {'x bare env':>10} {'x first':>8} "
             f"{'CPU us/step':>11} {'collect':>8} {'update':>8} {'to front':>10} {'steps':>9} {'worst margin':>12}"]
    for r in result["rows"]:
        busy = r["collect_wall_s"] + r["update_wall_s"]
        ttf = "not reached" if r["time_to_front_s"] is None else f"{r['time_to_front_s']:.0f} s"
        stf = "-" if r["steps_to_front"] is None else f"{r['steps_to_front']}"
        worst = f"{r['scores'][-1]['worst_margin']:+.3f}" if r["scores"] else "-"
        lines.append(f"{r['trainer']:>8} {r['config']:>9} {r['n_envs']:>5} {r['steps_per_s']:>9.0f} "
                     f"{r['fraction_of_bare_env']:>10.3f} "
                     f"{r['speedup_vs_first']:>8.2f} {1e6 * r['cpu_s'] / max(r['timesteps'], 1):>11.1f} "
                     f"{100 * r['collect_wall_s'] / busy:>7.0f}% "
                     f"{100 * r['update_wall_s'] / busy:>7.0f}% {ttf:>10} {stf:>9} {worst:>12}")
    lines.append("(steps/s: timesteps over training wall time, validation scoring excluded; x bare env: over the "
                 "native vector env of the same size stepping random voltages in the same process; CPU us/step: "
                 "the process's CPU time per env-step, scoring excluded; collect/update: "
                 "shares of the wall time after setup; to front: wall time to the first policy below the classical "
                 "front by > 0.005 at >= 5 of 6 points and nowhere worse than -0.01)")
    return "\n".join(lines)

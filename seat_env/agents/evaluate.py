"""Evaluating an agent on ``SeatSuspension-v0``: TFE, s_tx and mean reward per intensity.

Each intensity is one episode of ``duration_s`` at a fixed load; the excitation
seed is the same at every intensity (the same noise shape, scaled), as a test
stand replays one drive signal at several levels. An agent may bring its own
wrappers (``agent.wrap_env``, e.g. a policy trained on rescaled actions); the
criteria are always taken from the raw env's recorded trajectory and rewards.
"""

from __future__ import annotations

from typing import Any, Mapping, Sequence

import numpy as np

from seat_env import metrics
from seat_env.env import SeatSuspensionEnv


def excitation_seed_for(seed: int) -> int:
    """The excitation seed an evaluation with ``--seed seed`` uses at every intensity."""
    return int(np.random.SeedSequence(int(seed)).generate_state(1)[0])


def run_episode(env: SeatSuspensionEnv, agent, seed: int, options: Mapping[str, Any]) -> dict[str, Any]:
    """One recorded episode of ``agent`` on ``env`` (``record=True``), reset with
    ``options`` (load_kg, rms_ms2, excitation_seed or a_base)."""
    wrap = getattr(agent, "wrap_env", None)
    runner = wrap(env) if wrap else env
    obs, _ = runner.reset(seed=seed, options=dict(options))
    total, steps, contacts = 0.0, 0, 0
    while True:
        action, _ = agent.predict(obs, deterministic=True)
        obs, _, terminated, truncated, info = runner.step(action)
        total += info["reward_wd"] + info["reward_stop"]
        steps += 1
        contacts += bool(info["stop_contact"])
        if terminated or truncated:
            break
    traj = env.trajectory()
    crit = metrics.criteria(traj["a_base"], traj["a_seat"], traj["x_rel"], env.sample_hz)
    return {"rms_ms2": env.rms_ms2, "tfe": crit.tfe, "s_tx_mm": crit.s_tx_mm,
            "mean_reward": total / steps, "stop_contact_steps": contacts, "steps": steps,
            "trajectory": traj}


def evaluate(agent, load_kg: float, rms_values: Sequence[float], duration_s: float, seed: int,
             plant: Any = "paper", effects: Mapping | None = None,
             env_kwargs: Mapping | None = None) -> list[dict[str, Any]]:
    """Rows ``{rms_ms2, tfe, s_tx_mm, mean_reward, stop_contact_steps, steps}``, one per intensity."""
    kwargs = dict(env_kwargs or {})
    kwargs.update(plant=plant, effects=effects, episode_s=duration_s, load_kg=load_kg, record=True)
    env = SeatSuspensionEnv(**kwargs)
    rows = []
    for rms in rms_values:
        res = run_episode(env, agent, seed, {"load_kg": load_kg, "rms_ms2": rms,
                                             "excitation_seed": excitation_seed_for(seed)})
        res["rms_ms2"] = float(rms)
        res.pop("trajectory")
        rows.append({k: (round(v, 6) if isinstance(v, float) else v) for k, v in res.items()})
    return rows

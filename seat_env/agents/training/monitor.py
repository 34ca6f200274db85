"""The periodic physical evaluation of a training run: TFE, s_tx and stop contacts
of deterministic episodes at every load x intensity, batched in one vector env."""

from __future__ import annotations

import numpy as np

from ..evaluate import excitation_seed_for


def evaluate_policy_batch(model, cfg: dict, loads, rms_values, duration_s: float, seed: int) -> list[dict]:
    """Deterministic episodes at every load x intensity, batched in one vector env.

    TFE here comes from the reward's Wd statistics (the samples after the 2 s
    skip) over the Wd-weighted base RMS, s_tx from the env's running stroke: a
    monitoring figure; the benchmark uses the recorded single-env path
    (:mod:`seat_env.agents.evaluate`)."""
    from seat_env import metrics
    from seat_env.history import ObsHistory
    from seat_env.sb3 import SB3VecEnv
    from seat_env.simulate import ST_N, ST_SUM_AW2, W_OBS, W_ST
    from seat_env.vector import SeatSuspensionVectorEnv

    conds = [(float(m), float(r)) for m in loads for r in rms_values]
    env_kw = dict(cfg.get("env", {}))
    env_kw.update(episode_s=duration_s)
    env_kw.pop("randomize", None)  # monitoring on the nominal plant
    venv = SeatSuspensionVectorEnv(len(conds), autoreset_mode="same_step", **env_kw)
    adapter = SB3VecEnv(venv, rescale_actions=bool(cfg.get("rescale_actions", True)),
                        obs_scale=cfg.get("obs_scale"))
    obs = np.zeros((len(conds), 6), dtype=np.float32)
    venv.reset(seed=seed)
    for i, (m, r) in enumerate(conds):
        mask = np.zeros(len(conds), bool)
        mask[i] = True
        o, _ = venv.reset(options={"reset_mask": mask, "load_kg": m, "rms_ms2": r,
                                   "excitation_seed": excitation_seed_for(seed)})
        obs[i] = o[i]
    a_base = venv._a_base.copy()
    skip = int(round(metrics.SKIP_S * venv.template.control_hz))
    sum_aw2 = np.zeros(len(conds))
    n_aw = np.zeros(len(conds))
    frames = ObsHistory(int(cfg.get("frame_stack", 1)))
    contacts = np.zeros(len(conds))
    s_tx = np.zeros(len(conds))
    for k in range(venv._steps_per_episode):
        act, _ = model.predict(frames.push(adapter._obs(obs)), deterministic=True)
        obs, _, _, trunc, info = venv.step(adapter.volts(act))
        st = venv._W[:, W_ST:W_OBS]
        if k >= skip:
            sum_aw2 += st[:, ST_SUM_AW2]
            n_aw += st[:, ST_N]
        contacts += info["stop_contact"]
        s_tx = info["s_tx_mm"]
    fs = venv.template.sample_hz
    rows = []
    for i, (m, r) in enumerate(conds):
        base = metrics.weighted_rms(a_base[i], fs)
        rows.append({"load_kg": m, "rms_ms2": r, "tfe": float(np.sqrt(sum_aw2[i] / n_aw[i]) / base),
                     "s_tx_mm": float(s_tx[i]), "stop_contact_steps": int(contacts[i])})
    return rows

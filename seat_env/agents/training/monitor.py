"""The periodic physical evaluation of a training run: TFE, s_tx and stop contacts
of deterministic episodes at every load x intensity, batched in one vector env."""

from __future__ import annotations

from ..evaluate import excitation_seed_for


def evaluate_policy_batch(model, cfg: dict, loads, rms_values, duration_s: float, seed: int) -> list[dict]:
    """Deterministic episodes at every load x intensity, batched in one vector env
    (:func:`seat_env.evaluation.evaluate_batch`): a monitoring figure; the
    benchmark uses the recorded single-env path (:mod:`seat_env.agents.evaluate`)."""
    from seat_env.env_settings import EnvSettings
    from seat_env.evaluation import EvalEpisode, evaluate_batch
    from seat_env.sb3 import sb3_policy

    conds = [(float(m), float(r)) for m in loads for r in rms_values]
    env_kw = dict(cfg.get("env", {}))
    env_kw.update(episode_s=duration_s)
    env_kw.pop("randomize", None)  # monitoring on the nominal plant
    settings = EnvSettings.for_vector(**env_kw)
    policy = sb3_policy(model, settings.params, rescale_actions=bool(cfg.get("rescale_actions", True)),
                        obs_scale=cfg.get("obs_scale"), frame_stack=int(cfg.get("frame_stack", 1)))
    episodes = [EvalEpisode(m, rms_ms2=r, excitation_seed=excitation_seed_for(seed)) for m, r in conds]
    st = evaluate_batch(policy, episodes, settings, seeds=seed)
    return [{"load_kg": m, "rms_ms2": r, "tfe": float(st.tfe[i]), "s_tx_mm": float(st.s_tx_mm[i]),
             "stop_contact_steps": int(st.stop_contact_steps[i])} for i, (m, r) in enumerate(conds)]

"""PPO (Stable-Baselines3): a rollout buffer of ``n_steps`` x ``n_envs`` steps; a
fresh policy may start from a chosen voltage (``policy_init_action``)."""

from __future__ import annotations

from .algorithm import F32, Algorithm


class PPOAlgorithm(Algorithm):
    name = "ppo"

    def model_class(self):
        from stable_baselines3 import PPO

        return PPO

    def buffer(self, hyper: dict, n_envs: int, obs_dim: int) -> tuple[float, str]:
        """An observation and seven more float32 per step."""
        n_steps = int(hyper.get("n_steps", 2048))
        return n_steps * n_envs * (obs_dim + 7) * F32, f"{n_envs} envs x n_steps {n_steps}"

    def prepare_fresh(self, model, cfg: dict) -> None:
        """``policy_init_action`` (in [-1, 1] units, e.g. -1 = u_min: the passive seat)
        as the action head's bias."""
        if cfg.get("policy_init_action") is None:
            return
        import torch

        with torch.no_grad():
            model.policy.action_net.bias.fill_(float(cfg["policy_init_action"]))


ALGORITHM = PPOAlgorithm()

"""TD3 (Stable-Baselines3): a replay buffer; Gaussian action noise of
``action_noise_std`` (in the policy's [-1, 1] units) explores."""

from __future__ import annotations

from typing import Any

from .algorithm import ReplayAlgorithm


class TD3Algorithm(ReplayAlgorithm):
    name = "td3"

    def model_class(self):
        from stable_baselines3 import TD3

        return TD3

    def model_kwargs(self, cfg: dict) -> dict[str, Any]:
        import numpy as np
        from stable_baselines3.common.noise import NormalActionNoise

        kwargs = super().model_kwargs(cfg)
        std = float(cfg.get("action_noise_std", 0.2))
        kwargs["action_noise"] = NormalActionNoise(np.zeros(1), std * np.ones(1))
        return kwargs


ALGORITHM = TD3Algorithm()

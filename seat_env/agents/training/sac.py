"""SAC (Stable-Baselines3): a replay buffer; the policy's own entropy term explores."""

from __future__ import annotations

from .algorithm import ReplayAlgorithm


class SACAlgorithm(ReplayAlgorithm):
    name = "sac"

    def model_class(self):
        from stable_baselines3 import SAC

        return SAC


ALGORITHM = SACAlgorithm()

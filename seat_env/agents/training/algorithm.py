"""What differs between the Stable-Baselines3 algorithms ``seat-env train`` runs.

One subclass per algorithm (:mod:`.ppo`, :mod:`.sac`, :mod:`.td3`); the SB3
trainer (:mod:`.sb3_trainer`) asks it for the model class, the keyword
arguments, the size of its buffer and what to do to a freshly built model.
"""

from __future__ import annotations

import copy
from typing import Any

#: Bytes of one float32.
F32 = 4.0


class Algorithm:
    """An SB3 algorithm as ``seat-env train`` configures it."""

    #: ``--algo`` name
    name = ""
    #: the policy keyword arguments this algorithm does not take
    drop_policy_kwargs: tuple[str, ...] = ()

    def model_class(self):
        """The SB3 class (imports SB3)."""
        raise NotImplementedError

    def model_kwargs(self, cfg: dict) -> dict[str, Any]:
        """Keyword arguments of the SB3 class beside the policy, env and logging ones."""
        return dict(cfg.get("hyper", {}))

    def policy_kwargs(self, cfg: dict) -> dict[str, Any]:
        kwargs = copy.deepcopy(cfg.get("policy_kwargs", {}))
        for key in self.drop_policy_kwargs:
            kwargs.pop(key, None)
        return kwargs

    def buffer(self, hyper: dict, n_envs: int, obs_dim: int) -> tuple[float, str]:
        """Bytes of the rollout or replay buffer and what sets them (for the memory budget).
        Raises TypeError or ValueError on a value SB3 refuses itself."""
        raise NotImplementedError

    def prepare_fresh(self, model, cfg: dict) -> None:
        """Adjust a model that starts from scratch (neither resumed nor warm-started)."""


class ReplayAlgorithm(Algorithm):
    """An off-policy algorithm: a replay buffer of ``buffer_size`` transitions (two
    observations and four more float32 each); no ``log_std_init``."""

    drop_policy_kwargs = ("log_std_init",)

    def buffer(self, hyper: dict, n_envs: int, obs_dim: int) -> tuple[float, str]:
        size = int(hyper.get("buffer_size", 1_000_000))
        return size * (2 * obs_dim + 4) * F32, f"buffer_size {size}"

"""Trainers: what runs a :class:`~.plan.RunPlan`.

A trainer has a ``name`` and ``train(plan, progress, callbacks) -> record``
(the ``train.json`` mapping, or the interrupted record with ``interrupted``,
``timesteps`` and ``model``). The config's ``trainer`` key chooses one
(default ``sb3``, :class:`~.sb3_trainer.SB3Trainer`; ``batched``,
:class:`~.batched_trainer.BatchedTrainer`, is PPO on whole-batch loops; ``jax``,
:class:`~.jax_trainer.JaxTrainer`, is those loops with the update compiled by JAX); a trainer
is a module with such a class, listed in :data:`TRAINERS`, and is reached by
``seat-env train --algo ppo --set trainer=NAME``.
"""

from __future__ import annotations

from typing import Any, Protocol, Sequence

from seat_env.errors import InputError

from .plan import RunPlan


class Trainer(Protocol):
    name: str

    def train(self, plan: RunPlan, progress: bool = True, callbacks: Sequence[Any] = ()) -> dict: ...


def _sb3() -> Trainer:
    from .sb3_trainer import SB3Trainer

    return SB3Trainer()


def _batched() -> Trainer:
    from .batched_trainer import BatchedTrainer

    return BatchedTrainer()


def _jax() -> Trainer:
    from .jax_trainer import JaxTrainer

    return JaxTrainer()


#: Trainers by name, each with the algorithms it runs.
TRAINERS = {"sb3": (_sb3, ("ppo", "sac", "td3")), "batched": (_batched, ("ppo",)), "jax": (_jax, ("ppo",))}
DEFAULT_TRAINER = "sb3"


def trainer_for(plan: RunPlan) -> Trainer:
    """The trainer the plan's config names (``trainer``, default ``sb3``) for its algorithm."""
    name = plan.cfg.get("trainer", DEFAULT_TRAINER)
    if name not in TRAINERS:
        raise InputError(f"trainer {name!r} is unknown (use {', '.join(TRAINERS)})")
    make, algos = TRAINERS[name]
    if plan.algo not in algos:
        raise InputError(f"trainer {name!r} does not train {plan.algo} (it trains {', '.join(algos)})")
    return make()

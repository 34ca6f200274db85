"""The batched PPO trainer (``--set trainer=batched``): :class:`~.sb3_trainer.SB3Trainer`
with :class:`~.batched_ppo.BatchedPPO` as the model, so that the run's interface,
TensorBoard tags, checkpoints, resume, interrupt and policy zips are the SB3
trainer's. PPO only."""

from __future__ import annotations

from .sb3_trainer import SB3Trainer


class BatchedTrainer(SB3Trainer):
    """``Trainer`` (:mod:`.trainer`) of PPO with whole-batch rollouts and updates."""

    name = "batched"

    def model_class(self, algo: str):
        from .batched_ppo import BatchedPPO

        return BatchedPPO

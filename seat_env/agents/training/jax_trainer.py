"""The JAX PPO trainer (``--set trainer=jax``, ``configs/train/ppo-jax.yaml``):
:class:`~.sb3_trainer.SB3Trainer` with :class:`~.jax_ppo.JaxPPO` as the model, so
that the run's interface, TensorBoard tags, checkpoints, resume, interrupt and
policy zips are the SB3 trainer's. PPO only; needs the ``jax`` extra."""

from __future__ import annotations

import importlib.util

from seat_env.errors import InputError

from .sb3_trainer import SB3Trainer


def jax_installed() -> bool:
    """Whether the ``jax`` extra is installed (without importing JAX)."""
    return importlib.util.find_spec("jax") is not None


def check_jax() -> None:
    """Refuse, in one line, a JAX run where JAX is not installed (imports JAX, which
    draws from NumPy's global generator: call it before anything is seeded)."""
    try:
        import jax  # noqa: F401
    except ImportError:
        raise InputError("trainer jax needs JAX: pip install -c constraints.txt 'seat-env[jax]' "
                         "(or use trainer: batched, the same PPO in torch)") from None


class JaxTrainer(SB3Trainer):
    """``Trainer`` (:mod:`.trainer`) of PPO with the batched rollout and a JAX update."""

    name = "jax"

    def model_class(self, algo: str):
        check_jax()
        from .jax_ppo import JaxPPO

        return JaxPPO

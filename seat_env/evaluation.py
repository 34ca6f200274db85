"""A policy's deterministic episodes in one batch: every episode a sub-env of one
native vector env, and their TFE, stroke and stop contacts.

The one evaluation behind training's periodic evaluation and a sweep's
validation. TFE comes from the kernel's Wd statistics of the samples after the
start-up skip (:data:`seat_env.metrics.SKIP_S`) over the Wd-weighted RMS of the
episode's excitation, s_tx from the episode's stroke
(:meth:`seat_env.vector.SeatSuspensionVectorEnv.episode_statistics`): the same
samples as the benchmark's recorded single-env figures.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from .env_settings import EnvSettings
from .errors import InputError
from .simulate import EpisodeStatistics
from .vector import SeatSuspensionVectorEnv

#: A policy: the batch's observations (N x 6, float32) -> the actions for ``step`` (volts).
Policy = Callable[[np.ndarray], np.ndarray]


@dataclass(frozen=True)
class EvalEpisode:
    """One episode: its load (kg) and either a noise excitation (``rms_ms2``
    m/s^2 with ``excitation_seed``) or a recorded one (``a_base``, m/s^2, as
    long as the settings' episodes)."""

    load_kg: float
    rms_ms2: float | None = None
    excitation_seed: int | None = None
    a_base: np.ndarray | None = None

    def options(self) -> dict:
        """The vector env's reset options of this episode."""
        if self.a_base is not None:
            return {"load_kg": self.load_kg, "a_base": self.a_base}
        if self.rms_ms2 is None or self.excitation_seed is None:
            raise InputError("an evaluation episode needs a_base, or rms_ms2 with excitation_seed")
        return {"load_kg": self.load_kg, "rms_ms2": self.rms_ms2, "excitation_seed": self.excitation_seed}


def evaluate_batch(policy: Policy, episodes: Sequence[EvalEpisode], settings: EnvSettings,
                   seeds: int | Sequence[int]) -> EpisodeStatistics:
    """Run ``policy`` over every episode of ``episodes`` to its end, all at once
    (sub-env ``i`` seeded with ``seeds[i]``, or ``seeds + i``), and return each
    episode's statistics (arrays in the order of ``episodes``)."""
    if not episodes:
        raise InputError("evaluate_batch: no episodes to evaluate")
    venv = SeatSuspensionVectorEnv(len(episodes), autoreset_mode="next_step", settings=settings)
    obs = _first_observations(venv, episodes, seeds)
    for _ in range(venv.steps_per_episode):
        obs, *_ = venv.step(policy(obs))
    return venv.episode_statistics()


def _first_observations(venv: SeatSuspensionVectorEnv, episodes: Sequence[EvalEpisode],
                        seeds: int | Sequence[int]) -> np.ndarray:
    """Seed every sub-env, then start sub-env ``i`` on episode ``i``."""
    venv.reset(seed=seeds)
    obs = np.zeros((len(episodes),) + venv.single_observation_space.shape, dtype=np.float32)
    for i, ep in enumerate(episodes):
        mask = np.zeros(len(episodes), bool)
        mask[i] = True
        o, _ = venv.reset(options={"reset_mask": mask, **ep.options()})
        obs[i] = o[i]
    return obs

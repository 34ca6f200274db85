"""The benchmark's excitations: one band-limited white noise per intensity and
seed, of the env's episode length, as ``SeatSuspension-v0`` draws them (the same
signals whether a classical law runs in the batched kernel or a policy in the env)."""

from __future__ import annotations

from typing import Sequence

import numpy as np

from ..excitation import white_noise_batch


def benchmark_excitations(env_kwargs: dict, rms_values: Sequence[float], seeds: Sequence[int]
                          ) -> tuple[dict[float, np.ndarray], float]:
    """``{rms: (len(seeds), N) array}`` for the env made with ``env_kwargs``, and its control rate."""
    from ..env import SeatSuspensionEnv

    env = SeatSuspensionEnv(**env_kwargs)
    n = env.n_samples
    out = {float(r): white_noise_batch([r] * len(seeds), n / env.sample_hz, env.sample_hz, list(seeds),
                                       band_hz=env.band_hz) for r in rms_values}
    return out, env.control_hz

"""A short observation history (frame stack) for policies that sense a delay.

The network sees the last ``n`` observations, oldest first, flattened. At an
episode's start the history is the first observation repeated ``n`` times, so a
policy never sees another episode's readings. Training (:mod:`seat_env.sb3`),
evaluation (:mod:`seat_env.agents.policy`) and deployment (:mod:`seat_env.deploy`) stack
through this one class.
"""

from __future__ import annotations

import numpy as np


class ObsHistory:
    """The last ``n`` observations of one env (``push(obs)`` with ``obs`` of shape
    ``(d,)``) or of a batch (shape ``(B, d)``). ``n = 1`` passes observations through."""

    def __init__(self, n: int = 1):
        if not (isinstance(n, (int, np.integer)) and 1 <= n <= 64):
            raise ValueError(f"frame_stack must be an integer in 1..64, got {n!r}")
        self.n = int(n)
        self._buf: np.ndarray | None = None

    def clear(self) -> None:
        self._buf = None

    def push(self, obs: np.ndarray) -> np.ndarray:
        """Append ``obs`` (the first after :meth:`clear` fills the history) and return
        the stacked input, shape ``(..., n * d)``."""
        if self.n == 1:
            return obs
        obs = np.asarray(obs, dtype=np.float32)
        if self._buf is None or self._buf.shape[:-2] != obs.shape[:-1]:
            self._buf = np.repeat(obs[..., None, :], self.n, axis=-2)
        else:
            self._buf[..., :-1, :] = self._buf[..., 1:, :]
            self._buf[..., -1, :] = obs
        return self.stacked()

    def restart(self, rows: np.ndarray, obs: np.ndarray) -> None:
        """Batch rows ``rows`` begin new episodes with observations ``obs[rows]``."""
        if self.n == 1 or self._buf is None:
            return
        self._buf[rows] = np.asarray(obs, dtype=np.float32)[rows, None, :]

    def stacked(self) -> np.ndarray:
        return self._buf.reshape(self._buf.shape[:-2] + (-1,)).copy()

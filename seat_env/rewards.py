"""Reward functions of the env: swappable, each a pure function of one control
step's statistics (see :data:`seat_env.simulate.ST_SUM_AW2` and neighbours).

The default :class:`WdReward` is

    r = -mean(a_w^2) - stop_penalty * mean(depth_mm^2)

over the step's samples, with ``a_w`` the ISO 2631-1 Wd-weighted seat acceleration
(m/s^2) and ``depth_mm`` the penetration into a limit stop (mm, 0 off the stops).
"""

from __future__ import annotations

from dataclasses import dataclass

from .simulate import ST_DEPTH2, ST_N, ST_SUM_AW2

#: Names of the reward terms as they appear in ``info``.
TERMS = ("reward_wd", "reward_stop")


@dataclass(frozen=True)
class WdReward:
    """``-mean(a_w^2)`` [(m/s^2)^2] minus ``stop_penalty`` [(m/s^2)^2 per mm^2] times
    the mean squared stop penetration [mm^2]."""

    stop_penalty: float = 0.5

    def __post_init__(self):
        if not (self.stop_penalty >= 0.0):
            raise ValueError(f"stop_penalty must be >= 0, got {self.stop_penalty!r}")

    def batch(self, stats):
        """The same for a batch: ``stats`` (N x NST) -> three arrays."""
        n = stats[:, ST_N]
        r_wd = -stats[:, ST_SUM_AW2] / n
        r_stop = -self.stop_penalty * stats[:, ST_DEPTH2] * 1e6 / n
        return r_wd + r_stop, r_wd, r_stop

    def __call__(self, stats) -> tuple[float, float, float]:
        n = stats[ST_N]
        r_wd = -stats[ST_SUM_AW2] / n
        r_stop = -self.stop_penalty * stats[ST_DEPTH2] * 1e6 / n
        return r_wd + r_stop, r_wd, r_stop

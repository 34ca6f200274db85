"""Reward functions of the env: swappable, each a pure function of one control
step's statistics (see :data:`seat_env.simulate.ST_SUM_AW2` and neighbours).

A reward function is called as ``reward_fn(stats, wd_scale) -> (r, r_wd, r_stop)``.
The default :class:`WdReward` is

    r = -mean(a_w^2) - stop_penalty * mean(depth_mm^2) - stroke_penalty * mean(beyond_mm^2)

over the step's samples, with ``a_w`` the ISO 2631-1 Wd-weighted seat acceleration
(m/s^2), ``depth_mm`` the penetration into a limit stop (mm, 0 off the stops) and
``beyond_mm`` the excursion beyond a soft stroke limit ``+-x_soft`` (mm; off by
default): a way to ask a learner for less stroke before the stops are reached.
"""

from __future__ import annotations

from dataclasses import dataclass

from .simulate import ST_DEPTH2, ST_N, ST_SOFT2, ST_SUM_AW2


@dataclass(frozen=True)
class WdReward:
    """``-mean(a_w^2)`` [(m/s^2)^2] minus ``stop_penalty`` [(m/s^2)^2 per mm^2] times
    the mean squared stop penetration [mm^2], minus ``stroke_penalty`` times the mean
    squared excursion beyond the env's ``x_soft`` [mm^2]. The second term returned
    (``reward_stop`` in ``info``) holds both stroke terms. ``wd_scale`` multiplies the
    Wd term (the env passes 1, or 1 / the episode's mean-square Wd-weighted base
    acceleration with ``normalize_wd``, which makes the term ``-TFE^2`` per step)."""

    stop_penalty: float = 0.5
    stroke_penalty: float = 0.0

    def __post_init__(self):
        for name in ("stop_penalty", "stroke_penalty"):
            if not (getattr(self, name) >= 0.0):
                raise ValueError(f"{name} must be >= 0, got {getattr(self, name)!r}")

    def batch(self, stats, wd_scale):
        """The same for a batch: ``stats`` (N x NST), ``wd_scale`` (N,) -> three arrays."""
        n = stats[:, ST_N]
        r_wd = -stats[:, ST_SUM_AW2] / n * wd_scale
        r_stop = -(self.stop_penalty * stats[:, ST_DEPTH2] + self.stroke_penalty * stats[:, ST_SOFT2]) * 1e6 / n
        return r_wd + r_stop, r_wd, r_stop

    def __call__(self, stats, wd_scale: float = 1.0) -> tuple[float, float, float]:
        n = stats[ST_N]
        r_wd = -stats[ST_SUM_AW2] / n * wd_scale
        r_stop = -(self.stop_penalty * stats[ST_DEPTH2] + self.stroke_penalty * stats[ST_SOFT2]) * 1e6 / n
        return r_wd + r_stop, r_wd, r_stop

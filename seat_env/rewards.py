"""Reward functions of the env: swappable, each a pure function of one control
step's statistics (:data:`STEP_STATS`).

A reward function is called as ``reward_fn(stats, wd_scale) -> (r, r_wd, r_stop)``.
The default :class:`WdReward` is

    r = -mean(a_w^2) - stop_penalty * mean(depth_mm^2) - stroke_penalty * mean(beyond_mm^2)

over the step's samples, with ``a_w`` the ISO 2631-1 Wd-weighted seat acceleration
(m/s^2), ``depth_mm`` the penetration into a limit stop (mm, 0 off the stops) and
``beyond_mm`` the excursion beyond a soft stroke limit ``+-x_soft`` (mm; off by
default): a way to ask a learner for less stroke before the stops are reached.
Its one implementation is the jitted :func:`wd_reward`, which the env's step
kernel runs itself; a :class:`WdReward` object holds its weights. Any other
callable is called on the step's statistics after the kernel's step.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from .layout import Layout

#: What a control step reports to its reward (sums over the step's samples).
STEP_STATS = Layout(
    "step statistics",
    ("sum_aw2", "sum of the squared Wd-weighted seat acceleration, (m/s^2)^2"),
    ("samples", "input samples in the step"),
    ("stop_contact_samples", "samples on a limit stop"),
    ("sum_stop_depth2", "sum of the squared penetration into the stops, m^2"),
    ("x_max", "largest relative displacement, m"),
    ("x_min", "smallest relative displacement, m"),
    ("u_applied", "voltage applied over the step (after eq. 7), V"),
    ("sum_soft_excess2", "sum of the squared excursion beyond +-x_soft, m^2"),
    ("last_aw2", "the squared Wd-weighted seat acceleration of the step's last sample, (m/s^2)^2"),
)


@njit(cache=True, inline="always")
def wd_reward(stats, wd_scale, stop_penalty, stroke_penalty):
    """The default reward of one step's ``stats`` (:data:`STEP_STATS`):
    ``(r, r_wd, r_stop)``, the weights as in :class:`WdReward`."""
    n = stats[STEP_STATS.samples]
    r_wd = -stats[STEP_STATS.sum_aw2] / n * wd_scale
    r_stop = -(stop_penalty * stats[STEP_STATS.sum_stop_depth2]
               + stroke_penalty * stats[STEP_STATS.sum_soft_excess2]) * 1e6 / n
    return r_wd + r_stop, r_wd, r_stop


@dataclass(frozen=True)
class WdReward:
    """``-mean(a_w^2)`` [(m/s^2)^2] minus ``stop_penalty`` [(m/s^2)^2 per mm^2] times
    the mean squared stop penetration [mm^2], minus ``stroke_penalty`` times the mean
    squared excursion beyond the env's ``x_soft`` [mm^2]. The second term returned
    (``reward_stop`` in ``info``) holds both stroke terms. ``wd_scale`` multiplies the
    Wd term (the env passes 1, or 1 / the episode's mean-square Wd-weighted base
    acceleration with ``normalize_wd``, which makes the term ``-TFE^2`` per step).

    The env recognises this class and has its step kernel compute
    :func:`wd_reward` with these weights; calling the object runs the same function."""

    stop_penalty: float = 0.5
    stroke_penalty: float = 0.0

    def __post_init__(self):
        for name in ("stop_penalty", "stroke_penalty"):
            if not (getattr(self, name) >= 0.0):
                raise ValueError(f"{name} must be >= 0, got {getattr(self, name)!r}")

    def __call__(self, stats, wd_scale: float = 1.0) -> tuple[float, float, float]:
        return wd_reward(np.asarray(stats, dtype=np.float64), float(wd_scale), float(self.stop_penalty),
                         float(self.stroke_penalty))


def in_kernel(reward_fn) -> bool:
    """Whether the step kernel computes ``reward_fn`` itself (a :class:`WdReward`,
    not a subclass that may change it)."""
    return type(reward_fn) is WdReward

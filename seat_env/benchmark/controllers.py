"""``seat-env benchmark controllers``: the TFE-versus-stroke trade-off.

With the paper's damper the seat is heavily damped at 0 V: more damping lowers
the stroke and raises the weighted acceleration, so no controller wins on TFE
alone. At each load x intensity the *front* of a family of controllers is, for
every stroke s, the lowest TFE of its settings that use no more stroke than s. A
controller beats a front at a point when its TFE lies below the front at its own
stroke. The families (:mod:`seat_env.benchmark.families`): the paper's constant
voltage and sky-hook (the *classical front*), the stroke guards, the comfort laws
of the literature, a clipped-optimal LQG and a causal MPC; their lower envelope
is the *strongest causal front* that policies are judged against, beside the
clairvoyant limit (:mod:`seat_env.benchmark.clairvoyant`). Every margin comes
with a 95 % confidence interval over seeds (:mod:`seat_env.benchmark.intervals`).

All controllers run at the env's control rate through the same kernel, with the
same excitations (seeds never used in training: training draws its excitation
seeds from its own seeded generator, and these are fixed here). The work is in
:mod:`seat_env.benchmark.front`; this module is the command's entry point.
"""

from __future__ import annotations

from .front import (FRONT_DURATION_S, FRONT_LOADS, FRONT_RMS, FRONT_SEEDS, policy_seeds, policy_stats,
                    run_front_benchmark, summarise)
from .front_plot import plot_front
from .front_text import format_front

#: ``seat-env benchmark controllers``: an alias of :func:`run_front_benchmark`, named after the command.
run_controller_benchmark = run_front_benchmark

__all__ = ["FRONT_DURATION_S", "FRONT_LOADS", "FRONT_RMS", "FRONT_SEEDS", "format_front", "plot_front",
           "policy_seeds", "policy_stats", "run_controller_benchmark", "run_front_benchmark", "summarise"]

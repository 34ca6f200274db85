"""``seat-env benchmark diagnosis``: measured detection rates of ``seat-env diagnose``.

N cases are drawn at random (seeded): single effects of the catalogue (forms
varied where it has several), single calibration errors, single faults of the
measurement chain, compounds of two causes of two kinds, and none. Each is
simulated as a stand would record it, diagnosed blind, and scored. See
``docs/diagnosis-benchmark.md`` for the draws, the scoring and measured figures.

Draws (:func:`draw_case`), each part over its documented range:

* **effects**: the catalogue's fit keys uniform (log-uniform over a decade or
  more) within their documented ranges (``seat_env.plant.effects``); forms:
  a second body mode (30 % of human-body draws), the piston held inside a free
  play (``free_play_hold`` uniform 0-1, 30 %), a driver lag beside the delay
  (20 %);
* **calibration errors**: a key of ``diagnosis.candidates.CALIBRATION_KEYS``
  off by a factor log-uniform within its range, at least :data:`.draws.MIN_FACTOR`
  from 1;
* **sensor faults** (:data:`SENSOR_FAULTS`): one channel of ``a_seat``,
  ``a_base``, ``x_rel``; a gain 0.80-0.95 or 1.05-1.20, a skew of 2-12 ms
  either way, AC coupling at 0.1-1.5 Hz, or a Butterworth low-pass of order
  1-4 at 15-80 Hz; applied by this module's own filters (analog prototypes
  discretised with a first-order hold, skews by an exact band-limited delay),
  not by :mod:`seat_env.sensor_chain`;
* plant draws whose own noise-free gap on the fit runs or on the held-out
  runs is below :data:`.draws.MIN_EFFECT_DB` are redrawn (too small to halve, or
  invisible to any held-out judgement), and in a compound every part must
  show on its own.

Runs: four fit and two held-out runs of the blind tests' design
(constant 0 V / 55 kg / 1.36 m/s^2, sky-hook / 90 kg / 1.02, sky-hook /
55 kg / 1.91, constant 3 V / 90 kg / 1.91; held out: sky-hook / 90 kg / 1.36,
constant 1 V / 55 kg / 1.02) of ``--duration`` s at 500 Hz or 1 kHz, with
the blind tests' sensor noise plus a little on the base channel.

Scoring (:func:`score`): a cause is a ``(kind, name)`` pair (``effect``,
``calibration`` or ``sensor`` and the effect, key or channel). A single cause
is named correctly when the answer's causes are exactly it; a compound has
both parts when both are among the answer's causes; a false positive on
``none`` is any cause answered. Parameter errors and interval coverage are
counted on the causes named correctly.
"""

from __future__ import annotations

from .cases import run_benchmark, run_case
from .draws import (COMPOUND_PAIRS, DURATION_S, KIND_SHARE, KINDS, MIN_DURATION_S, SENSOR_CHANNELS, SENSOR_FAULTS,
                    draw_calibration, draw_case, draw_effect, draw_part, draw_sensor)
from .scoring import cause, score
from .stand import apply_fault, build_case, record, truth_plant
from .summary import format_benchmark, summarise

__all__ = ["COMPOUND_PAIRS", "DURATION_S", "KINDS", "KIND_SHARE", "MIN_DURATION_S", "SENSOR_CHANNELS", "SENSOR_FAULTS",
           "apply_fault", "build_case", "cause", "draw_calibration", "draw_case", "draw_effect", "draw_part",
           "draw_sensor", "format_benchmark", "record", "run_benchmark", "run_case", "score", "summarise",
           "truth_plant"]

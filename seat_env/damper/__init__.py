"""``seat-env fit-damper``: identify the paper's MR-damper model from measured force.

The input (a CSV of displacement, velocity, command voltage and force) is
described in :mod:`seat_env.damper.data`.

Protocol (no choice is made on the hold-out):

* the record is split in time: the first ``1 - holdout`` is the *fit part*,
  the last ``holdout`` the *hold-out*;
* every model is identified on the first 80 % of the fit part and scored on
  its last 20 % (the *inner validation*), then refined on the whole fit part;
* each model is then run open loop over the whole record from rest (so its
  states are warm when the hold-out starts) and scored on both parts;
* ``--model best`` (the default) fits ``paper`` and ``spencer`` and selects
  the one with the lower inner-validation NRMSE; the hold-out figures of both
  are reported, and which one wins there, but the hold-out never selects.

NRMSE = RMS(F_model - F_measured) / std(F_measured) over the scored segment
(``std`` about the segment's own mean): 0 is a perfect fit, 1 is no better
than the segment's mean force.

Models (simulators in :mod:`seat_env.damper.kernels`):

``paper``
    eqs. (2)-(5) exactly (``kernel.damper_force``). ``k_mr`` is fixed at 1 A/V
    (it is degenerate with ``a1, b1, b2``), so ``i`` is the lagged command in
    volts; ``z`` is normalised to saturate at 1 (``delta = beta + gamma``, the
    scaling Table 1 also has), which removes the ``alpha``/``z`` scale
    degeneracy. ``t_mr, beta, gamma`` are found by bounded least squares from
    the best points of a grid; for each of them ``a1, a0, c, b2, b1, b0, f0``
    enter linearly and are solved exactly (variable projection).
``spencer``
    Spencer et al. (1997) with the generalisations listed in
    :mod:`seat_env.damper.kernels` (asymmetric field filter, quadratic voltage
    terms, free Bouc-Wen exponent and shape, inertia and quadratic-viscous
    output terms, command delay and sensor skew). Bounded least squares in
    scaled parameters (logarithms of the scale parameters) from two starts:
    Spencer's published parameters and the equivalent of the fitted paper
    model; the linear output terms are projected out.
``baseline``
    ``F = (c0 + c1 i) v + (f1 + f2 i) tanh(v / v0) + k x + f0`` with ``i`` the
    eq. (5) lag of the command: a viscous + Coulomb model with voltage terms,
    linear in all but ``t_mr`` and ``v0``, fitted the same way.

=============  ==============================================================
module         job
=============  ==============================================================
``data``       reading and checking a force record (:class:`DamperRecord`)
``signals``    the signals the simulators read; least squares; NRMSE
``kernels``    the jitted simulators
``paper``      the paper's model (eqs. 2-5)
``spencer``    the generalised Spencer et al. (1997) model
``baseline``   the viscous + Coulomb baseline
``fit``        the protocol: split, fit, score, select (:func:`fit_record`)
``output``     the result's JSON and plot
=============  ==============================================================
"""

from __future__ import annotations

import importlib

_LAZY = {"DamperRecord": "data", "read_damper_csv": "data", "fit_record": "fit", "fit_damper": "fit",
         "MODELS": "fit", "write_result_json": "output", "plot_fit": "output"}

__all__ = sorted(_LAZY)


def __getattr__(name: str):
    if name in _LAZY:
        return getattr(importlib.import_module(f"{__name__}.{_LAZY[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

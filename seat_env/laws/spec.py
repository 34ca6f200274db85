"""Building a law's parameter vector from the model preset and its settings.

:func:`make_law` is the one place a law is configured; every setting comes from
the model preset ``params`` (never from the plant a law is simulated on) and the
keyword arguments. The result, :class:`LawSpec`, is what the closed loop
(:func:`seat_env.control.law_u`, through :mod:`seat_env.simulate`) and the agents
run; it answers ``law(params)`` and ``law_state_size()`` as the paper's
:class:`seat_env.simulate.Controller` does.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..excitation import PAPER_BAND_HZ
from . import comfort, lqg, mpc
from .arpredict import fit_ar
from .layout import LAW, LAW_ADD, LAW_HYBRID, LAW_LQG, LAW_MPC, LAW_SH_ADD, LP_BODY, LP_CODE, LP_U_MAX, LP_U_MIN

#: The load the model-based laws are designed for when none is given: the middle of
#: the env's load range (the controllers are not told the load).
DESIGN_LOAD_KG = 72.5

#: Defaults of the model-predictive controller (docs/results/front.md).
MPC_DEFAULTS = {"horizon_s": 0.2, "n_sub": 2, "first_s": 0.01, "levels": (0.0, 2.5, 10.0), "ar_order": 32,
                "w_x": 1e9}

KINDS = ("add", "sh-add", "groundhook", "hybrid", "lqg", "mpc")


@dataclass(frozen=True)
class LawSpec:
    """A configured law: its parameter vector, the length of its state, and the
    settings it was built from (for the sidecar and the tables)."""

    kind: str
    params: np.ndarray = field(repr=False, compare=False)
    state_size: int
    settings: dict[str, Any] = field(default_factory=dict)

    def law(self, params=None) -> np.ndarray:
        """The law's parameter vector (:data:`seat_env.laws.layout.LAW`); built from the
        model preset, so the plant ``params`` it runs on change nothing."""
        return self.params

    def law_state_size(self) -> int:
        """Slots of the state the law carries (:func:`seat_env.control.law_state_size`)."""
        return self.state_size


def _head(code: int, params, n: int) -> np.ndarray:
    Lp = np.zeros(max(n, LAW.size))
    Lp[LP_CODE], Lp[LP_U_MIN], Lp[LP_U_MAX] = code, params.u_min, params.u_max
    return Lp


def make_law(kind: str, params, control_hz: float = 100.0, band_hz=PAPER_BAND_HZ, **s) -> LawSpec:
    """A law of ``kind`` with settings ``s`` (see each law's module and docs/results/front.md):

    - ``add``: ``u_on`` (V) or ``gain`` (V s^2/m, the proportional form);
    - ``sh-add``: ``u_on`` (V), ``f_cross`` (Hz);
    - ``groundhook``: ``gain`` (V s/m); ``hybrid``: ``gain``, ``alpha`` (sky-hook share);
    - ``lqg``: ``q_x`` (stroke weight), ``r_f`` (force weight), ``design_load_kg``;
    - ``mpc``: ``x_bound`` (m), ``horizon_s``, ``n_sub``, ``first_s``, ``levels`` (V),
      ``ar_order``, ``w_x``, ``design_load_kg``.
    """
    dt = 1.0 / control_hz
    load = float(s.get("design_load_kg", DESIGN_LOAD_KG))
    if kind == "add":
        Lp = _head(LAW_ADD, params, comfort.NP_COMFORT)
        Lp[comfort.ADD_U_ON] = float(s.get("u_on", params.u_max))
        Lp[comfort.ADD_GAIN] = float(s.get("gain", 0.0))
        return LawSpec(kind, Lp, 0, {k: float(s[k]) for k in ("u_on", "gain") if k in s})
    if kind == "sh-add":
        Lp = _head(LAW_SH_ADD, params, comfort.NP_COMFORT)
        Lp[comfort.SHADD_U_ON] = float(s.get("u_on", params.u_max))
        Lp[comfort.SHADD_ALPHA] = 2.0 * math.pi * float(s.get("f_cross", 2.0))
        return LawSpec(kind, Lp, 0, {"u_on": float(Lp[comfort.SHADD_U_ON]), "f_cross": float(s.get("f_cross", 2.0))})
    if kind in ("groundhook", "hybrid"):
        Lp = _head(LAW_HYBRID, params, comfort.NP_COMFORT)
        alpha = 0.0 if kind == "groundhook" else float(s.get("alpha", 0.5))
        Lp[comfort.HYB_GAIN] = float(s.get("gain", params.g_sky))
        Lp[comfort.HYB_ALPHA] = alpha
        out = {"gain": float(Lp[comfort.HYB_GAIN])} | ({} if kind == "groundhook" else {"alpha": alpha})
        return LawSpec(kind, Lp, 0, out)
    if kind == "lqg":
        q_x, r_f = float(s.get("q_x", 1.0)), float(s.get("r_f", 1e-3))
        Lp = _head(LAW_LQG, params, lqg.NP_LQG)
        Lp[LP_BODY:] = lqg.pack(params, load, q_x, r_f, dt, band_hz)[LP_BODY:]
        return LawSpec(kind, Lp, lqg.NS_LQG, {"q_x": q_x, "r_f": r_f, "design_load_kg": load})
    if kind == "mpc":
        o = {**MPC_DEFAULTS, **{k: v for k, v in s.items() if k in MPC_DEFAULTS}}
        x_bound = float(s.get("x_bound", params.x_stop))
        H = int(round(o["horizon_s"] / dt))
        n_first = max(1, int(round(o["first_s"] / dt)))
        Lp = _head(LAW_MPC, params, mpc.NP_MPC)
        body = mpc.pack(params, load, H, int(o["n_sub"]), n_first, x_bound, float(o["w_x"]), o["levels"],
                        fit_ar(int(o["ar_order"]), control_hz, band_hz), dt)
        Lp[LP_BODY:] = body[LP_BODY:]
        return LawSpec(kind, Lp, mpc.NS_MPC, {"x_bound": x_bound, "design_load_kg": load,
                                              **{k: (list(v) if isinstance(v, tuple) else v) for k, v in o.items()}})
    raise ValueError(f"unknown law {kind!r} (known: {', '.join(KINDS)})")

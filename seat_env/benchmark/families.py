"""The causal controller families of ``seat-env benchmark controllers`` and the
settings each is swept over, every setting taken from the model preset.

=============  ==============================================  =====================================
family         law                                             swept
=============  ==============================================  =====================================
constant       passive, ``u`` V                                41 voltages over the driver's range
skyhook        the paper's eqs. (6)-(7)                        25 gains, 5 .. 5000 V s/m
guard          stroke guard on 0 V                             13 thresholds, 2 .. 14 mm
guard+skyhook  stroke guard on the preset's sky-hook           13 thresholds, 2 .. 14 mm
add            ADD (Savaresi 2005), two-state / proportional   6 on-voltages, 4 gains
sh-add         mixed SH-ADD (Savaresi & Spelta 2007)           3 crossovers x 4 on-voltages
groundhook     groundhook, the base as the "ground" body       6 gains, 20 .. 2000 V s/m
hybrid         hybrid sky/groundhook (Ahmadian)                3 shares x 5 gains
lqg            clipped-optimal LQG (Dyke et al. 1996)          7 stroke weights, 0.01 .. 10
mpc            causal sampled MPC on the nominal model         8 stroke bounds, 4 .. 12 mm
=============  ==============================================  =====================================

The **classical front** is constant + sky-hook (the paper's controllers), the
**guard front** the two guards, and the **envelope** -- the strongest causal front --
every family together. Equations and sources: ``docs/results/front.md``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..laws.spec import LawSpec, make_law
from ..simulate import Controller

CLASSICAL = ("constant", "skyhook")
GUARDS = ("guard", "guard+skyhook")
COMFORT = ("add", "sh-add", "groundhook", "hybrid")
MODEL_BASED = ("lqg", "mpc")
FAMILIES = CLASSICAL + GUARDS + COMFORT + MODEL_BASED
#: The fronts a controller is judged against: name -> families in it.
FRONTS = {"envelope": FAMILIES, "classical": CLASSICAL, "guard": GUARDS, "add": ("add",), "sh-add": ("sh-add",),
          "groundhook": ("groundhook",), "hybrid": ("hybrid",), "lqg": ("lqg",), "mpc": ("mpc",)}


@dataclass(frozen=True)
class Entry:
    """One swept controller: its family, a short label of its setting, the settings
    themselves and the law to run (a paper law or one of :mod:`seat_env.laws`)."""

    family: str
    label: str
    setting: dict[str, Any]
    law: Controller | LawSpec


def _classic(params) -> list[Entry]:
    lo, hi, g0 = params.u_min, params.u_max, params.g_sky
    lim = dict(u_min=lo, u_max=hi)
    out = [Entry("constant", f"{u:g} V", {"u": float(u)}, Controller("constant", u=float(u), **lim))
           for u in np.linspace(lo, hi, 41)]
    out += [Entry("skyhook", f"g {g:.4g}", {"g_sky": float(g)}, Controller("skyhook", g_sky=float(g), **lim))
            for g in np.geomspace(5.0, 5000.0, 25)]
    for x in np.linspace(0.002, 0.014, 13):
        for fam, on_sky in (("guard", False), ("guard+skyhook", True)):
            c = Controller("guard", x_guard=float(x), guard_on_skyhook=on_sky, g_sky=g0, **lim)
            out.append(Entry(fam, f"{x * 1e3:.0f} mm", {"x_guard": float(x)}, c))
    return out


def _comfort(params, control_hz: float, band_hz) -> list[Entry]:
    kw = dict(control_hz=control_hz, band_hz=band_hz)
    out = [Entry("add", f"on {u:g} V", {"u_on": u}, make_law("add", params, u_on=u, **kw))
           for u in (0.25, 0.5, 1.0, 2.0, 4.0, 10.0)]
    out += [Entry("add", f"{g:g}|a|", {"gain": g}, make_law("add", params, gain=g, **kw)) for g in (0.1, 0.3, 1.0, 3.0)]
    out += [Entry("sh-add", f"{f:g} Hz, {u:g} V", {"f_cross": f, "u_on": u},
                  make_law("sh-add", params, f_cross=f, u_on=u, **kw)) for f in (1.0, 2.0, 5.0) for u in (0.5, 1.0, 3.0, 10.0)]
    out += [Entry("groundhook", f"g {g:.3g}", {"gain": float(g)}, make_law("groundhook", params, gain=float(g), **kw))
            for g in np.geomspace(20.0, 2000.0, 6)]
    out += [Entry("hybrid", f"a {a:g}, g {g:.3g}", {"alpha": a, "gain": float(g)},
                  make_law("hybrid", params, alpha=a, gain=float(g), **kw))
            for a in (0.25, 0.5, 0.75) for g in np.geomspace(50.0, 2000.0, 5)]
    return out


def _model_based(params, control_hz: float, band_hz) -> list[Entry]:
    kw = dict(control_hz=control_hz, band_hz=band_hz)
    out = [Entry("lqg", f"q {q:.3g}", {"q_x": float(q)}, make_law("lqg", params, q_x=float(q), **kw))
           for q in np.geomspace(0.01, 10.0, 7)]
    out += [Entry("mpc", f"{x * 1e3:g} mm", {"x_bound": x}, make_law("mpc", params, x_bound=x, **kw))
            for x in (0.004, 0.005, 0.006, 0.007, 0.008, 0.009, 0.010, 0.012)]
    return out


def causal_sweep(params, control_hz: float = 100.0, band_hz=(0.5, 10.0), families=FAMILIES) -> list[Entry]:
    """Every swept controller of ``families``, built from the model preset ``params``
    (only the groups that hold one of ``families`` are built: the model-based laws
    solve their designs and fit the AR predictor when they are made)."""
    unknown = set(families) - set(FAMILIES)
    if unknown:
        raise ValueError(f"unknown controller families {sorted(unknown)} (known: {', '.join(FAMILIES)})")
    groups = ((CLASSICAL + GUARDS, lambda: _classic(params)), (COMFORT, lambda: _comfort(params, control_hz, band_hz)),
              (MODEL_BASED, lambda: _model_based(params, control_hz, band_hz)))
    entries = [e for names, build in groups if set(names) & set(families) for e in build()]
    return [e for e in entries if e.family in families]

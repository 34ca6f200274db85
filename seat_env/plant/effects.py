"""The catalogue of optional plant effects: what the nominal rigid-mass model
lacks and a real seat on a real stand may have. Each effect is a few fields of
:class:`~seat_env.params.PlantParams`, off by default, computed by the same
kernel the env uses (:mod:`seat_env.plant.kernel`).

=================  =====================================================================
effect             physics (kernel)
=================  =====================================================================
human_body         a share ``body_mass_ratio`` of the load is a body mass on a spring and
                   damper (natural frequency ``body_f_hz``, damping ratio ``body_zeta``)
                   attached to the seat, the rest moves rigidly with it (a one-mass
                   fore-aft apparent-mass model; ``body2_*`` adds a second mode,
                   off at its typical ``body2_mass_ratio`` = 0)
control_delay      transport delay ``delay_s`` between the commanded voltage and the
                   damper driver's input (sensing, computing, bus), on top of eq. (5);
                   ``driver_tau_s`` adds a first-order lag of the driver (its bandwidth)
stiction           Stribeck breakaway in the guides: the sliding friction rises by
                   ``f_stiction * exp(-(v / v_stribeck)^2)`` near standstill
free_play          clearance ``free_play_m`` (total) in the damper's mounting: across it
                   the damper carries no force; in contact a stiff joint (1e6 N/m, or
                   ``k_mount`` when that is finite)
mount_compliance   the damper acts through rubber bushings: a spring ``k_mount`` (with
                   ``c_mount`` in parallel) in series with the damper; the piston is
                   massless, so its velocity follows from the force balance
=================  =====================================================================
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping

from ..errors import InputError
from ..params import PlantParams


@dataclass(frozen=True)
class EffectParam:
    key: str
    unit: str
    low: float
    high: float
    typical: float
    doc: str


@dataclass(frozen=True)
class Effect:
    name: str
    doc: str
    source: str
    params: tuple[EffectParam, ...]
    #: the keys the diagnosis fits (the rest keep their typical value)
    fit_keys: tuple[str, ...]
    #: further forms of the effect the diagnosis may fit: form name -> its fit keys
    #: (the default form, ``fit_keys``, is called ``template``)
    forms: Mapping[str, tuple[str, ...]] = field(default_factory=dict)

    def keys(self) -> tuple[str, ...]:
        return tuple(p.key for p in self.params)

    def bounds(self, keys: tuple[str, ...] | None = None) -> list[tuple[float, float]]:
        by = {p.key: p for p in self.params}
        return [(by[k].low, by[k].high) for k in (keys or self.fit_keys)]

    def typical(self) -> dict[str, float]:
        return {p.key: p.typical for p in self.params}

    def param(self, key: str) -> EffectParam:
        for p in self.params:
            if p.key == key:
                return p
        raise KeyError(key)


EFFECTS: dict[str, Effect] = {
    "human_body": Effect(
        "human_body",
        "the load is a seated person: part of its mass moves through a compliant body",
        "fore-aft apparent mass of seated people: resonances near 1-1.5 Hz and 2-4 Hz "
        "(Fairley & Griffin 1990; Mansfield & Lundstroem 1999; ISO 5982:2019)",
        (EffectParam("body_mass_ratio", "-", 0.2, 0.85, 0.5, "share of the load in the body mass"),
         EffectParam("body_f_hz", "Hz", 1.0, 6.0, 2.5, "body mode's natural frequency on a rigid seat"),
         EffectParam("body_zeta", "-", 0.1, 0.7, 0.35, "body mode's damping ratio"),
         EffectParam("body2_mass_ratio", "-", 0.0, 0.5, 0.0, "share of the load in a second body mass "
                                                            "(0: one mode)"),
         EffectParam("body2_f_hz", "Hz", 2.0, 12.0, 8.0, "second mode's natural frequency"),
         EffectParam("body2_zeta", "-", 0.1, 0.7, 0.3, "second mode's damping ratio")),
        ("body_mass_ratio", "body_f_hz", "body_zeta"),
        {"two_mode": ("body_mass_ratio", "body_f_hz", "body_zeta", "body2_mass_ratio", "body2_f_hz",
                      "body2_zeta")},
    ),
    "control_delay": Effect(
        "control_delay",
        "transport delay between the commanded voltage and the damper driver",
        "sensor filtering, controller cycle and driver latency of semi-active seats: "
        "5-80 ms (e.g. Choi & Han 2007; MR driver datasheets)",
        (EffectParam("delay_s", "s", 0.01, 0.12, 0.03, "transport delay (below ~10 ms it is within "
                                                         "the noise of 40-60 s runs)"),
         EffectParam("driver_tau_s", "s", 0.0, 0.15, 0.0, "first-order lag of the driver on the command "
                                                          "(0: none), before eq. (5)'s current lag")),
        ("delay_s",),
        {"lag": ("delay_s", "driver_tau_s")},
    ),
    "stiction": Effect(
        "stiction",
        "breakaway friction in the guides above the sliding level (Stribeck)",
        "linear-guide friction with a Stribeck rise at low speed (Armstrong-Helouvry 1991)",
        (EffectParam("f_stiction", "N", 20.0, 150.0, 60.0, "breakaway force above f_coulomb"),
         EffectParam("v_stribeck", "m/s", 0.01, 0.03, 0.015, "Stribeck velocity (at least v_friction: "
                                                             "a narrower bump is flattened by the tanh)")),
        ("f_stiction", "v_stribeck"),
    ),
    "free_play": Effect(
        "free_play",
        "clearance (backlash) in the damper's mounting",
        "worn or loose eye bushings and pins of damper mounts: 0.2-5 mm total clearance",
        (EffectParam("free_play_m", "m", 0.0002, 0.006, 0.002, "total clearance"),
         EffectParam("free_play_hold", "-", 0.0, 1.0, 0.0, "inside the clearance the piston relaxes "
                                                          "under its own force (0) or its seal holds it "
                                                          "where the last contact left it (1)")),
        ("free_play_m",),
        {"piston": ("free_play_m", "free_play_hold")},
    ),
    "mount_compliance": Effect(
        "mount_compliance",
        "the damper is mounted through compliant rubber bushings",
        "rubber eye bushings of small dampers: 1e4-3e5 N/m (e.g. Spencer et al. 1997 report "
        "a compliant accumulator/mount term; bushing catalogues)",
        (EffectParam("k_mount", "N/m", 1.0e4, 3.0e5, 5.0e4, "bushing stiffness in series"),
         EffectParam("c_mount", "N s/m", 0.0, 300.0, 50.0, "bushing damping, parallel to k_mount")),
        ("k_mount", "c_mount"),
    ),
}

def apply_effects(params: PlantParams, effects: Mapping[str, Mapping[str, Any]] | None) -> PlantParams:
    """``params`` with the given effects switched on.

    ``effects`` maps an effect name to its parameters, e.g.
    ``{"control_delay": {"delay_s": 0.04}}``; keys not given take the effect's
    typical value; an empty mapping switches the effect on at typical values."""
    if not effects:
        return params
    if not isinstance(effects, Mapping):
        raise InputError("effects must be a mapping of effect name to its parameters")
    changes: dict[str, float] = {}
    for name, values in effects.items():
        if name not in EFFECTS:
            raise InputError(f"unknown effect {name!r} (known: {', '.join(EFFECTS)})")
        eff = EFFECTS[name]
        values = dict(values or {})
        unknown = sorted(set(values) - set(eff.keys()))
        if unknown:
            raise InputError(f"effect {name!r} has no parameter {unknown[0]!r} "
                             f"(it has: {', '.join(eff.keys())})")
        for p in eff.params:
            val = values.get(p.key, p.typical)
            try:
                changes[p.key] = float(val)
            except (TypeError, ValueError):
                raise InputError(f"effect {name!r}: {p.key} must be a number, got {val!r}") from None
    return params.replace(**changes)


def parse_effect_spec(text: str) -> tuple[str, dict[str, float]]:
    """``NAME:key=value,...`` (or just ``NAME``) as given to ``--effect``."""
    name, _, rest = text.partition(":")
    name = name.strip()
    if name not in EFFECTS:
        raise InputError(f"--effect {text!r}: unknown effect {name!r} (known: {', '.join(EFFECTS)})")
    values: dict[str, float] = {}
    for item in filter(None, (s.strip() for s in rest.split(","))):
        key, eq, val = item.partition("=")
        if not eq:
            raise InputError(f"--effect {text!r}: expected key=value, got {item!r}")
        try:
            values[key.strip()] = float(val)
        except ValueError:
            raise InputError(f"--effect {text!r}: {key.strip()} must be a number, got {val!r}") from None
    return name, values

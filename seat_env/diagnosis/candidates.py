"""What the diagnosis may add to the nominal model: the candidates and their
parameter spaces.

Two kinds, kept apart in every answer (spec ``diagnosis.md``, "Compound
verdicts"):

* ``effect``: an unmodelled effect of :mod:`seat_env.plant.effects`, in its
  template form (the catalogue's ``fit_keys``) or a further natural form
  (``Effect.forms``: the second body mode, what the piston does inside a free
  play); the effect's other keys keep their typical value;
* ``calibration``: a nominal value the paper does not give, refitted
  (:data:`CALIBRATION_KEYS`): "the value is wrong", not "something is
  missing".

A *model* is a tuple of candidates (at most one form per effect); its
:class:`Space` maps the unit box of all their parameters to a plant.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ..errors import InputError
from ..params import PlantParams
from ..plant.effects import EFFECTS, apply_effects

TEMPLATE = "template"

#: Nominal keys the paper leaves out (spec ``plant-model.md``: they were calibrated, not measured),
#: with the factor range a refit may move them by, as (low, high) multiples of the nominal value.
#: The ranges span the spread between the spec's starting values and the calibration
#: (k_spring 1950 vs 450 N/m, c_friction 130 vs 569 N s/m, f_coulomb 37.9 vs 27.3 N, m_frame
#: 33.7 vs 30.6 kg, x_stop 12.1 vs 12.5 mm), widened to what a rebuilt or different seat of the
#: same kind may have: stops 0.6-1.8 x (travel of seats of this class, 10-25 mm per side),
#: the stops' stiffness a decade either way (rubber buffers), the spring 0.25-4 x, the
#: friction 0.25-4 x, the frame mass 0.7-1.5 x (a frame is weighed to better than that).
CALIBRATION_KEYS: dict[str, tuple[float, float, str]] = {
    "x_stop": (0.6, 1.8, "free travel to either limit stop, m"),
    "k_stop": (0.1, 10.0, "limit-stop stiffness, N/m"),
    "k_spring": (0.25, 4.0, "both springs together, N/m"),
    "f_coulomb": (0.25, 4.0, "sliding friction in the guides, N"),
    "c_friction": (0.25, 4.0, "viscous friction in the guides, N s/m"),
    "m_frame": (0.7, 1.5, "moving frame mass, kg"),
}
#: Highest total share of the load a one- or two-mode body may take (PlantParams needs < 1).
MAX_BODY_SHARE = 0.95


@dataclass(frozen=True)
class Candidate:
    kind: str                  # "effect" or "calibration"
    name: str                  # effect name, or the calibrated spec key
    form: str                  # TEMPLATE, a form of Effect.forms, or "value" for a calibration
    keys: tuple
    lo: tuple
    hi: tuple

    @property
    def label(self) -> str:
        """Unique name in the ranking: ``effect``, ``effect/form`` or the calibrated key."""
        return self.name if self.form in (TEMPLATE, "value") else f"{self.name}/{self.form}"

    @property
    def n(self) -> int:
        return len(self.keys)


def effect_candidate(name: str, form: str = TEMPLATE) -> Candidate:
    if name not in EFFECTS:
        raise InputError(f"unknown effect {name!r} (known: {', '.join(EFFECTS)})")
    eff = EFFECTS[name]
    if form == TEMPLATE:
        keys = tuple(eff.fit_keys)
    elif form in eff.forms:
        keys = tuple(eff.forms[form])
    else:
        raise InputError(f"effect {name!r} has no form {form!r} (forms: {', '.join((TEMPLATE,) + tuple(eff.forms))})")
    b = eff.bounds(keys)
    return Candidate("effect", name, form, keys, tuple(x[0] for x in b), tuple(x[1] for x in b))


def calibration_candidate(key: str, nominal: PlantParams) -> Candidate:
    if key not in CALIBRATION_KEYS:
        raise InputError(f"{key!r} is not a calibration candidate (known: {', '.join(CALIBRATION_KEYS)})")
    lo, hi, _ = CALIBRATION_KEYS[key]
    v = float(getattr(nominal, key))
    if v <= 0.0:
        raise InputError(f"calibration candidate {key!r}: the nominal value is {v:g}; a relative refit needs > 0")
    return Candidate("calibration", key, "value", (key,), (lo * v,), (hi * v,))


def forms_of(c: Candidate) -> list[Candidate]:
    """The other forms of an effect candidate (none for a calibration)."""
    if c.kind != "effect":
        return []
    names = (TEMPLATE,) + tuple(EFFECTS[c.name].forms)
    return [effect_candidate(c.name, f) for f in names if f != c.form]


def single_candidates(nominal: PlantParams, effects: Sequence[str] | None = None,
                      calibrations: Sequence[str] | None = None) -> list[Candidate]:
    """Every effect in its template form and every calibration key (defaults: all)."""
    eff = list(EFFECTS) if effects is None else list(effects)
    cal = list(CALIBRATION_KEYS) if calibrations is None else list(calibrations)
    if not eff and not cal:
        raise InputError("no candidates to try")
    return [effect_candidate(e) for e in eff] + [calibration_candidate(k, nominal) for k in cal]


def neutral_values(c: Candidate, nominal: PlantParams) -> dict[str, float]:
    """A candidate's values that change nothing (or least): a calibration key's nominal
    value, an effect's typical values (its added forms' extra keys off), clipped to range."""
    if c.kind == "calibration":
        return {k: float(getattr(nominal, k)) for k in c.keys}
    eff = EFFECTS[c.name]
    return {k: min(max(eff.param(k).typical, lo), hi) for k, lo, hi in zip(c.keys, c.lo, c.hi)}


def apply_values(nominal: PlantParams, model: Sequence[Candidate], values: dict[str, float]) -> PlantParams:
    """The nominal plant with the model's calibrated values and effects set to ``values``."""
    cal = {k: values[k] for c in model if c.kind == "calibration" for k in c.keys}
    base = nominal.replace(**cal) if cal else nominal
    effects = {}
    for c in model:
        if c.kind == "effect":
            if c.name in effects:
                raise InputError(f"a model holds effect {c.name!r} twice")
            effects[c.name] = {k: values[k] for k in c.keys}
    if "human_body" in effects:
        hb = effects["human_body"]
        share = hb.get("body_mass_ratio", 0.0) + hb.get("body2_mass_ratio", 0.0)
        if share > MAX_BODY_SHARE:
            for k in ("body_mass_ratio", "body2_mass_ratio"):
                if k in hb:
                    hb[k] *= MAX_BODY_SHARE / share
    return apply_effects(base, effects)


@dataclass(frozen=True)
class Space:
    """The unit box of a model's parameters (log scale for ranges of a decade or more)."""

    model: tuple
    keys: tuple
    lo: np.ndarray
    hi: np.ndarray
    log: np.ndarray

    @classmethod
    def of(cls, model: Sequence[Candidate] | Candidate | str) -> "Space":
        if isinstance(model, str):
            model = (effect_candidate(model),)
        elif isinstance(model, Candidate):
            model = (model,)
        model = tuple(model)
        keys = tuple(k for c in model for k in c.keys)
        if len(set(keys)) != len(keys):
            raise InputError(f"a model fits a parameter twice: {keys}")
        lo = np.array([v for c in model for v in c.lo], dtype=float)
        hi = np.array([v for c in model for v in c.hi], dtype=float)
        log = (lo > 0) & (hi / np.where(lo > 0, lo, 1.0) >= 10.0)
        return cls(model, keys, lo, hi, log)

    @property
    def n(self) -> int:
        return len(self.keys)

    def phys(self, x: np.ndarray) -> np.ndarray:
        x = np.clip(np.asarray(x, dtype=float), 0.0, 1.0)
        out = self.lo + x * (self.hi - self.lo)
        for j in range(self.n):
            if self.log[j]:
                out[j] = self.lo[j] * (self.hi[j] / self.lo[j]) ** x[j]
        return out

    def dphys(self, x: np.ndarray) -> np.ndarray:
        """d(physical)/d(unit) at ``x``."""
        p = self.phys(x)
        out = self.hi - self.lo
        for j in range(self.n):
            if self.log[j]:
                out[j] = p[j] * math.log(self.hi[j] / self.lo[j])
        return out

    def unit(self, values: dict) -> np.ndarray:
        out = np.empty(self.n)
        for j, k in enumerate(self.keys):
            v = float(values[k])
            if self.log[j]:
                out[j] = math.log(max(v, 1e-300) / self.lo[j]) / math.log(self.hi[j] / self.lo[j])
            else:
                out[j] = (v - self.lo[j]) / (self.hi[j] - self.lo[j])
        return np.clip(out, 0.0, 1.0)

    def values(self, x: np.ndarray) -> dict[str, float]:
        return {k: float(v) for k, v in zip(self.keys, self.phys(x))}

    def params(self, nominal: PlantParams, x: np.ndarray) -> PlantParams:
        return apply_values(nominal, self.model, self.values(x))

    def split(self, values: dict) -> list[dict]:
        """``values`` per candidate of the model, in order."""
        return [{k: values[k] for k in c.keys} for c in self.model]

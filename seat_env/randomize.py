"""Domain randomisation: plant parameters drawn per episode from configured distributions.

A spec maps a key to a distribution. Keys are ``EFFECT.param`` (an effect of
:mod:`seat_env.plant.effects`, switched on in every episode with its other
parameters at the env's or the catalogue's typical values) or a nominal field of
:class:`~seat_env.params.PlantParams` (``x_stop``, ``k_stop``, ``f_coulomb``...).
A distribution is

- ``[low, high]``: uniform; *absolute* for effect parameters, *relative* (a factor
  on the preset's value) for nominal fields, e.g. ``x_stop: [0.9, 1.4]``;
- ``{dist: uniform|loguniform|normal, low, high, mean, std, relative}``: uniform
  and log-uniform over ``[low, high]``; normal with ``mean`` and ``std``, clipped
  to ``[low, high]`` when given; ``relative`` defaults as above.

The nested form ``{control_delay: {delay_s: [0.0, 0.08]}}`` (what ``--set
env.randomize.control_delay.delay_s=[0,0.08]`` gives) means the same as the flat
one. Draws come from the env's seeded generator in the spec's order, so the same
seed gives the same draws in the single and the vector env.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any, Mapping

import numpy as np

from .errors import InputError
from .params import MAX_DELAY_S, PlantParams
from .plant.effects import EFFECTS, apply_effects

DISTS = ("uniform", "loguniform", "normal")
#: Nominal fields that are settings of the driver or the controller, not of the plant.
FIXED = ("u_min", "u_max", "g_sky")


@dataclass(frozen=True)
class Draw:
    key: str
    effect: str | None
    field: str
    dist: str
    low: float
    high: float
    mean: float
    std: float
    relative: bool

    def sample(self, rng: np.random.Generator) -> float:
        if self.dist == "uniform":
            return float(rng.uniform(self.low, self.high))
        if self.dist == "loguniform":
            return float(math.exp(rng.uniform(math.log(self.low), math.log(self.high))))
        return float(np.clip(rng.normal(self.mean, self.std), self.low, self.high))

    def upper(self, nominal: float) -> float:
        hi = self.high if math.isfinite(self.high) else math.inf
        return hi * nominal if self.relative else hi


def _plant_fields() -> tuple[str, ...]:
    return tuple(f.name for f in fields(PlantParams))


def flatten_spec(spec: Mapping[str, Any]) -> dict[str, Any]:
    """The spec with every nested ``{EFFECT: {param: ...}}`` as ``EFFECT.param`` keys.
    A later entry of the same key overrides an earlier one (a ``--set`` over the
    config's own entry); two ``{dist: ...}`` mappings merge, so that
    ``--set env.randomize.mount_compliance.k_mount.high=1e5`` changes the bound only."""
    flat: dict[str, Any] = {}

    def put(key: str, value: Any) -> None:
        old = flat.get(key)
        flat[key] = {**old, **value} if isinstance(old, Mapping) and isinstance(value, Mapping) else value

    for key, value in spec.items():
        key = str(key)
        if key in EFFECTS and isinstance(value, Mapping) and set(value) <= set(EFFECTS[key].keys()):
            for sub, v in value.items():
                put(f"{key}.{sub}", v)
        else:
            put(key, value)
    return flat


def _number(value: Any, what: str) -> float:
    if isinstance(value, bool):
        raise InputError(f"randomize: {what} must be a number, got {value!r}")
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(f"randomize: {what} must be a number, got {value!r}") from None
    if v != v:
        raise InputError(f"randomize: {what} is NaN")
    return v


def _parse_one(key: str, value: Any) -> Draw:
    effect, _, name = key.rpartition(".")
    if effect:
        if effect not in EFFECTS:
            raise InputError(f"randomize: unknown effect {effect!r} in {key!r} (known: {', '.join(EFFECTS)})")
        if name not in EFFECTS[effect].keys():
            raise InputError(f"randomize: effect {effect!r} has no parameter {name!r} "
                             f"(it has: {', '.join(EFFECTS[effect].keys())})")
    elif name in FIXED or name not in _plant_fields():
        known = [f for f in _plant_fields() if f not in FIXED]
        raise InputError(f"randomize: {key!r} is neither EFFECT.param nor a plant field "
                         f"({', '.join(known[:12])}, ...)")
    if isinstance(value, Mapping):
        unknown = sorted(set(value) - {"dist", "low", "high", "mean", "std", "relative"})
        if unknown:
            raise InputError(f"randomize: {key}: unknown entry {unknown[0]!r} "
                             "(dist, low, high, mean, std, relative)")
        opts = dict(value)
    elif isinstance(value, (list, tuple)) and len(value) == 2:
        opts = {"dist": "uniform", "low": value[0], "high": value[1]}
    else:
        raise InputError(f"randomize: {key}: expected [low, high] or {{dist: ..., ...}}, got {value!r}")
    dist = opts.get("dist", "uniform")
    if dist not in DISTS:
        raise InputError(f"randomize: {key}: unknown distribution {dist!r} (use {', '.join(DISTS)})")
    relative = opts.get("relative", not effect)
    if not isinstance(relative, bool):
        raise InputError(f"randomize: {key}: relative must be true or false, got {relative!r}")
    lo = _number(opts.get("low", -math.inf), f"{key}.low")
    hi = _number(opts.get("high", math.inf), f"{key}.high")
    mean = std = 0.0
    if dist == "normal":
        if "mean" not in opts or "std" not in opts:
            raise InputError(f"randomize: {key}: a normal distribution needs mean and std")
        mean, std = _number(opts["mean"], f"{key}.mean"), _number(opts["std"], f"{key}.std")
        if not (math.isfinite(mean) and math.isfinite(std) and std >= 0):
            raise InputError(f"randomize: {key}: mean must be finite and std >= 0")
    elif not (math.isfinite(lo) and math.isfinite(hi)):
        raise InputError(f"randomize: {key}: a {dist} distribution needs finite low and high")
    if not lo <= hi:
        raise InputError(f"randomize: {key}: low ({lo}) is above high ({hi})")
    if dist == "loguniform" and lo <= 0:
        raise InputError(f"randomize: {key}: a log-uniform distribution needs low > 0")
    return Draw(key, effect or None, name, dist, lo, hi, mean, std, relative)


class Randomization:
    """A parsed spec; :meth:`draw` gives one episode's values, :meth:`plant` its plant."""

    def __init__(self, spec: Mapping[str, Any] | None, base: PlantParams, effects: Mapping | None = None):
        if spec is not None and not isinstance(spec, Mapping):
            raise InputError(f"randomize must be a mapping of parameter to distribution, got {spec!r}")
        self.draws = tuple(_parse_one(k, v) for k, v in flatten_spec(spec or {}).items())
        self.base = base
        self.effects = {k: dict(v or {}) for k, v in (effects or {}).items()}
        for d in self.draws:  # every value the spec can give must make a valid plant
            for bound in (d.low, d.high) + ((d.mean,) if d.dist == "normal" else ()):
                if math.isfinite(bound):
                    self.plant({d.key: bound * (getattr(base, d.field) if d.relative else 1.0)})

    def __bool__(self) -> bool:
        return bool(self.draws)

    def keys(self) -> tuple[str, ...]:
        return tuple(d.key for d in self.draws)

    def draw(self, rng: np.random.Generator) -> dict[str, float]:
        """One episode's values (absolute, in the parameters' SI units)."""
        out = {}
        for d in self.draws:
            v = d.sample(rng)
            out[d.key] = v * getattr(self.base, d.field) if d.relative else v
        return out

    def plant(self, values: Mapping[str, float]) -> PlantParams:
        """The base plant with ``values`` (from :meth:`draw`) applied."""
        effects = {k: dict(v) for k, v in self.effects.items()}
        nominal = {}
        for d in self.draws:
            if d.key not in values:
                continue
            if d.effect:
                effects.setdefault(d.effect, {})[d.field] = values[d.key]
            else:
                nominal[d.field] = values[d.key]
        try:
            return apply_effects(self.base.replace(**nominal), effects)
        except InputError as exc:
            raise InputError(f"randomize: {exc}") from None

    def max_delay_s(self, plant: PlantParams) -> float:
        """The longest control delay a draw can give (sizes the delay line), s."""
        ds = [d for d in self.draws if d.field == "delay_s"]
        if not ds:
            return plant.delay_s
        return min(MAX_DELAY_S, max(d.upper(self.base.delay_s) for d in ds))

"""The benchmark's draws: a case's kind and run settings, and each part over its documented range
(see the package docstring)."""

from __future__ import annotations

import math

import numpy as np

from ...params import PlantParams

KINDS = ("effect", "calibration", "sensor", "compound", "none")
#: Share of each kind among the draws.
KIND_SHARE = {"effect": 0.25, "calibration": 0.15, "sensor": 0.25, "compound": 0.2, "none": 0.15}
FIT_DESIGN = [("constant", 0.0, 55.0, 1.36), ("skyhook", None, 90.0, 1.02),
              ("skyhook", None, 55.0, 1.91), ("constant", 3.0, 90.0, 1.91)]
HOLD_DESIGN = [("skyhook", None, 90.0, 1.36), ("constant", 1.0, 55.0, 1.02)]
DURATION_S = 30.0
#: Shortest run (s) the diagnosis accepts in a case.
MIN_DURATION_S = 12.0
MIN_EFFECT_DB = 0.08
MIN_FACTOR = 1.25
MAX_DRAWS = 40
SENSOR_CHANNELS = ("a_seat", "a_base", "x_rel")
SENSOR_FAULTS = ("gain", "skew", "highpass", "lowpass")
COMPOUND_PAIRS = (("effect", "effect"), ("effect", "calibration"), ("sensor", "effect"), ("sensor", "calibration"))



def _loguniform(rng, lo: float, hi: float) -> float:
    return float(math.exp(rng.uniform(math.log(lo), math.log(hi))))


def draw_effect(rng, name: str | None = None) -> dict:
    """An effect (the catalogue's fit keys over their documented ranges, a form sometimes)."""
    from ...plant.effects import EFFECTS

    name = name or str(rng.choice(list(EFFECTS)))
    eff = EFFECTS[name]
    keys = list(eff.fit_keys)
    u = rng.uniform()
    if name == "human_body" and u < 0.3:
        keys = list(eff.forms["two_mode"])
    elif name == "free_play" and u < 0.3:
        keys = list(eff.forms["piston"])
    elif name == "control_delay" and u < 0.2:
        keys = list(eff.forms["lag"])
    vals = {}
    for p in (eff.param(k) for k in keys):
        lo, hi = (max(p.low, 0.05), p.high) if p.key == "body2_mass_ratio" else (p.low, p.high)
        vals[p.key] = _loguniform(rng, lo, hi) if lo > 0 and hi / lo >= 10 else float(rng.uniform(lo, hi))
    share = vals.get("body_mass_ratio", 0.0) + vals.get("body2_mass_ratio", 0.0)
    if share > 0.9:
        vals["body2_mass_ratio"] = max(0.0, 0.9 - vals["body_mass_ratio"])
    return {"kind": "effect", "name": name, "params": vals}


def draw_calibration(rng, nominal: PlantParams, key: str | None = None) -> dict:
    from ..candidates import CALIBRATION_KEYS

    key = key or str(rng.choice(list(CALIBRATION_KEYS)))
    lo, hi, _ = CALIBRATION_KEYS[key]
    while True:
        f = _loguniform(rng, lo, hi)
        if max(f, 1.0 / f) >= min(MIN_FACTOR, math.sqrt(hi), 1.0 / math.sqrt(lo)):
            break
    return {"kind": "calibration", "name": key, "params": {key: float(getattr(nominal, key) * f)}, "factor": f}


def draw_sensor(rng, fs: float) -> dict:
    ch = str(rng.choice(SENSOR_CHANNELS))
    fault = str(rng.choice(SENSOR_FAULTS))
    if fault == "gain":
        g = float(rng.uniform(0.80, 0.95) if rng.uniform() < 0.5 else rng.uniform(1.05, 1.20))
        params = {"gain": g}
    elif fault == "skew":
        params = {"skew_s": float(rng.choice([-1.0, 1.0]) * rng.uniform(0.002, 0.012))}
    elif fault == "highpass":
        params = {"highpass_hz": _loguniform(rng, 0.1, 1.5)}
    else:
        params = {"lowpass_hz": min(_loguniform(rng, 15.0, 80.0), 0.35 * fs), "lowpass_order": int(rng.integers(1, 5))}
    return {"kind": "sensor", "name": ch, "fault": fault, "params": params}


def draw_part(rng, kind: str, nominal: PlantParams, fs: float) -> dict:
    if kind == "effect":
        return draw_effect(rng)
    if kind == "calibration":
        return draw_calibration(rng, nominal)
    return draw_sensor(rng, fs)


def draw_case(index: int, seed: int, duration_s: float = DURATION_S) -> dict:
    """Case ``index`` of the benchmark seeded ``seed``: its kind, parts and run settings."""
    rng = np.random.default_rng([seed, index])
    kinds = list(KIND_SHARE)
    kind = str(rng.choice(kinds, p=np.array([KIND_SHARE[k] for k in kinds])))
    fs = float(rng.choice([500.0, 1000.0]))
    return {"index": index, "kind": kind, "fs": fs, "duration_s": float(duration_s),
            "seed": [int(seed), int(index)], "pair": (list(COMPOUND_PAIRS[int(rng.integers(len(COMPOUND_PAIRS)))])
                                                      if kind == "compound" else None)}

"""The diagnosis in words and in rounded numbers (shared by runs and tables)."""

from __future__ import annotations

import math

import numpy as np

from ..params import PlantParams
from .candidates import CALIBRATION_KEYS


# ------------------------------------------------------------------ rounding

def r(x, nd: int = 4):
    if x is None:
        return None
    x = float(x)
    return None if not math.isfinite(x) else round(x, nd)


def rl(a) -> list:
    return [r(v) for v in np.asarray(a, dtype=float)]


def sig(x, n: int = 4):
    if x is None:
        return None
    x = float(x)
    if x == 0 or not math.isfinite(x):
        return x if math.isfinite(x) else None
    return float(f"{x:.{n}g}")


def round_params(p: dict) -> dict:
    return {k: sig(float(v), 5) for k, v in p.items()}


def round_tree(obj):
    if isinstance(obj, dict):
        return {k: round_tree(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [round_tree(v) for v in obj]
    if isinstance(obj, float):
        return r(obj)
    return obj


def crit(c: dict) -> dict:
    return {"tfe": r(c["tfe"]), "s_tx_mm": r(c["s_tx_mm"], 2)}


# ------------------------------------------------------------------ components

def describe(kind: str, name: str, params: dict, form: str = "template", nominal: PlantParams | None = None) -> str:
    p = params
    if kind == "calibration":
        unit = CALIBRATION_KEYS.get(name, (0, 0, ""))[2].rsplit(", ", 1)[-1]
        v = p[name]
        if name == "x_stop":
            txt = f"limit stops at +-{1e3 * v:.1f} mm"
        else:
            txt = f"{name} {v:.3g} {unit}".rstrip()
        if nominal is not None:
            txt += f" (nominal {_fmt_value(name, getattr(nominal, name))}: {v / getattr(nominal, name):.2f} x)"
        return txt
    if name == "control_delay":
        return f"a {1e3 * p['delay_s']:.0f} ms control delay"
    if name == "human_body":
        txt = (f"a seated body ({100 * p['body_mass_ratio']:.0f} % of the load on a {p['body_f_hz']:.1f} Hz mode, "
               f"damping ratio {p['body_zeta']:.2f}")
        if p.get("body2_mass_ratio", 0.0) > 0.0:
            txt += (f"; a second mode of {100 * p['body2_mass_ratio']:.0f} % at {p['body2_f_hz']:.1f} Hz, "
                    f"damping ratio {p['body2_zeta']:.2f}")
        return txt + ")"
    if name == "stiction":
        return f"stiction ({p['f_stiction']:.0f} N breakaway, Stribeck velocity {1e3 * p['v_stribeck']:.1f} mm/s)"
    if name == "free_play":
        txt = f"{1e3 * p['free_play_m']:.2f} mm of free play in the damper mount"
        if "free_play_hold" in p:
            txt += f" (piston held inside it: {p['free_play_hold']:.2f})"
        return txt
    if name == "mount_compliance":
        return f"compliant damper mounts (k {p['k_mount']:.3g} N/m, c {p['c_mount']:.0f} N s/m)"
    return f"{name} ({', '.join(f'{k}={v:.3g}' for k, v in p.items())})"


def _fmt_value(key: str, v: float) -> str:
    return f"+-{1e3 * v:.1f} mm" if key == "x_stop" else f"{v:.3g}"


def components_words(components: list, nominal: PlantParams | None = None) -> str:
    parts = []
    for c in components:
        d = describe(c["kind"], c["name"], c["params"], c.get("form", "template"), nominal)
        parts.append(d if c["kind"] == "effect" else f"a calibration error: {d}")
    if len(parts) <= 1:
        return "".join(parts)
    return ", ".join(parts[:-1]) + " and " + parts[-1]


def pct(x: float) -> str:
    return f"{100 * x:.0f} %"


# ------------------------------------------------------------------ where

def fmt_band(lo_hz: float, hi_hz: float) -> str:
    return f"{lo_hz:g} Hz" if lo_hz == hi_hz else f"{lo_hz:g}-{hi_hz:g} Hz"


def ctrl_words(ctrl: str, unit: str = "runs") -> str:
    return {"constant": f"in constant-voltage {unit}", "skyhook": f"in sky-hook {unit}"}.get(
        ctrl, "under all controllers")


def headline(result: dict) -> str:
    """One line: where the gap is, what explains it and how much, on held-out data."""
    w, v = result["where"], result["verdict"]
    unit = "rows" if result["input"]["kind"] == "table" else "runs"
    first = w["summary"].split(" (")[0]
    g0, floor = v["gap_before_db"], v["noise_floor_db"]
    if v["effect"] == "none":
        if g0 is not None and floor is not None and g0 - floor <= v["threshold_db"]:
            return (f"no gap above noise ({g0:.2f} dB against a floor of {floor:.2f} dB on held-out {unit}); "
                    f"no candidate is needed")
        return (f"{first}; no candidate explains it beyond noise on held-out {unit} "
                f"(gap {g0:.2f} dB, floor {floor:.2f} dB, threshold {v['threshold_db']:.2f} dB)")
    what = components_words(v["components"])
    line = (f"{first}; {what} explain{'s' if len(v['components']) == 1 else ''} {pct(v['shrink'])} of it on "
            f"held-out {unit} ({g0:.2f} -> {v['gap_after_db']:.2f} dB")
    e = v["errors"]
    line += (f"; TFE error {100 * e['tfe_before']:.1f} -> {100 * e['tfe_after']:.1f} %, s_tx error "
             f"{100 * e['s_tx_before']:.1f} -> {100 * e['s_tx_after']:.1f} %)")
    if v["explained"] == "partly":
        line += f"; partly explained: {v['residual_above_noise_db']:.2f} dB remain above noise"
    return line

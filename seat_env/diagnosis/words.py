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


def candidate_doc(fitted, fit_gap_db: float, holdout: dict, has_final: bool) -> dict:
    """The document of one fitted single candidate (``fitted``, a
    :class:`~seat_env.diagnosis.search.Fitted`), as runs and tables write it: its
    gap on the fit data (``fit_gap_db``, dB), its held-out gaps (``holdout``, the
    keys each input has) and, with ``has_final``, its parameters per fold."""
    c, fin = fitted.model[0], fitted.final
    doc = {"effect": c.label, "kind": c.kind, "params": round_params(fin["params"]), "fit_gap_db": r(fit_gap_db),
           **holdout, "params_sd": {k: sig(v) for k, v in fin["sd"].items()}, "at_bound": fin["at_bound"],
           "evaluations": int(sum(x["n_eval"] for x in fitted.fits))}
    if has_final:
        doc["fold_params"] = [round_params(x["params"]) for x in fitted.fits[:-1]]
    return doc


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
        if form == "command":
            return (f"a {1e3 * p['delay_s']:.0f} ms control delay before the recorded command (the command lags "
                    "the sidecar's sky-hook law on the measured signals)")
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


SENSOR_NAMES = {"a_seat": "the seat accelerometer (a_seat)", "a_base": "the base accelerometer (a_base)",
                "x_rel": "the displacement transducer (x_rel)"}


def group_delay_ms(lowpass_hz: float, order: int, fs: float = 1.0e4) -> float:
    """Low-frequency group delay of a Butterworth low-pass, ms (what it looks like in band)."""
    from ..sensor_chain import ChannelChain

    f = np.array([0.5, 1.0])
    ph = np.unwrap(np.angle(ChannelChain(lowpass_hz=lowpass_hz, lowpass_order=order).filter_response(f, fs)))
    return float(-(ph[1] - ph[0]) / (2 * np.pi * (f[1] - f[0])) * 1e3)


def sensor_faults(chain) -> list[str]:
    """What a channel's chain does, in words, one item per term."""
    out = []
    if chain.gain != 1.0:
        out.append(f"reads {abs(100 * (chain.gain - 1.0)):.1f} % {'low' if chain.gain < 1.0 else 'high'}")
    if chain.skew_s != 0.0:
        out.append(f"{'lags' if chain.skew_s > 0 else 'leads'} the other channels by {abs(1e3 * chain.skew_s):.1f} ms")
    if chain.highpass_hz is not None:
        out.append(f"is AC-coupled (a first-order high-pass at {chain.highpass_hz:.3g} Hz)")
    if chain.lowpass_hz is not None:
        out.append(f"passes a low-pass filter (order {chain.lowpass_order} at {chain.lowpass_hz:.3g} Hz, "
                   f"{group_delay_ms(chain.lowpass_hz, chain.lowpass_order):.1f} ms of delay in the band)")
    return out


def sensor_advice(channel: str, chain, alternatives: dict | None = None) -> str:
    """One line for a stand engineer: what the channel does and what to check."""
    from .chain_fit import COST_TIE

    checks = []
    if chain.gain != 1.0:
        checks.append("its sensitivity (the calibration factor entered in the DAQ)")
    if chain.skew_s != 0.0 or chain.lowpass_hz is not None:
        checks.append("the DAQ's channel synchronisation and the channel's anti-alias or conditioning filter")
    if chain.highpass_hz is not None:
        checks.append("the coupling of the channel (DC coupling, or a sensor whose corner lies below 0.05 Hz)")
    txt = f"{SENSOR_NAMES.get(channel, channel)} {' and '.join(sensor_faults(chain))}"
    alike = [k for k, v in (alternatives or {}).items() if v.get("cost_above", 1e9) <= COST_TIE]
    if alike:
        names = []
        for k in alike:
            kind = k.split(".", 1)[1]
            v = alternatives[k]["value"]
            names.append(f"a skew of {1e3 * v:.1f} ms" if kind == "skew" else
                         f"a low-pass of order {kind[-1]} at {v:.3g} Hz")
        txt += f" ({' or '.join(names)} fits as well in the band)"
    return txt + (f": check {'; and '.join(checks)}" if checks else "")


def _fmt_value(key: str, v: float) -> str:
    return f"+-{1e3 * v:.1f} mm" if key == "x_stop" else f"{v:.3g}"


def components_words(components: list, nominal: PlantParams | None = None) -> str:
    parts = []
    for c in components:
        if c["kind"] == "sensor":
            what = (c.get("advice") or c["name"]).split(": check")[0]
            parts.append(f"{what} (a fault of the measurement chain, not of the seat)")
            continue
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


def _sensor_line(result: dict, sensors: list) -> str:
    """The sensor part of the headline: the chain's faults, the identity they repair, and what
    is left for the plant."""
    v = result["verdict"]
    ident = result.get("sensors", {}).get("identity", {})
    before, after = ident.get("holdout_as_recorded", {}), ident.get("holdout_through_chain", {})
    words = components_words(sensors)
    txt = (f"{words}: on held-out runs the kinematic identity's gap falls from {before.get('gap_db', float('nan')):.2f} "
           f"to {after.get('gap_db', float('nan')):.2f} dB (noise floor {after.get('floor_db', float('nan')):.2f} dB)")
    plant = [c for c in v["components"] if c["kind"] != "sensor"]
    g_s, floor = v["sensors_gap_after_db"], v["noise_floor_db"]
    if plant:
        share = 1.0 - v["gap_after_db"] / g_s if g_s else 0.0
        txt += (f"; through the fitted chain, {components_words(plant)} explain{'s' if len(plant) == 1 else ''} "
                f"{pct(share)} of what is left for the plant ({g_s:.2f} -> {v['gap_after_db']:.2f} dB")
    elif v["explained"] == "complete":
        txt += (f"; through the fitted chain the nominal plant is at noise ({g_s:.2f} dB against a floor of "
                f"{floor:.2f} dB): nothing is left for the plant (magnitude gap {v['gap_before_db']:.2f} -> "
                f"{g_s:.2f} dB")
    else:
        txt += (f"; through the fitted chain {g_s:.2f} dB are left for the plant (floor {floor:.2f} dB), which no "
                f"plant candidate explains (magnitude gap {v['gap_before_db']:.2f} -> {g_s:.2f} dB")
    return txt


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
    sensors = [c for c in v["components"] if c["kind"] == "sensor"]
    command = [c for c in v["components"] if c.get("form") == "command"]
    if command and len(command) == len(v["components"]):
        return (f"{first}; {components_words(command)}: the replay drives the model with the recorded command, so "
                f"it needs no delay (held-out gap {g0:.2f} dB against a floor of {floor:.2f} dB); a closed-loop "
                f"model does (--export-plant adds it)")
    if sensors:
        line = f"{first}; {_sensor_line(result, sensors)}"
    else:
        what = components_words(v["components"])
        line = (f"{first}; {what} explain{'s' if len(v['components']) == 1 else ''} {pct(v['shrink'])} of it on "
                f"held-out {unit} ({g0:.2f} -> {v['gap_after_db']:.2f} dB")
    e = v["errors"]
    line += (f"; TFE error {100 * e['tfe_before']:.1f} -> {100 * e['tfe_after']:.1f} %, s_tx error "
             f"{100 * e['s_tx_before']:.1f} -> {100 * e['s_tx_after']:.1f} %)")
    if v["explained"] == "partly":
        line += f"; partly explained: {v['residual_above_noise_db']:.2f} dB remain above noise"
    return line

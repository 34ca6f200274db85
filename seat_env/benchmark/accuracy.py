"""``seat-env benchmark accuracy``: the integration error of the internal step over
the whole operating envelope, against a fine reference.

Every case is a plant (the nominal, and every catalogue effect with one of its
parameters at the low or the high end of its documented range, the others
typical) run at loads 0, 55 and 90 kg, base intensities 0.2, 1.0 and 2.0 m/s^2,
under a 0/u_max square-wave command (10 Hz, open loop) and under sky-hook
(closed loop, every sample). TFE and s_tx of each run at the candidate internal
rates are compared with the same run at ``REF_SUB`` sub-steps per sample; the
table holds each plant's worst relative error over its 18 runs.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .. import metrics
from ..excitation import white_noise_batch
from ..params import PlantParams
from ..presets import load_params
from ..plant import kernel as K
from ..progress import Progress
from ..plant.effects import EFFECTS, apply_effects
from .. import simulate as sim
from ..filters import highpass_pole
from ..sensors import F_HP_DEFAULT
from ..simulate import Controller, substeps

FS = 1000.0
REF_SUB = 20
LOADS = (0.0, 55.0, 90.0)
INTENSITIES = (0.2, 1.0, 2.0)
SQUARE_HZ = 10.0
#: The bound a scheme must meet everywhere (relative error of TFE and of s_tx).
TOLERANCE = 1e-4

#: Parameters that act only when another one is on: set it to its typical maximum.
_NEEDS = {"body2_f_hz": {"body2_mass_ratio": 0.3}, "body2_zeta": {"body2_mass_ratio": 0.3},
          "body2_mass_ratio": {"body_mass_ratio": 0.35},
          "free_play_hold": {}, "driver_tau_s": {}}


def envelope_plants(model: PlantParams) -> list[tuple[str, PlantParams]]:
    """The nominal and every effect parameter at the two ends of its range."""
    out = [("nominal", model)]
    for name, eff in EFFECTS.items():
        for p in eff.params:
            for end, value in (("low", p.low), ("high", p.high)):
                vals = {**eff.typical(), **_NEEDS.get(p.key, {}), p.key: value}
                out.append((f"{name} {p.key}={value:g}", apply_effects(model, {name: vals})))
    return out


def _square(n: int, params: PlantParams) -> np.ndarray:
    t = np.arange(n) / FS
    return np.where(np.floor(2.0 * SQUARE_HZ * t) % 2 == 0, params.u_min, params.u_max)


def _criteria(plant: PlantParams, a_bases: np.ndarray, n_sub: int, rule: bool = True) -> list[tuple[float, float]]:
    """(TFE, s_tx) of every (load, intensity) run under the square wave and under
    sky-hook, at ``n_sub`` sub-steps per sample (with or without the plant's own
    minimum rate, ``kernel.min_internal_hz``)."""
    out = []
    Ts = 1.0 / FS
    B = len(a_bases)
    for m in LOADS:
        P = np.stack([K.pack(plant, m)] * B)
        if not rule:
            P[:, K.PARAM.min_internal_hz] = 0.0
        u = np.stack([_square(a_bases.shape[1], plant)] * B)
        rec = np.empty(a_bases.shape + (K.TRAJECTORY.size,))
        K.integrate_batch(K.new_state(P, Ts), P, a_bases, u, Ts, n_sub, rec)
        recs = np.zeros(a_bases.shape + (sim.RECORD.size,))
        L = np.stack([Controller("skyhook").law(plant)] * B)
        sim.rollout_batch(K.new_state(P, Ts), np.zeros((B, sim.LOOP_STATE.size)), P, a_bases, Ts, n_sub, 1, L,
                          sim.padded_wd_sos(FS), highpass_pole(F_HP_DEFAULT, Ts), recs)
        for r in (rec, recs):
            for a, x in zip(a_bases, r):
                c = metrics.criteria(a, x[:, K.TRAJECTORY.a_seat], x[:, K.TRAJECTORY.x_rel], FS)
                out.append((c.tfe, c.s_tx_mm))
    return out


#: The schemes compared: label -> (multiple of the default sub-steps, the plant's own minimum applies);
#: the first is one RK4 step per 1 kHz sample whatever the plant.
SCHEMES = {"1 kHz, no plant rule": (0, False), "default": (1, True), "default, dt halved": (2, True)}


def run_accuracy(duration_s: float = 30.0, seed: int = 7, plant: str = "paper",
                 progress: bool = False) -> dict[str, Any]:
    """Worst relative TFE and s_tx errors of every envelope plant under each of
    :data:`SCHEMES`, and the internal rate the default gives it."""
    model = load_params(plant)
    a_bases = white_noise_batch(list(INTENSITIES), duration_s, FS, [seed] * len(INTENSITIES))
    rows = []
    plants = envelope_plants(model)
    bar = Progress(len(plants), "bench accuracy", "plant", enabled=progress)
    for label, p in plants:
        ref = np.array(_criteria(p, a_bases, REF_SUB))
        n_default = K.substeps_for(K.pack(p, 0.0), 1.0 / FS, substeps(FS))
        row: dict[str, Any] = {"plant": label, "default_internal_hz": FS * n_default}
        for name, (times, rule) in SCHEMES.items():
            err = np.abs(np.array(_criteria(p, a_bases, max(1, times * n_default), rule)) / ref - 1.0)
            row[name] = {"tfe": float(err[:, 0].max()), "s_tx": float(err[:, 1].max())}
        rows.append(row)
        bar.note(f"{label}: " + "  ".join(f"{n}: {row[n]['tfe']:.1e}/{row[n]['s_tx']:.1e}" for n in SCHEMES))
        bar.update()
    bar.close()
    worst = {n: {k: max(r[n][k] for r in rows) for k in ("tfe", "s_tx")} for n in SCHEMES}
    return {"fs_hz": FS, "reference_hz": REF_SUB * FS, "schemes": list(SCHEMES), "duration_s": duration_s,
            "loads_kg": list(LOADS), "rms_ms2": list(INTENSITIES), "tolerance": TOLERANCE, "rows": rows,
            "worst": worst}


def format_accuracy(r: dict) -> str:
    c = r["schemes"]
    w = 44
    lines = [f"relative error of TFE / s_tx against {r['reference_hz'] / 1e3:g} kHz RK4, worst of "
             f"{len(r['loads_kg'])} loads x {len(r['rms_ms2'])} intensities x (square wave, sky-hook), "
             f"{r['duration_s']:g} s runs; bound {r['tolerance']:.0e}",
             "plant".ljust(w) + "default rate" + "".join(f"{x:>26}" for x in c)]
    for row in r["rows"] + [{"plant": "worst", **r["worst"]}]:
        rate = f"{row['default_internal_hz'] / 1e3:g} kHz" if "default_internal_hz" in row else ""
        lines.append(row["plant"][:w - 1].ljust(w) + rate.ljust(12) + "".join(
            f"{row[n]['tfe']:>14.1e} / {row[n]['s_tx']:<9.1e}" for n in c))
    return "\n".join(lines)

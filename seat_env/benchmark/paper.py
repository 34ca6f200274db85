"""The paper benchmark: the model against Tables 2 and 3 of Maciejewski et al. (2017).

Every row is the mean over ``seeds`` of one ``duration_s`` closed-loop run per
seed (band-limited white noise of the row's RMS, 0.5-10 Hz), simulated with
:data:`BENCH_SETUP`. Rows ``table3-semiactive`` show what the rigid-mass model
predicts for the seated person: the gap there is the model's, not the benchmark's.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Sequence

import numpy as np

from ..config import load_config
from ..excitation import white_noise
from ..params import PlantParams
from ..presets import load_params
from ..simulate import INTERNAL_HZ, Controller, Setup, rollout_criteria

#: How the benchmark (and the calibration) simulate: 1 kHz sensors, the law
#: deciding at every sample, RK4 at the default internal rate (1 kHz for the rigid plant), v_abs estimator at 0.05 Hz.
BENCH_SETUP = Setup(fs=1000.0, control_hz=None, internal_hz=INTERNAL_HZ, f_hp=0.05)
BENCH_SEEDS = (101, 102, 103, 104, 105)
BENCH_DURATION_S = 120.0


@dataclass(frozen=True)
class Case:
    name: str
    table: str
    column: str
    plant: str
    controller: str
    note: str


CASES = (
    Case("table2-sim", "table2", "simulation", "paper", "skyhook",
         "55 kg weights, sky-hook: the paper's own simulation (calibration target)"),
    Case("table2-measured", "table2", "measurement", "paper", "skyhook",
         "55 kg weights, sky-hook: the stand's measurement"),
    Case("table3-passive", "table3", "passive", "passive", "constant",
         "90 kg person on the conventional passive seat (passive preset, measured)"),
    Case("table3-semiactive", "table3", "semiactive", "paper", "skyhook",
         "90 kg person, sky-hook, measured -- the model carries a rigid 90 kg mass: "
         "expect a gap (the person's body is not modelled)"),
)


@lru_cache(maxsize=64)
def _noise(rms: float, duration_s: float, fs: float, seed: int) -> np.ndarray:
    a = white_noise(rms, duration_s, fs, seed=seed).a_base
    a.setflags(write=False)
    return a


def paper_tables() -> dict:
    return load_config("paper", "tables")


def criteria_grid(params: PlantParams, load_kg: float, controller: Controller, rms_values: Sequence[float],
                  seeds: Sequence[int], duration_s: float, setup: Setup = BENCH_SETUP) -> list[dict]:
    """Mean TFE and s_tx over ``seeds`` at every RMS (one batch of parallel rollouts)."""
    excitations, index = [], []
    for r in rms_values:
        for s in seeds:
            excitations.append(_noise(float(r), float(duration_s), float(setup.fs), int(s)))
            index.append(r)
    crit = rollout_criteria(params, [load_kg] * len(excitations), excitations,
                            [controller] * len(excitations), setup)
    out = []
    for r in rms_values:
        sel = [c for c, ri in zip(crit, index) if ri == r]
        out.append({"rms_ms2": float(r), "tfe": float(np.mean([c.tfe for c in sel])),
                    "s_tx_mm": float(np.mean([c.s_tx_mm for c in sel])),
                    "tfe_sd": float(np.std([c.tfe for c in sel])),
                    "s_tx_sd": float(np.std([c.s_tx_mm for c in sel]))})
    return out


def run_paper_benchmark(plant: str | PlantParams = "paper", passive: str | PlantParams = "passive",
                        seeds: Sequence[int] = BENCH_SEEDS, duration_s: float = BENCH_DURATION_S,
                        setup: Setup = BENCH_SETUP) -> dict:
    tables = paper_tables()
    rms = tables["intensities_ms2"]
    presets = {"paper": plant if isinstance(plant, PlantParams) else load_params(plant),
               "passive": passive if isinstance(passive, PlantParams) else load_params(passive)}
    cache: dict[tuple, list[dict]] = {}
    rows = []
    for case in CASES:
        load = float(tables[case.table]["load_kg"])
        params = presets[case.plant]
        ctrl = Controller("skyhook") if case.controller == "skyhook" else Controller("constant", u=params.u_min)
        key = (case.plant, load, case.controller)
        if key not in cache:
            cache[key] = criteria_grid(params, load, ctrl, rms, seeds, duration_s, setup)
        ref = tables[case.table][case.column]
        for j, res in enumerate(cache[key]):
            rows.append({"case": case.name, "load_kg": load, "controller": case.controller,
                         "rms_ms2": res["rms_ms2"], "tfe": round(res["tfe"], 4),
                         "s_tx_mm": round(res["s_tx_mm"], 2), "paper_tfe": ref["tfe"][j],
                         "paper_s_tx_mm": ref["s_tx_mm"][j],
                         "tfe_err": round(res["tfe"] / ref["tfe"][j] - 1.0, 4),
                         "s_tx_err": round(res["s_tx_mm"] / ref["s_tx_mm"][j] - 1.0, 4),
                         "tfe_sd": round(res["tfe_sd"], 4), "s_tx_sd_mm": round(res["s_tx_sd"], 2)})
    return {"rows": rows, "seeds": list(map(int, seeds)), "duration_s": duration_s,
            "setup": {"fs_hz": setup.fs, "control": "every sample" if setup.control_hz is None
                      else f"{setup.control_hz} Hz", "internal_hz": setup.internal_hz, "f_hp_hz": setup.f_hp},
            "notes": {c.name: c.note for c in CASES}}


def format_table(result: dict) -> str:
    lines = [f"{'case':<18} {'load':>5} {'ctrl':>8} {'rms':>5} {'TFE':>7} {'paper':>6} {'err':>7} "
             f"{'s_tx mm':>8} {'paper':>6} {'err':>7}"]
    for r in result["rows"]:
        lines.append(f"{r['case']:<18} {r['load_kg']:>5.0f} {r['controller']:>8} {r['rms_ms2']:>5.2f} "
                     f"{r['tfe']:>7.3f} {r['paper_tfe']:>6.3f} {100 * r['tfe_err']:>+6.1f}% "
                     f"{r['s_tx_mm']:>8.1f} {r['paper_s_tx_mm']:>6.1f} {100 * r['s_tx_err']:>+6.1f}%")
    lines.append(f"(mean of seeds {result['seeds']}, {result['duration_s']:g} s each; "
                 f"table3-semiactive: rigid 90 kg model vs a seated person -- a gap is expected)")
    return "\n".join(lines)

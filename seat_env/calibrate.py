"""Calibration of what the paper leaves out (mass, springs, stops, friction,
control settings), reproducibly: ``seat-env calibrate --target paper|passive``.

``paper``: the frame, springs, stops, friction and the sky-hook gain against
Table 2's *simulation* column (55 kg, sky-hook), Table 1 fixed and the driver's
input range fixed at 0-10 V.
``passive``: a conventional passive damper (``a1 = b1 = b2 = 0``, fitted ``a0``,
``b0``, ``c`` and stop travel) on the calibrated frame against Table 3's passive
column (90 kg).

Both minimise, by Nelder-Mead in log-parameters, the squared relative errors of
TFE (scale 0.5 %) and s_tx (scale 3 %) at the three intensities, averaged over
calibration seeds that the benchmark does not use, plus a weak pull towards
the starting values so that parameters the targets cannot see stay physical.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np
from scipy import optimize

from .benchmark.paper import BENCH_SEEDS, BENCH_SETUP, criteria_grid, paper_tables
from .errors import InputError
from .params import PlantParams
from .presets import load_params, save_params
from .simulate import Controller

CAL_SEEDS = (11, 12, 13, 14, 15, 16, 17, 18)
#: The damper driver's input range, V (fixed, not fitted: the stand's 0-10 V control input).
U_RANGE = (0.0, 10.0)
TFE_SCALE, STX_SCALE, PRIOR_WEIGHT = 0.005, 0.03, 0.02


@dataclass(frozen=True)
class Target:
    name: str
    free: dict[str, tuple[float, float]]      # key -> bounds
    load_kg: float
    controller: str
    tfe: tuple[float, ...]
    s_tx_mm: tuple[float, ...]
    fixed: dict[str, float]


def targets() -> dict[str, Target]:
    t = paper_tables()
    return {
        "paper": Target(
            "paper",
            {"m_frame": (10.0, 80.0), "k_spring": (200.0, 1.0e4), "x_stop": (0.006, 0.03),
             "k_stop": (2.0e4, 2.0e6), "c_stop": (10.0, 3000.0), "f_coulomb": (1.0, 150.0),
             "c_friction": (1.0, 1000.0), "g_sky": (10.0, 3000.0)},
            float(t["table2"]["load_kg"]), "skyhook",
            tuple(t["table2"]["simulation"]["tfe"]), tuple(t["table2"]["simulation"]["s_tx_mm"]),
            {"u_min": U_RANGE[0], "u_max": U_RANGE[1]}),
        "passive": Target(
            "passive",
            {"a0": (100.0, 5000.0), "b0": (1.0, 500.0), "c": (100.0, 2.0e4), "x_stop": (0.006, 0.03)},
            float(t["table3"]["load_kg"]), "constant",
            tuple(t["table3"]["passive"]["tfe"]), tuple(t["table3"]["passive"]["s_tx_mm"]),
            {"a1": 0.0, "b1": 0.0, "b2": 0.0}),
    }


def _controller(target: Target) -> Controller:
    return Controller("skyhook") if target.controller == "skyhook" else Controller("constant", u=0.0)


def evaluate(params: PlantParams, target: Target, seeds: Sequence[int], duration_s: float) -> list[dict]:
    rms = paper_tables()["intensities_ms2"]
    return criteria_grid(params, target.load_kg, _controller(target), rms, seeds, duration_s, BENCH_SETUP)


def cost_of(results: list[dict], target: Target) -> float:
    c = 0.0
    for j, r in enumerate(results):
        c += ((r["tfe"] / target.tfe[j] - 1.0) / TFE_SCALE) ** 2
        c += ((r["s_tx_mm"] / target.s_tx_mm[j] - 1.0) / STX_SCALE) ** 2
    return c


def calibrate(target_name: str, start: PlantParams, seeds: Sequence[int] = CAL_SEEDS,
              duration_s: float = 120.0, maxiter: int = 600,
              progress: Callable[[int, float], None] | None = None) -> tuple[PlantParams, dict]:
    """Fit ``target_name``'s free parameters starting from ``start``."""
    tg = targets().get(target_name)
    if tg is None:
        raise InputError(f"unknown calibration target {target_name!r} (known: {', '.join(targets())})")
    if set(seeds) & set(BENCH_SEEDS):
        raise InputError(f"calibration seeds {sorted(set(seeds) & set(BENCH_SEEDS))} are the benchmark's")
    base = start.replace(**tg.fixed)
    keys = list(tg.free)
    lo = np.log([tg.free[k][0] for k in keys])
    hi = np.log([tg.free[k][1] for k in keys])
    x0 = np.clip(np.log([max(getattr(base, k), tg.free[k][0]) for k in keys]), lo, hi)
    evals = [0]
    best = {"cost": math.inf, "x": x0}

    def params_at(xv: np.ndarray) -> PlantParams:
        xv = np.clip(xv, lo, hi)
        return base.replace(**{k: float(np.exp(v)) for k, v in zip(keys, xv)})

    def objective(xv: np.ndarray) -> float:
        out_of_bounds = float(np.sum(np.maximum(lo - xv, 0) ** 2 + np.maximum(xv - hi, 0) ** 2))
        res = evaluate(params_at(xv), tg, seeds, duration_s)
        c = cost_of(res, tg) + PRIOR_WEIGHT * float(np.sum(((xv - x0) / np.log(3.0)) ** 2)) \
            + 1e4 * out_of_bounds
        evals[0] += 1
        if c < best["cost"]:
            best.update(cost=c, x=xv.copy())
        if progress:
            progress(evals[0], best["cost"])
        return c

    t0 = time.perf_counter()
    simplex = np.vstack([x0] + [x0 + np.eye(len(keys))[j] * 0.15 for j in range(len(keys))])
    optimize.minimize(objective, x0, method="Nelder-Mead",
                      options={"maxfev": maxiter, "xatol": 1e-3, "fatol": 1e-3, "initial_simplex": simplex})
    fitted = params_at(best["x"])
    final = evaluate(fitted, tg, seeds, duration_s)
    report = {"target": tg.name, "evaluations": evals[0], "seconds": round(time.perf_counter() - t0, 1),
              "seeds": list(seeds), "duration_s": duration_s, "cost": round(best["cost"], 4),
              "free": keys, "results": final,
              "paper": {"tfe": list(tg.tfe), "s_tx_mm": list(tg.s_tx_mm)}}
    return fitted, report


def header(report: dict) -> str:
    tg = report["target"]
    rows = ", ".join(f"{r['rms_ms2']:.2f}: TFE {r['tfe']:.3f} s_tx {r['s_tx_mm']:.1f} mm" for r in report["results"])
    what = ("Table 2 simulation column (55 kg, sky-hook); Table 1 fixed, driver range 0-10 V" if tg == "paper"
            else "Table 3 passive column (90 kg); frame, springs, stops' stiffness and friction of the paper\n"
                 "preset; a conventional passive damper (a1 = b1 = b2 = 0) in place of the MR damper")
    return (f"seat-env plant preset '{tg}', calibrated by `seat-env calibrate --target {tg}`\n"
            f"against {what}. Free: {', '.join(report['free'])}.\n"
            f"Nelder-Mead, {report['evaluations']} evaluations, seeds {report['seeds']}, "
            f"{report['duration_s']:g} s per run.\n"
            f"Calibration result (mean of those seeds): {rows}.\n"
            f"Paper: TFE {report['paper']['tfe']}, s_tx {report['paper']['s_tx_mm']} mm.")


def run(target_name: str, start: str, out: str | None, seeds: Sequence[int], duration_s: float,
        maxiter: int, progress=None) -> dict:
    fitted, report = calibrate(target_name, load_params(start), seeds, duration_s, maxiter, progress)
    if out:
        save_params(fitted, out, header=header(report))
        report["written"] = str(out)
    report["params"] = {k: getattr(fitted, k) for k in report["free"]}
    return report

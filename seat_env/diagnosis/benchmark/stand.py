"""The stand of a case: its true plant, its clean runs (every plant part must show), the sensor
faults by the benchmark's own filters and the sensors' noise, written as measured runs."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ...params import PlantParams
from .draws import FIT_DESIGN, HOLD_DESIGN, MAX_DRAWS, MIN_EFFECT_DB, draw_part


def truth_plant(parts: list, nominal: PlantParams) -> PlantParams:
    from ...plant.effects import apply_effects

    cal = {k: v for p in parts if p["kind"] == "calibration" for k, v in p["params"].items()}
    eff = {p["name"]: p["params"] for p in parts if p["kind"] == "effect"}
    return apply_effects(nominal.replace(**cal) if cal else nominal, eff)


def apply_fault(x: np.ndarray, fs: float, part: dict) -> np.ndarray:
    """A channel through a sensor fault, by this module's own filters: analog prototypes
    discretised with a first-order hold, a skew as an exact band-limited delay."""
    from scipy.signal import butter, cont2discrete, lfilter

    p = part["params"]
    if "gain" in p:
        return x * p["gain"]
    if "skew_s" in p:
        n = x.size
        nfft = 1 << int(math.ceil(math.log2(n + int(abs(p["skew_s"]) * fs) + 64)))
        f = np.fft.rfftfreq(nfft, 1.0 / fs)
        return np.fft.irfft(np.fft.rfft(x, nfft) * np.exp(-2j * np.pi * f * p["skew_s"]), nfft)[:n]
    if "highpass_hz" in p:
        wc = 2 * np.pi * p["highpass_hz"]
        num, den = [1.0, 0.0], [1.0, wc]
    else:
        num, den = butter(int(p["lowpass_order"]), 2 * np.pi * p["lowpass_hz"], analog=True)
    bd, ad, _ = cont2discrete((num, den), 1.0 / fs, method="foh")
    return lfilter(np.ravel(bd), np.ravel(ad), x)


def _clean_runs(truth: PlantParams, design: list, duration_s: float, fs: float, rng, prefix: str) -> list:
    from ...excitation import white_noise
    from ...simulate import Controller, simulate

    out = []
    for i, (kind, u, load, rms) in enumerate(design):
        ctrl = Controller("constant", u=u) if kind == "constant" else Controller("skyhook")
        exc = white_noise(rms, duration_s, fs, seed=int(rng.integers(2 ** 31)))
        out.append(simulate(truth, load, exc, ctrl, name=f"{prefix}{i}"))
    return out


def _own_gap(nominal: PlantParams, runs: list) -> float:
    """Noise-free gap of the runs replayed through ``nominal`` (mean over runs, dB)."""
    from .. import gap
    from ...plant.kernel import TRAJECTORY
    from ...simulate import replay_arrays

    g = []
    for r in runs:
        rd = gap.prepare(r)
        g.append(gap.run_gap(rd, replay_arrays(nominal, r.load_kg, r.a_base, r.u, r.fs)[:, TRAJECTORY.a_seat]))
    return float(np.mean(g))


def _plant_shows(parts: list, nominal: PlantParams, runs: list) -> bool:
    """Every plant part shows on its own on the fit runs (the others present)."""
    plant = [p for p in parts if p["kind"] != "sensor"]
    for p in plant:
        lacking = truth_plant([q for q in parts if q is not p], nominal)
        if _own_gap(lacking, runs) < MIN_EFFECT_DB:
            return False
    return True


def build_case(case: dict, nominal: PlantParams) -> tuple[list, dict]:
    """The case's parts (drawn until every plant part shows) and its clean runs."""
    rng = np.random.default_rng(case["seed"] + [1])
    fs, dur = case["fs"], case["duration_s"]
    kinds = {"compound": case["pair"], "none": []}.get(case["kind"], [case["kind"]])
    for _ in range(MAX_DRAWS):
        parts = [draw_part(rng, k, nominal, fs) for k in kinds]
        if len(parts) == 2 and parts[0]["kind"] == parts[1]["kind"] == "effect" and parts[0]["name"] == parts[1]["name"]:
            continue
        truth = truth_plant(parts, nominal)
        fit_runs = _clean_runs(truth, FIT_DESIGN, dur, fs, rng, "fit")
        if not _plant_shows(parts, nominal, fit_runs):
            continue
        hold_runs = _clean_runs(truth, HOLD_DESIGN, dur, fs, rng, "hold")
        if _plant_shows(parts, nominal, hold_runs):
            break
    return parts, {"fit": fit_runs, "hold": hold_runs, "rng": rng}


def record(runs: dict, parts: list, root: Path) -> tuple[Path, Path]:
    """The stand's record: sensor faults on their channels, then the sensors' noise."""
    from ...runs import write_run

    rng = runs["rng"]
    faults = [p for p in parts if p["kind"] == "sensor"]
    for sub in ("fit", "hold"):
        for run in runs[sub]:
            n, fs = run.t.size, run.fs
            for p in faults:
                setattr(run, p["name"], apply_fault(np.asarray(getattr(run, p["name"])), fs, p))
            run.a_seat = run.a_seat + rng.normal(0.0, rng.uniform(0.03, 0.08), n) + rng.uniform(-0.05, 0.05)
            run.x_rel = run.x_rel + rng.normal(0.0, rng.uniform(5e-5, 2e-4), n)
            run.a_base = run.a_base + rng.normal(0.0, rng.uniform(0.0, 0.02), n)
            run.extra = {}
            run.meta["notes"] = "benchmark stand run"
            write_run(run, root / sub)
    return root / "fit", root / "hold"

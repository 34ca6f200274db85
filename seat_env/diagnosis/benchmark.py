"""``seat-env benchmark diagnosis``: measured detection rates of ``seat-env diagnose``.

N cases are drawn at random (seeded): single effects of the catalogue (forms
varied where it has several), single calibration errors, single faults of the
measurement chain, compounds of two causes of two kinds, and none. Each is
simulated as a stand would record it, diagnosed blind, and scored. See
``docs/diagnosis-benchmark.md`` for the draws, the scoring and measured figures.

Draws (:func:`draw_case`), each part over its documented range:

* **effects**: the catalogue's fit keys uniform (log-uniform over a decade or
  more) within their documented ranges (``seat_env.plant.effects``); forms:
  a second body mode (30 % of human-body draws), the piston held inside a free
  play (``free_play_hold`` uniform 0-1, 30 %), a driver lag beside the delay
  (20 %);
* **calibration errors**: a key of ``diagnosis.candidates.CALIBRATION_KEYS``
  off by a factor log-uniform within its range, at least :data:`MIN_FACTOR`
  from 1;
* **sensor faults** (:data:`SENSOR_FAULTS`): one channel of ``a_seat``,
  ``a_base``, ``x_rel``; a gain 0.80-0.95 or 1.05-1.20, a skew of 2-12 ms
  either way, AC coupling at 0.1-1.5 Hz, or a Butterworth low-pass of order
  1-4 at 15-80 Hz; applied by this module's own filters (analog prototypes
  discretised with a first-order hold, skews by an exact band-limited delay),
  not by :mod:`seat_env.sensor_chain`;
* plant draws whose own noise-free gap on the fit runs or on the held-out
  runs is below :data:`MIN_EFFECT_DB` are redrawn (too small to halve, or
  invisible to any held-out judgement), and in a compound every part must
  show on its own.

Runs: four fit and two held-out runs of the blind tests' design
(constant 0 V / 55 kg / 1.36 m/s^2, sky-hook / 90 kg / 1.02, sky-hook /
55 kg / 1.91, constant 3 V / 90 kg / 1.91; held out: sky-hook / 90 kg / 1.36,
constant 1 V / 55 kg / 1.02) of ``--duration`` s at 500 Hz or 1 kHz, with
the blind tests' sensor noise plus a little on the base channel.

Scoring (:func:`score`): a cause is a ``(kind, name)`` pair (``effect``,
``calibration`` or ``sensor`` and the effect, key or channel). A single cause
is named correctly when the answer's causes are exactly it; a compound has
both parts when both are among the answer's causes; a false positive on
``none`` is any cause answered. Parameter errors and interval coverage are
counted on the causes named correctly.
"""

from __future__ import annotations

import math
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from ..params import PlantParams
from ..presets import load_params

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


# ------------------------------------------------------------------ draws

def _loguniform(rng, lo: float, hi: float) -> float:
    return float(math.exp(rng.uniform(math.log(lo), math.log(hi))))


def draw_effect(rng, name: str | None = None) -> dict:
    """An effect (the catalogue's fit keys over their documented ranges, a form sometimes)."""
    from ..plant.effects import EFFECTS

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
    from .candidates import CALIBRATION_KEYS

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


# ------------------------------------------------------------------ the stand: truth, faults, noise

def truth_plant(parts: list, nominal: PlantParams) -> PlantParams:
    from ..plant.effects import apply_effects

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
    from ..excitation import white_noise
    from ..simulate import Controller, simulate

    out = []
    for i, (kind, u, load, rms) in enumerate(design):
        ctrl = Controller("constant", u=u) if kind == "constant" else Controller("skyhook")
        exc = white_noise(rms, duration_s, fs, seed=int(rng.integers(2 ** 31)))
        out.append(simulate(truth, load, exc, ctrl, name=f"{prefix}{i}"))
    return out


def _own_gap(nominal: PlantParams, runs: list) -> float:
    """Noise-free gap of the runs replayed through ``nominal`` (mean over runs, dB)."""
    from . import gap
    from ..simulate import replay_arrays

    g = []
    for r in runs:
        rd = gap.prepare(r)
        g.append(gap.run_gap(rd, replay_arrays(nominal, r.load_kg, r.a_base, r.u, r.fs)[:, 0]))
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
    from ..runs import write_run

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


# ------------------------------------------------------------------ one case

def run_case(case: dict) -> dict:
    """Simulate, record and diagnose one case (module-level: it runs in a worker or on Ray)."""
    from . import fit, run_diagnosis

    t0, c0 = time.perf_counter(), time.process_time()
    nominal = load_params("paper")
    parts, runs = build_case(case, nominal)
    with tempfile.TemporaryDirectory(prefix="seat-env-bench-") as tmp:
        fit_dir, hold_dir = record(runs, parts, Path(tmp))
        t1 = time.perf_counter()
        import warnings

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            res = run_diagnosis(fit_dir, plant=nominal, holdout=hold_dir, progress=False, budget=fit.QUICK,
                                workers=1)
    v = res["verdict"]
    out = {"index": case["index"], "kind": case["kind"], "fs": case["fs"], "duration_s": case["duration_s"],
           "truth": parts, "answer": [{k: c.get(k) for k in ("kind", "name", "form", "params", "params_interval")}
                                      for c in v["components"]],
           "effect": v["effect"], "explained": v["explained"], "shrink": v["shrink"], "line": res["line"],
           "time_s": round(time.perf_counter() - t0, 2), "diagnosis_s": round(time.perf_counter() - t1, 2),
           "cpu_s": round(time.process_time() - c0, 2)}
    out.update(score(parts, v["components"], v["explained"], case["kind"]))
    return out


def cause(c: dict) -> tuple[str, str]:
    return (c["kind"], c["name"])


def score(parts: list, comps: list, explained: str, kind: str) -> dict:
    """Whether the answer names the truth, and each named part's parameter errors and whether
    its 90 % intervals hold the truth."""
    truth = {cause(p) for p in parts}
    answer = {cause(c) for c in comps}
    named = truth <= answer
    out = {"truth_causes": sorted(map(":".join, truth)), "answer_causes": sorted(map(":".join, answer)),
           "primary": ":".join(cause(comps[0])) if comps else "none",
           "exact": answer == truth, "all_parts": named,
           "complete_wrong": bool(explained == "complete" and (answer - truth or not named)),
           "errors": [], "covered": []}
    for p in parts:
        c = next((c for c in comps if cause(c) == cause(p)), None)
        if c is None:
            continue
        for key, true, fitted, iv in _compared(p, c):
            out["errors"].append({"part": ":".join(cause(p)), "key": key,
                                  "rel_error": abs(fitted - true) / max(abs(true), 1e-12)})
            if iv is not None and None not in iv:
                out["covered"].append({"part": ":".join(cause(p)), "key": key, "inside": bool(iv[0] <= true <= iv[1])})
    return out


def _compared(part: dict, comp: dict) -> list:
    """``(key, truth, fitted, interval)`` of the parameters a part and its answer share (a
    low-pass and a skew compare by their delay in the band; another form, not at all)."""
    from .words import group_delay_ms

    tp, fp, iv = part["params"], comp.get("params") or {}, comp.get("params_interval") or {}
    if part["kind"] == "sensor":
        def delay(ps):
            if "skew_s" in ps:
                return 1e3 * ps["skew_s"]
            if "lowpass_hz" in ps:
                return group_delay_ms(ps["lowpass_hz"], int(ps.get("lowpass_order", 1)))
            return None
        if ("skew_s" in tp or "lowpass_hz" in tp) and delay(fp) is not None and set(tp) != set(fp) - {"lowpass_order"}:
            return [("delay_ms", delay(tp), delay(fp), None)]
    keys = [k for k in tp if k != "lowpass_order"]
    if not keys or not all(k in fp for k in keys):
        return []
    return [(k, float(tp[k]), float(fp[k]), iv.get(k)) for k in keys]


# ------------------------------------------------------------------ many cases

def _ray_cases(cases: list):
    """``(index, result)`` of every case as it finishes, one Ray task per case (on the Ray
    this process is connected to)."""
    import ray

    task = ray.remote(num_cpus=1)(run_case)
    pending = {task.remote(c): i for i, c in enumerate(cases)}
    while pending:
        done, _ = ray.wait(list(pending), num_returns=1)
        for ref in done:
            yield pending.pop(ref), ray.get(ref)


def _collect(it, n_cases: int, bar) -> list:
    """The results of ``it`` (``(index, result)`` pairs) in case order; ``bar`` counts them."""
    results: list = [None] * n_cases
    for i, r in it:
        results[i] = r
        bar.note(f"case {i} {r['kind']}: {'+'.join(r['truth_causes']) or 'none'} -> "
                 f"{'+'.join(r['answer_causes']) or 'none'} ({r['explained']}, {r['time_s']:.0f} s)")
        bar.update(1)
    return results


def run_benchmark(n_cases: int = 100, seed: int = 0, duration_s: float = DURATION_S, address: str | None = None,
                  workers: int | None = None, progress: bool = True) -> dict[str, Any]:
    """Draw, simulate and diagnose ``n_cases`` cases; the per-case results and their summary.
    Locally the cases run in the diagnosis' worker pool (``workers`` processes); with
    ``address`` they go to that Ray cluster (:func:`seat_env.sweep.cluster.connect`)."""
    from . import fit
    from ..progress import Progress

    cases = [draw_case(i, seed, duration_s) for i in range(n_cases)]
    t0 = time.perf_counter()
    cluster = None
    with Progress(n_cases, "benchmark diagnosis", "cases", enabled=progress) as bar:
        if address:
            import ray

            from ..sweep.cluster import connect

            info = connect(address)
            cluster = info.line()
            bar.note(cluster)
            try:
                results = _collect(_ray_cases(cases), n_cases, bar)
            finally:
                ray.shutdown()
        else:
            results = _collect(fit.imap_calls(run_case, cases, workers), n_cases, bar)
    wall = time.perf_counter() - t0
    return {"schema": "seat-env/benchmark-diagnosis/1",
            "settings": {"cases": n_cases, "seed": seed, "duration_s": duration_s, "address": address,
                         "cluster": cluster,
                         "workers": None if address else (fit.default_workers() if workers is None else workers),
                         "kind_share": KIND_SHARE, "min_effect_db": MIN_EFFECT_DB, "budget": "quick"},
            "summary": summarise(results, wall), "cases": results}


def _q(v: list, q: float) -> float | None:
    return float(np.quantile(v, q)) if v else None


def summarise(results: list, wall_s: float) -> dict:
    """Rates, confusion, parameter errors, coverage, shrink and time over the cases."""
    by = {k: [r for r in results if r["kind"] == k] for k in KINDS}
    singles = by["effect"] + by["calibration"] + by["sensor"]

    def rate(rs, key):
        return {"n": len(rs), "hits": sum(bool(r[key]) for r in rs),
                "rate": (sum(bool(r[key]) for r in rs) / len(rs)) if rs else None}
    errors = {k: [e["rel_error"] for r in by[k] + by["compound"] for e in r["errors"] if e["part"].startswith(k)]
              for k in ("effect", "calibration", "sensor")}
    covered = [c["inside"] for r in results for c in r["covered"]]
    confusion: dict = {}
    for r in results:
        row = "+".join(r["truth_causes"]) or "none"
        col = "+".join(r["answer_causes"]) or "none"
        confusion.setdefault(row, {}).setdefault(col, 0)
        confusion[row][col] += 1
    shrink = [r["shrink"] for r in results if r["kind"] != "none" and r["shrink"] is not None]
    times = [r["time_s"] for r in results]
    return {"single": rate(singles, "exact"), "single_named": rate(singles, "all_parts"),
            "by_kind": {k: rate(by[k], "exact" if k != "compound" else "all_parts") for k in KINDS if k != "none"},
            "compound_both": rate(by["compound"], "all_parts"),
            "none_false_positive": {"n": len(by["none"]), "hits": sum(bool(r["answer_causes"]) for r in by["none"]),
                                    "rate": (sum(bool(r["answer_causes"]) for r in by["none"]) / len(by["none"]))
                                    if by["none"] else None},
            "complete_with_wrong_cause": sum(bool(r["complete_wrong"]) for r in results),
            "param_rel_error": {k: {"n": len(v), "median": _q(v, 0.5), "p90": _q(v, 0.9)} for k, v in errors.items()},
            "coverage_90": {"n": len(covered), "rate": (sum(covered) / len(covered)) if covered else None},
            "shrink": {"n": len(shrink), "p10": _q(shrink, 0.1), "median": _q(shrink, 0.5), "p90": _q(shrink, 0.9)},
            "time_s": {"median": _q(times, 0.5), "p90": _q(times, 0.9), "max": max(times) if times else None,
                       "wall": round(wall_s, 1)},
            "confusion": confusion}


def _pct(x) -> str:
    return "-" if x is None else f"{100 * x:.0f} %"


def format_benchmark(result: dict) -> str:
    s, st = result["summary"], result["settings"]
    lines = [f"diagnosis benchmark: {st['cases']} cases, seed {st['seed']}, runs of {st['duration_s']:g} s "
             f"(4 fit + 2 held out)", ""]
    for key, label in (("single", "single causes named exactly"), ("compound_both", "compounds with both parts"),
                       ("none_false_positive", "false positives on none")):
        x = s[key]
        lines.append(f"{label:<32} {x['hits']:>3} / {x['n']:<3} {_pct(x['rate'])}")
    for k, x in s["by_kind"].items():
        lines.append(f"  {k:<30} {x['hits']:>3} / {x['n']:<3} {_pct(x['rate'])}")
    lines.append(f"{'complete verdicts, wrong cause':<32} {s['complete_with_wrong_cause']:>3}")
    for k, x in s["param_rel_error"].items():
        med = "-" if x["median"] is None else f"{100 * x['median']:.1f} %"
        p90 = "-" if x["p90"] is None else f"{100 * x['p90']:.1f} %"
        lines.append(f"parameter error, {k:<15} median {med}, 90th pct {p90} (n {x['n']})")
    cov = s["coverage_90"]
    lines.append(f"90 % intervals holding the truth  {_pct(cov['rate'])} (n {cov['n']})")
    sh = s["shrink"]
    if sh["n"]:
        lines.append(f"shrink (not none)                 p10 {_pct(sh['p10'])}, median {_pct(sh['median'])}, "
                     f"p90 {_pct(sh['p90'])}")
    t = s["time_s"]
    lines.append(f"time per case                     median {t['median']:.0f} s, p90 {t['p90']:.0f} s; "
                 f"wall {t['wall']:.0f} s")
    lines += ["", "confusion (truth -> answer: count)"]
    for row, cols in sorted(s["confusion"].items()):
        lines.append(f"  {row:<40} " + ", ".join(f"{c}: {n}" for c, n in sorted(cols.items(), key=lambda p: -p[1])))
    return "\n".join(lines)

"""``run_diagnosis``: where the model and the stand disagree, which missing
effect explains it, and how much, on runs the fit never saw.

Spec ``diagnosis.md``. The steps for measured runs:

1. every run is replayed through the nominal model (its ``a_base`` and
   recorded ``u``, open loop, from rest) and the gap is measured
   (:mod:`.gap`), beside the TFE and s_tx errors;
2. each candidate effect is fitted on the fit runs (:mod:`.fit`), in
   parallel processes;
3. each fitted candidate and the nominal model are compared on the held-out
   runs: the ``--holdout`` runs, or, without them, a stated split of
   ``RUNS_DIR`` (:func:`self_split`; ``self_holdout="loro"`` for
   leave-one-run-out);
4. the noise floor (:mod:`.noise`) sets how much shrink noise explains; the
   verdict is the best held-out candidate if it beats that, else ``none``;
5. the gap is located (:mod:`.where`) on all ``RUNS_DIR`` runs.

Summary-level tables (rows of criteria) go to :mod:`.summary`.
Nothing is written unless everything succeeded.
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from ..atomic import check_target
from ..errors import InputError, RunFormatError
from ..params import PlantParams, load_params
from ..plant.effects import EFFECTS
from . import fit as fitmod
from . import gap, noise, where

SCHEMA = "seat-env/diagnosis/1"
TABLE_SUFFIXES = (".csv", ".yaml", ".yml")


# ------------------------------------------------------------------ inputs

def source_kind(path, what: str = "RUNS_DIR") -> str:
    """``runs`` for a folder, ``table`` for a CSV/YAML table file."""
    p = Path(path)
    if p.is_dir():
        return "runs"
    if p.is_file():
        if p.suffix.lower() in TABLE_SUFFIXES:
            return "table"
        raise InputError(f"{path}: {what} must be a folder of runs or a table (.csv, .yaml)")
    raise InputError(f"{path}: no such folder or table file ({what})")


def _read_runs(folder, what: str):
    from ..runs import read_runs

    try:
        runs = read_runs(folder)
    except RunFormatError as exc:
        if what == "--holdout":
            raise RunFormatError(f"--holdout {exc}") from None
        raise
    for r in runs:
        if not r.load_kg > 0.0:
            raise InputError(f"{folder}/{r.name}.json: load_kg is {r.load_kg:g}; the diagnosis needs the "
                             "mass on the seat (> 0 kg)")
    return runs


def _candidates(effects: Sequence[str] | None) -> list[str]:
    names = list(EFFECTS) if effects is None else list(effects)
    if not names:
        raise InputError("no candidate effects to try")
    for n in names:
        if n not in EFFECTS:
            raise InputError(f"unknown effect {n!r} (known: {', '.join(EFFECTS)})")
    return names


def _plant(plant) -> PlantParams:
    return plant if isinstance(plant, PlantParams) else load_params(plant)


def self_split(rds: Sequence[gap.RunData]) -> tuple[list[int], list[int], str]:
    """The tool's own hold-out when no ``--holdout`` is given: within each
    controller type, runs ordered by (load, base RMS, name), every third run
    held out (round(n/3) of a group of n >= 2, evenly spaced, never the
    first); a group of one is fitted only. With no group of two, the last run
    is held out."""
    n = len(rds)
    if n < 2:
        raise InputError("only one run: give --holdout runs, or at least two runs so that one can be held out")
    hold: list[int] = []
    groups: dict[str, list[int]] = {}
    for i, rd in enumerate(rds):
        groups.setdefault(rd.controller, []).append(i)
    for kind, idx in sorted(groups.items()):
        idx = sorted(idx, key=lambda i: (rds[i].load_kg, rds[i].rms_base, rds[i].name))
        m = len(idx)
        if m < 2:
            continue
        k = max(1, int(round(m / 3)))
        for j in range(k):
            hold.append(idx[min(m - 1, max(1, int((j + 0.5) * m / k)))])
    if not hold:
        hold = [n - 1]
    hold = sorted(set(hold))
    fit_idx = [i for i in range(n) if i not in hold]
    desc = ("split: within each controller type, runs ordered by load, base RMS and name; every third "
            "run held out (none of a type with one run)")
    return fit_idx, hold, desc


# ------------------------------------------------------------------ main entry

def run_diagnosis(runs_dir_or_table, plant: str | PlantParams = "paper", holdout=None, json_out=None,
                  report_dir=None, progress: bool = True, *, workers: int | None = None,
                  budget: fitmod.Budget | None = None, self_holdout: str = "split",
                  effects: Sequence[str] | None = None) -> dict[str, Any]:
    """Diagnose the gap between the model ``plant`` and measured runs (a folder)
    or summary-level criteria (a CSV/YAML table). Returns the JSON document
    (schema ``seat-env/diagnosis/1``); writes it to ``json_out`` and a report
    to ``report_dir`` when given, only after everything succeeded."""
    t_start = time.perf_counter()
    check_target(json_out, "--json")
    check_target(report_dir, "--report", folder=True)
    kind = source_kind(runs_dir_or_table)
    if holdout is not None:
        hk = source_kind(holdout, "--holdout")
        if hk != kind:
            raise InputError(f"{holdout}: --holdout must be a {'folder of runs' if kind == 'runs' else 'table'} "
                             f"like RUNS_DIR")
        if Path(holdout).resolve() == Path(runs_dir_or_table).resolve():
            raise InputError(f"{holdout}: --holdout is RUNS_DIR itself; held-out runs must not be fitted")
    if self_holdout not in ("split", "loro"):
        raise InputError(f"self_holdout must be 'split' or 'loro', got {self_holdout!r}")
    names = _candidates(effects)
    if kind == "table":
        from . import summary

        result, plots = summary.diagnose_table(runs_dir_or_table, plant, holdout, names, progress,
                                               workers, budget)
    else:
        result, plots = diagnose_runs(runs_dir_or_table, plant, holdout, names, progress, workers,
                                      budget or fitmod.STANDARD, self_holdout)
    result["timing"]["total_s"] = round(time.perf_counter() - t_start, 2)
    write_outputs(result, plots, json_out, report_dir)
    return result


def write_outputs(result: dict, plots: dict, json_out, report_dir) -> None:
    if report_dir is not None:
        from . import report

        report.write_report(result, plots, report_dir)
    if json_out is not None:
        from ..atomic import write_json

        write_json(json_out, result)


# ------------------------------------------------------------------ measured runs

def _recs(params_list: Sequence[PlantParams], rds: Sequence[gap.RunData]) -> list[np.ndarray]:
    return gap.replay_records(list(params_list), list(rds)) if rds else []


def diagnose_runs(runs_dir, plant, holdout, names: list[str], progress: bool, workers, budget: fitmod.Budget,
                  self_holdout: str) -> tuple[dict, dict]:
    t0 = time.perf_counter()
    nominal = _plant(plant)
    runs = _read_runs(runs_dir, "RUNS_DIR")
    hold_runs = _read_runs(holdout, "--holdout") if holdout is not None else None
    rds = [gap.prepare(r) for r in runs]
    if hold_runs is not None:
        hrds = [gap.prepare(r) for r in hold_runs]
        folds = [(list(range(len(rds))), None)]          # None: the --holdout runs
        method = "holdout folder: " + str(holdout)
        fit_idx = list(range(len(rds)))
    else:
        hrds = None
        if self_holdout == "loro":
            if len(rds) < 2:
                raise InputError("only one run: leave-one-run-out needs at least two")
            folds = [([j for j in range(len(rds)) if j != i], [i]) for i in range(len(rds))]
            method = "leave-one-run-out over RUNS_DIR (reported parameters: a fit on all runs)"
            fit_idx = list(range(len(rds)))
        else:
            fit_idx, hold_idx, method = self_split(rds)
            folds = [(fit_idx, hold_idx)]
    t_read = time.perf_counter()

    # ---- nominal model on every run of RUNS_DIR (and the --holdout runs)
    nom_recs = _recs([nominal] * len(rds), rds)
    nom_all = gap.compare(rds, nom_recs)
    # ---- candidate fits (a final all-runs fit is added for leave-one-run-out)
    fold_specs = list(folds)
    if self_holdout == "loro" and hrds is None:
        fold_specs.append((list(range(len(rds))), "final"))
    tasks = []
    for e in names:
        for k, (fi, _) in enumerate(fold_specs):
            tasks.append((e, nominal, [rds[i] for i in fi], (e, k)))
    t_fit0 = time.perf_counter()
    fits = fitmod.run_tasks(tasks, budget, workers, progress)
    t_fit = time.perf_counter() - t_fit0
    by = {tuple(f["tag"]): f for f in fits}
    final_k = len(fold_specs) - 1 if (self_holdout == "loro" and hrds is None) else 0

    # ---- held-out evaluation
    if hrds is not None:
        held = hrds
        held_params = {e: [augmented_params(nominal, by[(e, 0)])] * len(hrds) for e in names}
    else:
        held_order = [i for _, hi in folds for i in hi]
        held = [rds[i] for i in held_order]
        held_params = {e: [augmented_params(nominal, by[(e, k)]) for k, (_, hi) in enumerate(folds) for _ in hi]
                       for e in names}
    held_recs_nom = _recs([nominal] * len(held), held)
    nom_hold = gap.compare(held, held_recs_nom)
    held_recs = {e: _recs(held_params[e], held) for e in names}
    cand_hold = {e: gap.compare(held, held_recs[e]) for e in names}
    # the fitted candidates on the fit runs and on every RUNS_DIR run (final parameters)
    final_params = {e: augmented_params(nominal, by[(e, final_k)]) for e in names}
    fit_set = list(fit_idx)
    cand_all = {e: gap.compare(rds, _recs([final_params[e]] * len(rds), rds), with_criteria=False) for e in names}

    # ---- noise floors: smallest over the models tried
    hold_floor_bands = noise.floor_matrix([nom_hold] + [cand_hold[e] for e in names])
    hold_floor_runs, hold_floor = noise.aggregate_floor(hold_floor_bands)
    all_floor_bands = noise.floor_matrix([nom_all] + [cand_all[e] for e in names])
    all_floor_runs, all_floor = noise.aggregate_floor(all_floor_bands)

    # ---- ranking and verdict
    cands = []
    for e in names:
        f = by[(e, final_k)]
        fit_gap = float(np.mean(cand_all[e].run_gap[fit_set]))
        cands.append({"effect": e, "params": _round_params(f["params"]),
                      "fit_gap_db": _r(fit_gap), "holdout_gap_db": _r(cand_hold[e].gap),
                      "params_sd": {k: (_sig(v) if v is not None else None) for k, v in f["sd"].items()},
                      "at_bound": f["at_bound"], "evaluations": int(sum(by[(e, k)]["n_eval"]
                                                                         for k in range(len(fold_specs))))})
        if self_holdout == "loro" and hrds is None:
            cands[-1]["fold_params"] = [_round_params(by[(e, k)]["params"]) for k in range(len(folds))]
    cands.sort(key=lambda c: (c["holdout_gap_db"], c["effect"]))
    best = cands[0]["effect"]
    g0, g1 = nom_hold.gap, cand_hold[best].gap
    se = noise.gap_difference_se(held, [r[:, 0] for r in held_recs_nom], [r[:, 0] for r in held_recs[best]])
    thr = noise.verdict_threshold(hold_floor)
    named = (g0 - g1) > thr
    runner = cands[1] if len(cands) > 1 else None
    verdict = {"effect": best if named else "none", "gap_before_db": _r(g0),
               "gap_after_db": _r(g1 if named else g0), "shrink": _r(1.0 - g1 / g0 if named and g0 > 0 else 0.0),
               "threshold_db": _r(thr), "noise_floor_db": _r(hold_floor),
               "best_candidate": {"effect": best, "gap_after_db": _r(g1),
                                  "shrink": _r(1.0 - g1 / g0 if g0 > 0 else 0.0)},
               "runner_up": ({"effect": runner["effect"], "holdout_gap_db": runner["holdout_gap_db"]}
                             if runner else None),
               "rule": (f"the best held-out candidate is named when it lowers the held-out gap by more than "
                        f"max({noise.FLOOR_SHARE:g} x held-out noise floor, {noise.ABS_MIN_DB:g} dB); else none")}
    if named and runner is not None:
        verdict["ambiguous"] = bool(runner["holdout_gap_db"] - cands[0]["holdout_gap_db"] <= thr)
        excess = g0 - hold_floor
        verdict["explained_excess"] = _r((g0 - g1) / excess) if excess > 0 else None

    # ---- where (on every RUNS_DIR run, nominal model)
    prof, prof_floor = where.band_profile(nom_all.band_abs, all_floor_bands)
    lo, hi = where.locate_band(prof, prof_floor)
    worst_runs = where.locate_runs(nom_all.names, nom_all.run_gap, all_floor_runs)
    ctrl, groups = where.locate_controller([rd.controller for rd in rds], nom_all.run_gap, all_floor_runs)
    time_s, time_info = where.locate_time(rds, [r[:, 0] for r in nom_recs])
    signed = float(np.nanmean(nom_all.band_signed[:, lo:hi + 1]))
    where_doc = {"band_hz": [gap.nominal_centre(lo), gap.nominal_centre(hi)], "runs": worst_runs,
                 "controller": ctrl, "time_s": time_s,
                 "summary": _where_words(signed, lo, hi, ctrl, worst_runs, nom_all.gap, all_floor, time_s),
                 "band_edges_hz": [_r(gap.EDGES[lo, 0], 3), _r(gap.EDGES[hi, 1], 3)],
                 "band_regions_hz": [[gap.nominal_centre(a), gap.nominal_centre(b)]
                                     for a, b in where.band_regions(prof, prof_floor)],
                 "mean_signed_db": _r(signed), "controller_groups": _round_tree(groups),
                 "time_windows": _round_tree(time_info)}

    # ---- per-run tables
    meas_all = [gap.measured_criteria(rd) for rd in rds]
    per_run = []
    for i, rd in enumerate(rds):
        m, c = meas_all[i], nom_all.criteria[i]
        per_run.append({"run": rd.name, "controller": rd.controller, "load_kg": rd.load_kg,
                        "rms_ms2": _r(rd.rms_base), "fit": i in fit_set, "gap_db": _r(nom_all.run_gap[i]),
                        "floor_db": _r(all_floor_runs[i]),
                        "measured": _crit(m), "nominal": _crit(c),
                        "tfe_err": _r(c["tfe"] / m["tfe"] - 1.0), "s_tx_err": _r(c["s_tx_mm"] / m["s_tx_mm"] - 1.0)})
    holdout_rows = []
    for i, rd in enumerate(held):
        m = gap.measured_criteria(rd)
        holdout_rows.append({"run": rd.name, "measured": _crit(m), "nominal": _crit(nom_hold.criteria[i]),
                             "augmented": _crit(cand_hold[best].criteria[i]),
                             "gap_nominal_db": _r(nom_hold.run_gap[i]),
                             "gap_augmented_db": _r(cand_hold[best].run_gap[i])})
    t_total = time.perf_counter() - t0
    result = {
        "schema": SCHEMA,
        "where": where_doc,
        "candidates": cands,
        "verdict": verdict,
        "holdout": holdout_rows,
        "augmented_effect": best,
        "holdout_method": method,
        "holdout_runs": [rd.name for rd in held],
        "fit_runs": [rds[i].name for i in fit_set],
        "input": {"kind": "runs", "runs_dir": str(runs_dir), "holdout": None if holdout is None else str(holdout),
                  "plant": plant if isinstance(plant, str) else "<PlantParams>", "runs": len(rds),
                  "holdout_runs": len(held)},
        "gap": {"definition": "Welch H1 (Hann, %g s segments, 50 %% overlap, first %g s dropped) of measurement and "
                              "model on the same segments; mean |20 log10(T_model/T_meas)| over the excited bins of "
                              "each one-third-octave band 0.5-10 Hz; RMS over bands; mean over runs"
                              % (gap.SEG_S, gap.SKIP_S),
                "gap_db": _r(nom_all.gap), "noise_floor_db": _r(all_floor),
                "tfe_err_mean_abs": _r(float(np.mean([abs(r["tfe_err"]) for r in per_run]))),
                "s_tx_err_mean_abs": _r(float(np.mean([abs(r["s_tx_err"]) for r in per_run]))),
                "bands": {"centres_hz": list(gap.NOMINAL), "nominal_gap_db": _rl(prof),
                          "noise_floor_db": _rl(prof_floor),
                          "best_candidate_gap_db": _rl(np.nanmean(cand_all[best].band_abs, axis=0)),
                          "holdout_nominal_db": _rl(np.nanmean(nom_hold.band_abs, axis=0)),
                          "holdout_best_db": _rl(np.nanmean(cand_hold[best].band_abs, axis=0)),
                          "holdout_floor_db": _rl(np.nanmean(hold_floor_bands, axis=0))},
                "runs": per_run},
        "noise": {"method": "delete-one-segment jackknife of the paired per-bin dB error, as expected |error| "
                            "(sd x sqrt(2/pi)), smallest over the nominal and fitted models, aggregated like the gap",
                  "fit_runs_db": _r(all_floor), "holdout_db": _r(hold_floor), "threshold_db": _r(thr),
                  "difference_se_db": _r(se),
                  "difference_se_note": "jackknife SE over Welch segments of the held-out gap difference "
                                        "(nominal - best); information only, not part of the rule"},
        "fit": {"budget": budget.as_dict(), "parameter_space": "unit box; log scale for ranges of a decade or more",
                "search": "start design (even grid for one parameter, Latin hypercube otherwise), then "
                          "least_squares (trf, bounded) from the best distinct starts",
                "workers": fitmod.default_workers() if workers is None else int(workers)},
        "timing": {"read_s": _r(t_read - t0, 2), "fit_s": _r(t_fit, 2), "diagnosis_s": _r(t_total, 2)},
    }
    result["line"] = headline(result)
    plots = {"kind": "runs", "held": held, "held_T": {"nominal": nom_hold.T_model, "augmented": cand_hold[best].T_model},
             "held_recs": {"nominal": held_recs_nom, "augmented": held_recs[best]}, "best": best}
    return result, plots


def augmented_params(nominal: PlantParams, fit_result: dict) -> PlantParams:
    from ..plant.effects import apply_effects

    return apply_effects(nominal, {fit_result["effect"]: fit_result["params"]})


# ------------------------------------------------------------------ words

def _fmt_band(lo: int, hi: int) -> str:
    a, b = gap.nominal_centre(lo), gap.nominal_centre(hi)
    return f"{a:g} Hz" if lo == hi else f"{a:g}-{b:g} Hz"


def _ctrl_words(ctrl: str) -> str:
    return {"constant": "in constant-voltage runs", "skyhook": "in sky-hook runs"}.get(ctrl, "under all controllers")


def _where_words(signed: float, lo: int, hi: int, ctrl: str, worst: list, g: float, floor: float, time_s) -> str:
    sense = "over-predicts" if signed > 0 else "under-predicts"
    txt = (f"the model {sense} transmissibility at {_fmt_band(lo, hi)} {_ctrl_words(ctrl)} "
           f"(gap {g:.2f} dB against a noise floor of {floor:.2f} dB; largest in {', '.join(worst)})")
    if time_s:
        txt += f"; the gap grows from {time_s[0]:g} s on"
    if g <= 2 * floor:
        txt += "; this is within what the measurement noise explains"
    return txt


def describe_effect(effect: str, params: dict) -> str:
    p = params
    if effect == "control_delay":
        return f"a {1e3 * p['delay_s']:.0f} ms control delay"
    if effect == "human_body":
        return (f"a seated body ({100 * p['body_mass_ratio']:.0f} % of the load on a {p['body_f_hz']:.1f} Hz mode, "
                f"damping ratio {p['body_zeta']:.2f})")
    if effect == "stiction":
        return f"stiction ({p['f_stiction']:.0f} N breakaway, Stribeck velocity {1e3 * p['v_stribeck']:.1f} mm/s)"
    if effect == "free_play":
        return f"{1e3 * p['free_play_m']:.2f} mm of free play in the damper mount"
    if effect == "mount_compliance":
        return f"compliant damper mounts (k {p['k_mount']:.3g} N/m, c {p['c_mount']:.0f} N s/m)"
    return f"{effect} ({', '.join(f'{k}={v:.3g}' for k, v in p.items())})"


def headline(result: dict) -> str:
    w, v = result["where"], result["verdict"]
    first = w["summary"].split(" (")[0]
    if v["effect"] == "none":
        b = v["best_candidate"]
        line = (f"{first}; no candidate explains it beyond noise on held-out data "
                f"(best, {b['effect']}, shrinks the held-out gap by {100 * b['shrink']:.0f} %, "
                f"threshold {v['threshold_db']:.2f} dB)")
    else:
        c = next(c for c in result["candidates"] if c["effect"] == v["effect"])
        line = (f"{first}; {describe_effect(v['effect'], c['params'])} explains {100 * v['shrink']:.0f} % of it "
                f"on held-out {'rows' if result['input']['kind'] == 'table' else 'runs'} "
                f"({v['gap_before_db']:.2f} -> {v['gap_after_db']:.2f} dB)")
    parts = []
    crits = (v.get("by_criterion") or {}) if v["effect"] == "none" else {}
    for crit, bc in crits.items():
        name = "TFE" if crit == "tfe" else "s_tx"
        other = "s_tx" if crit == "tfe" else "TFE"
        before, floor = bc["gap_before_db"], bc["noise_floor_db"]
        if bc["beyond_noise"]:
            parts.append(f"{name}: {bc['best']} explains {100 * bc['shrink']:.0f} % "
                         f"({before:.2f} -> {bc['gap_after_db']:.2f} dB)")
            continue
        if before <= 2 * floor:
            parts.append(f"{name}: within noise ({before:.2f} dB, floor {floor:.2f} dB)")
            continue
        e_any, g_any = next(iter(bc["holdout_gap_db"].items()))
        if before - g_any > bc["threshold_db"] and e_any not in bc["admissible"]:
            parts.append(f"{name}: {before:.2f} dB unexplained (floor {floor:.2f} dB); {e_any} would lower it to "
                         f"{g_any:.2f} dB but spoils {other}")
        else:
            parts.append(f"{name}: {before:.2f} dB unexplained by any candidate (floor {floor:.2f} dB)")
    if parts:
        line += "; by criterion on held-out rows, " + "; ".join(parts)
    return line


# ------------------------------------------------------------------ rounding

def _r(x, nd: int = 4):
    if x is None:
        return None
    x = float(x)
    return None if not math.isfinite(x) else round(x, nd)


def _rl(a) -> list:
    return [_r(v) for v in np.asarray(a, dtype=float)]


def _sig(x: float, n: int = 4) -> float:
    if x == 0 or not math.isfinite(x):
        return float(x) if math.isfinite(x) else None
    return float(f"{x:.{n}g}")


def _round_params(p: dict) -> dict:
    return {k: _sig(float(v), 5) for k, v in p.items()}


def _crit(c: dict) -> dict:
    return {"tfe": _r(c["tfe"]), "s_tx_mm": _r(c["s_tx_mm"], 2)}


def _round_tree(obj):
    if isinstance(obj, dict):
        return {k: _round_tree(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_round_tree(v) for v in obj]
    if isinstance(obj, float):
        return _r(obj)
    return obj

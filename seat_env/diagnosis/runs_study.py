"""Measured runs as a :class:`~seat_env.diagnosis.search.Study`.

Every run is replayed through a model (its ``a_base`` and recorded ``u``, open
loop, from rest). The fit problems are the fit runs of each fold
(:class:`~seat_env.diagnosis.fit.RunsProblem`: band and criteria residuals);
a model is scored on the held-out runs: the ``--holdout`` runs, or, without
them, a stated split of ``RUNS_DIR`` (:func:`self_split`; ``loro`` for
leave-one-run-out, whose reported parameters come from a further fit on all
runs). Noise floors (:mod:`.noise`, :mod:`.criteria`): per run, band and
criterion, the smallest over the models tried.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from ..errors import InputError, RunFormatError
from ..memory import DIAGNOSE_BYTES_PER_SAMPLE, check_memory
from ..runs import check_disjoint
from ..params import PlantParams
from ..plant.kernel import TRAJECTORY
from ..sensor_chain import IDEAL
from . import fit as fitmod
from . import criteria, gap, noise, phase
from .search import Score, Thresholds, threshold


def read_runs(folder, what: str):
    from ..runs import read_runs as _read

    try:
        runs = _read(folder)
    except RunFormatError as exc:
        if what == "--holdout":
            raise RunFormatError(f"--holdout {exc}") from None
        raise
    for run in runs:
        if not run.load_kg > 0.0:
            raise InputError(f"{folder}/{run.name}.json: load_kg is {run.load_kg:g}; the diagnosis needs the "
                             "mass on the seat (> 0 kg)")
    return runs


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


def fold_plan(rds: list, hrds: list | None, self_holdout: str) -> tuple[list, str, list, bool]:
    """``(folds, method, fit_idx, has_final)``: each fold's fit runs and held-out runs
    (``None``: the ``--holdout`` runs), how the hold-out was made, the runs any fit sees,
    and whether a last fit on all runs follows the folds (leave-one-run-out)."""
    if hrds is not None:
        return [(list(range(len(rds))), None)], "holdout folder", list(range(len(rds))), False
    if self_holdout == "loro":
        if len(rds) < 2:
            raise InputError("only one run: leave-one-run-out needs at least two")
        folds = [([j for j in range(len(rds)) if j != i], [i]) for i in range(len(rds))]
        return (folds, "leave-one-run-out over RUNS_DIR (reported parameters: a fit on all runs)",
                list(range(len(rds))), True)
    fit_idx, hold_idx, method = self_split(rds)
    return [(fit_idx, hold_idx)], method, fit_idx, False


class RunsStudy:
    kind = "runs"

    def __init__(self, nominal: PlantParams, rds: list, hrds: list | None, self_holdout: str,
                 criteria_weight: float = 1.0, chains: Sequence | None = None):
        self.nominal, self.rds, self.hrds = nominal, rds, hrds
        self.folds, self.method, self.fit_idx, self.has_final = fold_plan(rds, hrds, self_holdout)
        n_prob = len(self.folds) + int(self.has_final)
        self.chains = list(chains) if chains is not None else [IDEAL] * n_prob
        probs = [fitmod.RunsProblem([gap.with_chain(rds[i], self.chains[k]) for i in fi], criteria_weight)
                 for k, (fi, _) in enumerate(self.folds)]
        if self.has_final:
            probs.append(fitmod.RunsProblem([gap.with_chain(rd, self.chains[-1]) for rd in rds], criteria_weight))
        self.problems = probs
        self.held_fold = ([0] * len(hrds) if hrds is not None
                          else [k for k, (_, hi) in enumerate(self.folds) for _ in hi])
        self.held = self.held_through(self.chains)
        self.meas = np.array([[c["tfe"], c["s_tx_mm"]] for c in map(gap.measured_criteria, self.held)])

    def held_through(self, chains: Sequence) -> list:
        """The held-out runs, each through the chain of its fold (``chains`` per problem)."""
        raw = list(self.hrds) if self.hrds is not None else [self.rds[i] for _, hi in self.folds for i in hi]
        return [gap.with_chain(rd, chains[k]) for rd, k in zip(raw, self.held_fold)]

    def evaluate(self, fold_params: Sequence[PlantParams], held: list | None = None) -> Score:
        """The model on the held-out runs (``held``: other copies of them, e.g. through
        another chain)."""
        held = self.held if held is None else held
        plist = [fold_params[k] for k in self.held_fold]
        recs = gap.replay_records(plist, held)
        comp = gap.compare(held, recs)
        vals = np.array([[c["tfe"], c["s_tx_mm"]] for c in comp.criteria])
        with np.errstate(all="ignore"):
            rel = vals / self.meas - 1.0
        return Score(comp.gap, comp.crit_gap, comp.crit_err, rel, (comp, recs), phase=comp.phase_gap)

    def thresholds(self, scores: Sequence[Score]) -> Thresholds:
        comps = [s.detail[0] for s in scores]
        _, band_floor = noise.aggregate_floor(noise.floor_matrix(comps))
        with np.errstate(all="ignore"):
            cf = np.nanmin(np.array([c.crit_floor for c in comps]), axis=0)
        crit_floor = float(np.nanmean(np.sqrt(np.nanmean(cf ** 2, axis=1)))) if cf.size else float("nan")
        with np.errstate(all="ignore"):
            pf = np.nanmin(np.array([c.phase_floor for c in comps]), axis=0)
        _, phase_floor = noise.aggregate_floor(pf)
        return Thresholds(band_floor, crit_floor, threshold(band_floor), threshold(crit_floor),
                          phase_floor, threshold(phase_floor))


# ------------------------------------------------------------------ the diagnosis of measured runs

def read_inputs(runs_dir, holdout, workers) -> tuple[list, list | None]:
    """The runs and held-out runs as data, refused past the memory budget before anything
    else is allocated (the chain fit, the replays and the workers scale with the samples)."""
    runs = read_runs(runs_dir, "RUNS_DIR")
    hold_runs = read_runs(holdout, "--holdout") if holdout is not None else None
    if hold_runs is not None:
        check_disjoint(runs, hold_runs, "--holdout")
    n_samples = sum(run.t.size for run in runs + (hold_runs or []))
    processes = 1 + (fitmod.default_workers() if workers is None else max(1, int(workers)))
    check_memory(n_samples * DIAGNOSE_BYTES_PER_SAMPLE * processes,
                 f"diagnose: {len(runs) + len(hold_runs or [])} runs, {n_samples} samples, {processes} processes",
                 "diagnose fewer or shorter runs, or give --workers 1")
    return runs, hold_runs


def sensor_stage(rds: list, hrds: list | None, self_holdout: str, sensors_file=None):
    """The measurement chain the plant is compared through: a ``--sensors`` file, or fitted."""
    from . import sensors

    folds, _, _, has_final = fold_plan(rds, hrds, self_holdout)
    if sensors_file is not None:
        from ..sensor_chain import read_sensors

        return sensors.given_stage(read_sensors(sensors_file), sensors_file, rds, hrds, folds, has_final)
    return sensors.fit_stage(rds, hrds, folds, has_final)


def sensor_verdict(study: "RunsStudy", stage, res, verdict: dict) -> None:
    """Put the accepted sensor components in front of the verdict's components, each with the
    held-out gap of the nominal plant through the chain so far, and judge the gap from the
    record as it is (the chain not applied)."""
    from . import sensors
    from . import verdict as verdictmod
    from .words import r

    comps = sensors.component_docs(stage)
    if not comps:
        return
    n_held = len(study.problems) - int(study.has_final)
    nominal = [study.nominal] * n_held
    raw = study.evaluate(nominal, held=study.held_through([IDEAL] * len(stage.chains)))
    for u, c in enumerate(comps, start=1):
        held = study.held_through([sensors.restrict(ch, stage.accepted[:u]) for ch in stage.chains])
        sc = res.nominal if u == len(comps) else study.evaluate(nominal, held=held)
        c["holdout_gap_db"], c["holdout_criteria_gap_db"] = r(sc.band), r(sc.crit)
    verdictmod.merge_sensors(verdict, comps, raw, res)


def plant_intervals(study: "RunsStudy", res, verdict: dict) -> None:
    """90 % intervals of the accepted plant components' parameters by a one-step bootstrap over
    segments and blocks of the fit runs (:mod:`.intervals`)."""
    from . import intervals
    from .words import sig

    best = res.best
    if best is None:
        return
    iv = intervals.plant_intervals(study.problems[-1], best.model, best.final["params"], study.nominal)
    for c in verdict["components"]:
        if c["kind"] in ("effect", "calibration"):
            c["params_interval"] = {k: [sig(x, 5) for x in iv[k]["interval"]] for k in c["params"] if k in iv}
            c["params_sd_bootstrap"] = {k: sig(iv[k]["sd"], 4) for k in c["params"] if k in iv}
            c["interval_method"] = "one-step bootstrap over segments and blocks of the fit runs"


def diagnose(runs_dir, nominal: PlantParams, holdout, singles, progress: bool, workers, budget: fitmod.Budget,
             self_holdout: str, max_components: int, sensors_file=None) -> tuple[dict, dict, "object"]:
    """Read, fit the measurement chain, locate, search, judge: the result document (without
    the input block), the report's plot data and the search result."""
    import time

    from . import search as searchmod
    from . import verdict as verdictmod

    t0 = time.perf_counter()
    runs, hold_runs = read_inputs(runs_dir, holdout, workers)
    rds = [gap.prepare(run) for run in runs]
    hrds = [gap.prepare(run) for run in hold_runs] if hold_runs is not None else None
    stage = sensor_stage(rds, hrds, self_holdout, sensors_file)
    study = RunsStudy(nominal, rds, hrds, self_holdout, chains=stage.chains)
    if hold_runs is not None:
        study.method = f"holdout folder: {holdout}"
    t_read = time.perf_counter()
    res = searchmod.search(study, singles, budget, workers, progress, max_components=max_components)
    t_fit = time.perf_counter() - t_read
    verdict = verdictmod.build(res, "runs")
    plant_intervals(study, res, verdict)
    sensor_verdict(study, stage, res, verdict)
    result, plots, final_params = _document(study, stage, res, verdict, budget, workers)
    verdictmod.add_command_delay(verdict, result["command"])
    result["timing"] = {"read_s": round(t_read - t0, 2), "fit_s": round(t_fit, 2),
                        "diagnosis_s": round(time.perf_counter() - t0, 2)}
    return result, plots, (res, study, final_params, stage)


def _document(study: "RunsStudy", stage, res, verdict: dict, budget, workers) -> tuple[dict, dict, PlantParams]:
    """The result document of a search on measured runs, its plot data and the final plant."""
    from .words import r

    rds, nominal, th = study.rds, study.nominal, res.thresholds
    chained = [gap.with_chain(rd, stage.reported) for rd in rds]
    # ---- the nominal (as recorded) and the final model (through the chain) on every RUNS_DIR run
    nom_recs = gap.replay_records([nominal] * len(rds), rds)
    nom_all = gap.compare(rds, nom_recs)
    best = res.best
    final_params = best.params(nominal, len(study.problems) - 1) if best is not None else nominal
    fin_all = gap.compare(chained, gap.replay_records([final_params] * len(rds), chained), with_criteria=False)
    all_floor_bands = noise.floor_matrix([nom_all, fin_all])
    all_floor_runs, all_floor = noise.aggregate_floor(all_floor_bands)

    where_doc, prof, prof_floor = _where(rds, nom_all, nom_recs, all_floor_bands, all_floor_runs, all_floor)
    cands = _candidates(res, study, chained, nominal)
    steps = [[{"model": f.label, "holdout_gap_db": r(f.score.band), "holdout_criteria_gap_db": r(f.score.crit),
               "passed": bool(ok)} for f, ok in step] for step in res.steps]

    fin_score = best.score if best is not None else res.nominal
    nom_hold, aug_hold = res.nominal.detail[0], fin_score.detail[0]
    holdout_rows = _holdout_rows(study.held, nom_hold, aug_hold)
    per_run = _per_run(rds, nom_all, all_floor_runs, study.fit_idx)
    hold_comps = [s.detail[0] for s in [res.nominal] + [f.score for f in res.singles]]
    hold_floor_bands = noise.floor_matrix(hold_comps)
    with np.errstate(all="ignore"):
        hold_phase_floor = np.nanmin(np.array([c.phase_floor for c in hold_comps]), axis=0)
    result = {
        "where": where_doc,
        "candidates": cands,
        "verdict": verdict,
        "steps": steps,
        "holdout": holdout_rows,
        "augmented_effect": "+".join(c.label for c in best.model) if best is not None else "none",
        "holdout_method": study.method,
        "holdout_runs": [rd.name for rd in study.held],
        "fit_runs": [rds[i].name for i in study.fit_idx],
        "gap": _gap_doc(nom_all, fin_all, nom_hold, aug_hold, hold_floor_bands, prof, prof_floor, all_floor,
                        per_run),
        **_method_docs(th, all_floor, budget, workers),
        "sensors": stage.doc,
        "phase": _phase_doc(nom_hold, aug_hold, hold_phase_floor, th),
        "command": phase.command_evidence(chained, study.held),
    }
    plots = {"kind": "runs", "held": study.held,
             "held_T": {"nominal": nom_hold.T_model, "augmented": aug_hold.T_model},
             "held_recs": {"nominal": res.nominal.detail[1], "augmented": fin_score.detail[1]},
             "best": result["augmented_effect"]}
    return result, plots, final_params


def _gap_doc(nom_all, fin_all, nom_hold, aug_hold, hold_floor_bands, prof, prof_floor, all_floor,
             per_run: list) -> dict:
    """The document's ``gap`` section: its definition, the nominal gap and its bands."""
    from .words import r, rl

    return {"definition": "Welch H1 (Hann, %g s segments, 50 %% overlap, first %g s dropped) of measurement "
                          "and model on the same segments; mean |20 log10(T_model/T_meas)| over the excited bins "
                          "of each one-third-octave band 0.5-10 Hz; RMS over bands; mean over runs. Criteria gap: "
                          "RMS of the dB errors of TFE and s_tx (x_rel low-passed at %g Hz on both sides), mean "
                          "over runs" % (gap.SEG_S, gap.SKIP_S, criteria.LP_HZ),
           "gap_db": r(nom_all.gap), "criteria_gap_db": r(nom_all.crit_gap), "noise_floor_db": r(all_floor),
           "tfe_err_mean_abs": r(float(np.mean([abs(x["tfe_err"]) for x in per_run]))),
           "s_tx_err_mean_abs": r(float(np.mean([abs(x["s_tx_err"]) for x in per_run]))),
           "bands": {"centres_hz": list(gap.NOMINAL), "nominal_gap_db": rl(prof),
                     "noise_floor_db": rl(prof_floor),
                     "best_candidate_gap_db": rl(np.nanmean(fin_all.band_abs, axis=0)),
                     "holdout_nominal_db": rl(np.nanmean(nom_hold.band_abs, axis=0)),
                     "holdout_best_db": rl(np.nanmean(aug_hold.band_abs, axis=0)),
                     "holdout_floor_db": rl(np.nanmean(hold_floor_bands, axis=0))},
           "runs": per_run}


def _holdout_rows(held: list, nom_hold, aug_hold) -> list[dict]:
    from .words import crit, r

    rows = []
    for i, rd in enumerate(held):
        rows.append({"run": rd.name, "measured": crit(gap.measured_criteria(rd)), "nominal": crit(nom_hold.criteria[i]),
                     "augmented": crit(aug_hold.criteria[i]),
                     "gap_nominal_db": r(nom_hold.run_gap[i]), "gap_augmented_db": r(aug_hold.run_gap[i])})
    return rows


def _per_run(rds: list, nom_all, floor_runs: np.ndarray, fit_idx: list) -> list[dict]:
    from .words import crit, r

    rows = []
    for i, rd in enumerate(rds):
        m, c = gap.measured_criteria(rd), nom_all.criteria[i]
        rows.append({"run": rd.name, "controller": rd.controller, "load_kg": rd.load_kg,
                     "rms_ms2": r(rd.rms_base), "fit": i in fit_idx, "gap_db": r(nom_all.run_gap[i]),
                     "floor_db": r(floor_runs[i]), "measured": crit(m), "nominal": crit(c),
                     "tfe_err": r(c["tfe"] / m["tfe"] - 1.0), "s_tx_err": r(c["s_tx_mm"] / m["s_tx_mm"] - 1.0)})
    return rows


def _method_docs(th, all_floor: float, budget, workers) -> dict:
    """The ``noise`` and ``fit`` blocks: how the floors and the fits were made."""
    from .words import r

    return {
        "noise": {"method": "bands: delete-one-segment jackknife of the paired per-bin dB error, as expected |error| "
                            "(sd x sqrt(2/pi)), smallest over the nominal and the single candidates, aggregated like "
                            "the gap; criteria: delete-one-block (10 s) jackknife of the paired dB error, with the "
                            "sensors' noise bias (from each channel's level above 50 Hz) in quadrature; phase: as the "
                            "bands, for the phase of the transmissibility",
                  "holdout_db": r(th.band_floor), "holdout_criteria_db": r(th.crit_floor),
                  "holdout_phase_db": r(th.phase_floor), "fit_runs_db": r(all_floor), "threshold_db": r(th.band),
                  "criteria_threshold_db": r(th.crit), "phase_threshold_db": r(th.phase)},
        "fit": {"budget": budget.as_dict(), "parameter_space": "unit box; log scale for ranges of a decade or more",
                "search": "the measurement chain first (from the kinematic identity alone); then single candidates "
                          "(effects in their template form, calibration keys), then compound models refitted "
                          "together from the current optimum and from a fresh joint start design (at most 3 "
                          "components), each accepted component's other forms, a backward step; every fit: start "
                          "design (even grid for one parameter, Latin hypercube otherwise), then least_squares (trf, "
                          "bounded) from the best distinct starts, on band and criteria residuals",
                "workers": fitmod.default_workers() if workers is None else int(workers)},
    }


def _phase_doc(nom: "gap.Comparison", aug: "gap.Comparison", floor: np.ndarray, th) -> dict:
    """Phase evidence on the held-out runs (:mod:`.phase`): per band and as a gap beside the
    magnitude gap, for the nominal (through the chain) and the final model."""
    from .words import r, rl

    def mean(a):
        with np.errstate(all="ignore"):
            return rl(np.nanmean(a, axis=0))
    return {"definition": "per bin the phase of S_b,model / S_b,measured (T) and the complex log ratio for x_rel "
                          "(x_rel / a_base), mean |.| over each band's excited bins in dB-equivalents (8.69 dB per "
                          "radian), RMS over bands, mean over runs; floors: delete-one-segment jackknife, expected "
                          "|error|, smallest over the models tried",
            "centres_hz": list(gap.NOMINAL),
            "transmissibility": {"nominal_gap_db": r(nom.phase_gap), "final_gap_db": r(aug.phase_gap),
                                 "noise_floor_db": r(th.phase_floor), "threshold_db": r(th.phase),
                                 "nominal_deg": mean(nom.phase_deg), "final_deg": mean(aug.phase_deg),
                                 "nominal_bands_db": mean(nom.phase_abs), "final_bands_db": mean(aug.phase_abs),
                                 "floor_bands_db": mean(floor)},
            "x_rel_over_a_base": {"nominal_gap_db": r(nom.xb_gap), "final_gap_db": r(aug.xb_gap),
                                  "noise_floor_db": r(nom.xb_floor_db), "nominal_bands_db": mean(nom.xb_abs),
                                  "final_bands_db": mean(aug.xb_abs)}}


def _where(rds, nom_all, nom_recs, all_floor_bands, all_floor_runs, all_floor):
    """``where``: band, runs, controller and time of the nominal model's gap on every run."""
    from . import where
    from .words import r, round_tree

    prof, prof_floor = where.band_profile(nom_all.band_abs, all_floor_bands)
    lo, hi = where.locate_band(prof, prof_floor)
    worst_runs = where.locate_runs(nom_all.names, nom_all.run_gap, all_floor_runs)
    ctrl, groups = where.locate_controller([rd.controller for rd in rds], nom_all.run_gap, all_floor_runs)
    time_s, time_info = where.locate_time(rds, [rec[:, TRAJECTORY.a_seat] for rec in nom_recs])
    signed = float(np.nanmean(nom_all.band_signed[:, lo:hi + 1]))
    where_doc = {"band_hz": [gap.nominal_centre(lo), gap.nominal_centre(hi)], "runs": worst_runs,
                 "controller": ctrl, "time_s": time_s,
                 "summary": where_words(signed, lo, hi, ctrl, worst_runs, nom_all.gap, all_floor, time_s),
                 "band_edges_hz": [r(gap.EDGES[lo, 0], 3), r(gap.EDGES[hi, 1], 3)],
                 "band_regions_hz": [[gap.nominal_centre(a), gap.nominal_centre(b)]
                                     for a, b in where.band_regions(prof, prof_floor)],
                 "mean_signed_db": r(signed), "controller_groups": round_tree(groups),
                 "time_windows": round_tree(time_info)}
    return where_doc, prof, prof_floor


def _candidates(res, study, rds, nominal) -> list[dict]:
    """Every single candidate, best held-out band gap first, with its fit on the fit runs."""
    from .words import candidate_doc, r

    fit_rds = [rds[i] for i in study.fit_idx]
    docs = []
    for f in sorted(res.singles, key=lambda f: (f.score.band, f.label)):
        replayed = gap.replay_records([f.params(nominal, len(f.fits) - 1)] * len(fit_rds), fit_rds)
        fit_gap = float(np.mean(gap.compare(fit_rds, replayed, with_criteria=False).run_gap))
        holdout = {"holdout_gap_db": r(f.score.band), "holdout_criteria_gap_db": r(f.score.crit)}
        docs.append(candidate_doc(f, fit_gap, holdout, study.has_final))
    return docs


def where_words(signed: float, lo: int, hi: int, ctrl: str, worst: list, g: float, floor: float, time_s) -> str:
    from .words import ctrl_words, fmt_band

    sense = "over-predicts" if signed > 0 else "under-predicts"
    txt = (f"the model {sense} transmissibility at {fmt_band(gap.nominal_centre(lo), gap.nominal_centre(hi))} "
           f"{ctrl_words(ctrl)} (gap {g:.2f} dB against a noise floor of {floor:.2f} dB; largest in "
           f"{', '.join(worst)})")
    if time_s:
        txt += f"; the gap grows from {time_s[0]:g} s on"
    if g <= 2 * floor:
        txt += "; this is within what the measurement noise explains"
    return txt

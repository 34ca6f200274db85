"""Summary-level data: a table of criteria rows in place of measured runs.

Spec ``diagnosis.md``, "Summary-level data". A table (CSV or YAML) holds rows
``load_kg, controller, rms_ms2, tfe, s_tx_mm`` (optional ``u`` for a constant
row, optional ``name``); ``controller`` is ``constant`` (voltage ``u``,
default the plant's ``u_min``) or ``skyhook`` (the plant's ``g_sky``,
``u_min``, ``u_max``). YAML: a list of such mappings, or a mapping whose
``rows`` is that list.

Model side: every row is simulated closed loop under band-limited white noise
(0.5-10 Hz) of the row's RMS, :data:`SEEDS` seeds of :data:`DURATION_S` s each,
with the benchmark's setup (:data:`seat_env.benchmark.paper.BENCH_SETUP`, the
same run length and setup the paper preset was calibrated with: s_tx, a
peak-to-peak value, grows with the run's length); the row's model criteria
are the means over seeds.

Summary gap (dB): RMS over rows and both criteria of
``20 log10(model / measured)``. Candidates (:mod:`.candidates`) are fitted to
the rows' dB errors divided by their noise ``sigma`` (below; the
maximum-likelihood fit), and the compound search (:mod:`.search`) ranks and
judges models by the unweighted summary gap on held-out rows
(:class:`TableStudy`).

Noise: a measured criterion is one test, i.e. one random realisation, so it
scatters like a single simulated run: its standard deviation is the
seed-to-seed standard deviation ``sd`` of the simulated criterion; the model's
mean over ``n`` seeds adds ``sd / sqrt(n)``; the table's rounding (0.001 for
TFE, 0.1 mm for s_tx) adds ``step / sqrt(12)``; a stated transducer tolerance
of 2 % (1 SD, :data:`TOL_TFE`, :data:`TOL_STX`) adds ``tol * value``. In dB,
``sigma = 8.69 * sqrt(sd^2 (1 + 1/n) + step^2 / 12 + (tol value)^2) / value``.
The noise floor is the RMS of ``sigma`` over rows and criteria (the expected
gap of a model right but for noise).

Hold-out: the ``--holdout`` table's rows; without one, leave-one-row-out
(each row predicted by a fit on the others; the reported parameters come from
a further fit on all rows).
"""

from __future__ import annotations

import csv
import io
import math
import time
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Sequence

import numpy as np

from .. import metrics
from ..benchmark.paper import BENCH_DURATION_S, BENCH_SETUP
from ..errors import InputError
from ..excitation import white_noise
from ..params import PlantParams
from ..plant import kernel as K
from . import fit as fitmod
from . import gap, noise, where
from .search import Score, Thresholds

COLUMNS = ("load_kg", "controller", "rms_ms2", "tfe", "s_tx_mm")
#: The optional columns: a constant row's voltage and a row's name.
OPTIONAL_COLUMNS = ("u", "name")
CONTROLLERS = ("constant", "skyhook")
#: Excitation seeds of the model's criteria (the tool's own: not the benchmark's 101-105, not the
#: calibration's 11-18); every model is simulated on the same seeds (common random numbers).
SEEDS = (7001, 7002)
#: Seeds of the noise estimate (the nominal model's seed-to-seed spread of one run).
NOISE_SEEDS = tuple(range(7001, 7009))
DURATION_S = BENCH_DURATION_S
SETUP = BENCH_SETUP
TFE_STEP, STX_STEP_MM = 0.001, 0.1
#: Stated measurement tolerance (1 SD, relative) of the stand's criteria beyond their random
#: scatter: TFE is the ratio of two accelerometers' weighted RMS (each calibrated to about 1.5 %,
#: ISO 16063-21 back-to-back practice: ~2 % on the ratio); s_tx rests on one displacement
#: transducer (linearity and calibration ~2 %).
TOL_TFE, TOL_STX = 0.02, 0.02
#: Fit budget for tables: a start design of max(8, 4 n) points, one local search of 3 (n + 1)
#: evaluations from the best (six residuals at most: the search converges in a few steps, and each
#: evaluation is 2 seeds x rows closed-loop runs of 120 s).
TABLE_BUDGET = fitmod.Budget(init_per_param=4, init_min=8, n_starts=1, ls_per_param=3, name="table")
SE_MULTIPLE = 3.0
DB = 20.0 / math.log(10.0)


@dataclass(frozen=True)
class Row:
    name: str
    load_kg: float
    controller: str
    rms_ms2: float
    tfe: float
    s_tx_mm: float
    u: float | None = None


# ------------------------------------------------------------------ reading

def read_table(path) -> list[Row]:
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8-sig")
    except UnicodeDecodeError:
        raise InputError(f"{p}: not a text file") from None
    except OSError as exc:
        raise InputError(f"{p}: cannot be read ({exc.strerror})") from None
    if p.suffix.lower() == ".csv":
        raw, where_of = _csv_rows(p, text)
    else:
        raw, where_of = _yaml_rows(p, text)
    if not raw:
        raise InputError(f"{p}: the table holds no rows")
    rows: list[Row] = []
    names: dict[str, int] = {}
    for i, r in enumerate(raw):
        loc = where_of(i)
        missing = [c for c in COLUMNS if c not in r or r[c] is None or (isinstance(r[c], str) and not r[c].strip())]
        if missing:
            raise InputError(f"{p}: {loc}: missing column {missing[0]!r} (need {', '.join(COLUMNS)})")
        ctrl = str(r["controller"]).strip()
        if ctrl not in CONTROLLERS:
            raise InputError(f"{p}: {loc}: unknown controller {ctrl!r} (known: {', '.join(CONTROLLERS)})")
        vals = {c: _number(p, loc, c, r[c]) for c in ("load_kg", "rms_ms2", "tfe", "s_tx_mm")}
        u = r.get("u")
        u = None if u is None or (isinstance(u, str) and not u.strip()) else _number(p, loc, "u", u)
        if u is not None and ctrl != "constant":
            raise InputError(f"{p}: {loc}: column 'u' applies to controller constant only")
        if not 0.0 < vals["load_kg"] <= 1000.0:
            raise InputError(f"{p}: {loc}: load_kg must be a mass in kg between 0 (excluded) and 1000, "
                             f"got {vals['load_kg']:g}")
        if not 0.0 < vals["rms_ms2"] <= 20.0:
            raise InputError(f"{p}: {loc}: rms_ms2 must be a base RMS acceleration in m/s^2 in (0, 20], "
                             f"got {vals['rms_ms2']:g}")
        if not 0.0 < vals["tfe"] <= 10.0:
            raise InputError(f"{p}: {loc}: tfe must be a ratio in (0, 10], got {vals['tfe']:g}")
        if not 0.5 <= vals["s_tx_mm"] <= 1000.0:
            raise InputError(f"{p}: {loc}: s_tx_mm must be a stroke in mm in [0.5, 1000], got "
                             f"{vals['s_tx_mm']:g} (is it in metres?)")
        name = str(r.get("name") or f"{ctrl}-{vals['load_kg']:g}kg-{vals['rms_ms2']:g}ms2")
        if name in names:
            names[name] += 1
            name = f"{name}#{names[name]}"
        else:
            names[name] = 1
        rows.append(Row(name, vals["load_kg"], ctrl, vals["rms_ms2"], vals["tfe"], vals["s_tx_mm"], u))
    return rows


def _number(p, loc, col, v) -> float:
    if isinstance(v, bool):
        raise InputError(f"{p}: {loc}: column {col!r}: {v!r} is not a number")
    try:
        x = float(v)
    except (TypeError, ValueError):
        raise InputError(f"{p}: {loc}: column {col!r}: {v!r} is not a number") from None
    if not math.isfinite(x):
        raise InputError(f"{p}: {loc}: column {col!r}: {v!r} is not finite")
    return x


def _csv_rows(p: Path, text: str):
    lines = [ln for ln in text.splitlines()]
    if not lines or not lines[0].strip():
        raise InputError(f"{p}: line 1: empty file, expected a header of column names")
    reader = csv.reader(io.StringIO(text))
    header = [h.strip() for h in next(reader)]
    if "t" in header and "a_base" in header:
        raise InputError(f"{p}: is a measured run's CSV; pass the folder that holds the run (or a criteria table)")
    missing = [c for c in COLUMNS if c not in header]
    if missing:
        raise InputError(f"{p}: line 1: missing column {missing[0]!r} (need {', '.join(COLUMNS)})")
    _known_columns(p, "line 1", header)
    rows, line_nos = [], []
    for k, cells in enumerate(reader, start=2):
        if not any(c.strip() for c in cells):
            continue
        if len(cells) != len(header):
            raise InputError(f"{p}: line {k}: {len(cells)} values for {len(header)} columns")
        rows.append({h: c.strip() for h, c in zip(header, cells)})
        line_nos.append(k)
    return rows, (lambda i: f"line {line_nos[i]}")


def _known_columns(p: Path, loc: str, names) -> None:
    unknown = [str(n) for n in names if n not in COLUMNS + OPTIONAL_COLUMNS]
    if unknown:
        raise InputError(f"{p}: {loc}: unknown column {unknown[0]!r} (columns: {', '.join(COLUMNS + OPTIONAL_COLUMNS)})")


def _yaml_rows(p: Path, text: str):
    from ..config import read_yaml

    data = read_yaml(p)                      # safe loading; a key given twice is refused
    if isinstance(data, dict):
        if "rows" not in data:
            raise InputError(f"{p}: expected a list of rows or a mapping with 'rows'")
        data = data["rows"]
    if not isinstance(data, list):
        raise InputError(f"{p}: expected a list of rows ({', '.join(COLUMNS)})")
    for i, r in enumerate(data):
        if not isinstance(r, dict):
            raise InputError(f"{p}: row {i + 1}: expected a mapping of {', '.join(COLUMNS)}")
        _known_columns(p, f"row {i + 1}", r)
    return data, (lambda i: f"row {i + 1}")


# ------------------------------------------------------------------ the model's criteria

@lru_cache(maxsize=256)
def _noise(rms: float, duration_s: float, fs: float, seed: int) -> np.ndarray:
    a = white_noise(rms, duration_s, fs, seed=seed).a_base
    a.setflags(write=False)
    return a


def _controller(row: Row, params: PlantParams):
    from ..simulate import Controller

    if row.controller == "constant":
        return Controller("constant", u=params.u_min if row.u is None else row.u)
    return Controller("skyhook")


def row_criteria(params: PlantParams, rows: Sequence[Row], seeds: Sequence[int] = SEEDS,
                 duration_s: float = DURATION_S, setup=SETUP) -> tuple[np.ndarray, np.ndarray]:
    """(mean, sd) over seeds of [TFE, s_tx mm] per row, shape (rows, 2)."""
    from .. import simulate as sim

    jobs = [(r, s) for r in rows for s in seeds]
    a_bases = [_noise(float(r.rms_ms2), float(duration_s), float(setup.fs), int(s)) for r, s in jobs]
    ctrls = [_controller(r, params) for r, _ in jobs]
    if gap.SERIAL:
        crit = []
        sos = sim.padded_wd_sos(setup.fs)
        from ..filters import highpass_pole

        pole = highpass_pole(setup.f_hp, setup.Ts)
        n_sub = sim.substeps(setup.fs, setup.internal_hz)
        for (r, _), a, c in zip(jobs, a_bases, ctrls):
            P = K.pack(params, r.load_kg)
            S = K.new_state(P, setup.Ts)
            E = np.zeros(sim.LOOP_STATE.size)
            rec = np.zeros((a.size, sim.RECORD.size))
            sim.rollout(S, E, P, np.ascontiguousarray(a), setup.Ts, n_sub, setup.samples_per_control,
                        c.law(params), sos, pole, rec)
            crit.append(metrics.criteria(a, rec[:, K.TRAJECTORY.a_seat], rec[:, K.TRAJECTORY.x_rel], setup.fs))
    else:
        crit = sim.rollout_criteria(params, [r.load_kg for r, _ in jobs], a_bases, ctrls, setup)
    vals = np.array([[c.tfe, c.s_tx_mm] for c in crit]).reshape(len(rows), len(seeds), 2)
    return vals.mean(axis=1), vals.std(axis=1, ddof=1) if len(seeds) > 1 else np.zeros((len(rows), 2))


def db_errors(model: np.ndarray, rows: Sequence[Row]) -> np.ndarray:
    meas = np.array([[r.tfe, r.s_tx_mm] for r in rows])
    with np.errstate(divide="ignore", invalid="ignore"):
        e = DB * np.log(np.maximum(model, 1e-12) / meas)
    return np.where(np.isfinite(e), e, fitmod.BAD_DB)


def summary_gap(e: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.asarray(e) ** 2))) if np.size(e) else float("nan")


def noise_sigma(mean: np.ndarray, sd: np.ndarray, n_seeds: int) -> tuple[np.ndarray, np.ndarray]:
    """(sigma of a measured value, sigma of measured - model) in dB per row and criterion."""
    steps = np.array([TFE_STEP, STX_STEP_MM])
    tol = np.array([TOL_TFE, TOL_STX])[None, :] * mean
    fixed2 = (steps ** 2 / 12.0)[None, :] + tol ** 2
    meas = DB * np.sqrt(sd ** 2 + fixed2) / mean
    both = DB * np.sqrt(sd ** 2 * (1.0 + 1.0 / n_seeds) + fixed2) / mean
    return meas, both


class TableProblem:
    """Rows of criteria: the residual is the dB error of both criteria of every
    row, divided by its noise ``sigma`` (dB) when given (the maximum-likelihood
    fit under the noise model: TFE, far less scattered than a peak-to-peak
    stroke, then weighs accordingly)."""

    def __init__(self, rows: Sequence[Row], sigma: np.ndarray | None = None, seeds=SEEDS,
                 duration_s=DURATION_S, setup=SETUP):
        self.rows, self.seeds, self.duration_s, self.setup = list(rows), tuple(seeds), duration_s, setup
        self.sigma = None if sigma is None else np.asarray(sigma, dtype=float)

    def residual(self, params: PlantParams) -> np.ndarray:
        mean, _ = row_criteria(params, self.rows, self.seeds, self.duration_s, self.setup)
        e = db_errors(mean, self.rows)
        if self.sigma is not None:
            e = e / self.sigma
        return e.ravel() / math.sqrt(2 * len(self.rows))


# ------------------------------------------------------------------ the table as a study

class TableStudy:
    """Rows of criteria as a :class:`~seat_env.diagnosis.search.Study`: the fit
    problems are the fit rows of each fold (leave-one-row-out, with a last fit
    on all rows for the reported parameters, or the whole table against a
    ``--holdout`` table); a model is scored by its held-out rows' summary gap."""

    kind = "table"

    def __init__(self, nominal: PlantParams, rows: list, hrows: list | None):
        self.nominal, self.rows, self.hrows = nominal, rows, hrows
        n_seeds = len(SEEDS)
        self.nom_mean, _ = row_criteria(nominal, rows)
        _, self.nom_sd = row_criteria(nominal, rows, NOISE_SEEDS)
        _, sig_fit = noise_sigma(self.nom_mean, self.nom_sd, n_seeds)
        self.sig_all = sig_fit
        if hrows is not None:
            self.folds = [(list(range(len(rows))), None)]
            self.has_final = False
            self.held = list(hrows)
            self.held_fold = [0] * len(hrows)
            h_mean, _ = row_criteria(nominal, hrows)
            _, h_sd = row_criteria(nominal, hrows, NOISE_SEEDS)
        else:
            if len(rows) < 2:
                raise InputError("one row only: give a --holdout table, or at least two rows for leave-one-out")
            self.folds = [([j for j in range(len(rows)) if j != i], [i]) for i in range(len(rows))]
            self.has_final = True
            self.held = list(rows)
            self.held_fold = list(range(len(rows)))
            h_mean, h_sd = self.nom_mean, self.nom_sd
        self.sig_meas_h, self.sig_h = noise_sigma(h_mean, h_sd, n_seeds)
        self.problems = [TableProblem([rows[i] for i in fi], sig_fit[fi]) for fi, _ in self.folds]
        if self.has_final:
            self.problems.append(TableProblem(rows, sig_fit))
        self.meas = np.array([[r.tfe, r.s_tx_mm] for r in self.held])

    def evaluate(self, fold_params) -> Score:
        mean = np.zeros((len(self.held), 2))
        sd = np.zeros((len(self.held), 2))
        for k, params in enumerate(fold_params):
            idx = [i for i, f in enumerate(self.held_fold) if f == k]
            if idx:
                m, s = row_criteria(params, [self.held[i] for i in idx])
                mean[idx], sd[idx] = m, s
        e = db_errors(mean, self.held)
        return Score(None, summary_gap(e), e, mean / self.meas - 1.0, (mean, sd))

    def thresholds(self, scores) -> Thresholds:
        floor = summary_gap(self.sig_h)
        nominal = scores[0]
        best = min(scores[1:], key=lambda s: s.crit) if len(scores) > 1 else nominal
        se = _difference_sd(nominal.err_db, best.err_db, self.sig_meas_h)
        self.difference_se = se
        thr = float(max(noise.verdict_threshold(floor), SE_MULTIPLE * se))
        return Thresholds(None, floor, None, thr)


def diagnose(table, nominal: PlantParams, holdout, singles, progress: bool, workers, budget,
             max_components: int) -> tuple[dict, dict, object]:
    """Read, locate, search, judge a criteria table: the result document (without
    the input block), the report's plot data and the search result."""
    from . import search as searchmod
    from . import verdict as verdictmod
    from .words import r

    t0 = time.perf_counter()
    rows = read_table(table)
    hrows = read_table(holdout) if holdout is not None else None
    budget = budget or TABLE_BUDGET
    study = TableStudy(nominal, rows, hrows)
    method = (f"holdout table: {holdout}" if hrows is not None else
              "leave-one-row-out (reported parameters: a fit on all rows)")
    t_fit0 = time.perf_counter()
    res = searchmod.search(study, singles, budget, workers, progress, max_components=max_components)
    t_fit = time.perf_counter() - t_fit0
    verdict = verdictmod.build(res, "rows")
    verdict["difference_se_db"] = r(study.difference_se)
    verdict["rule"] += (f"; for tables the threshold is also at least {SE_MULTIPLE:g} x the SD of the gap "
                        "difference under the measurements' noise")
    best = res.best
    final_params = best.params(nominal, len(study.problems) - 1) if best is not None else nominal
    e_nom = db_errors(study.nom_mean, rows)
    floor_all = summary_gap(study.sig_all)
    per_row = _per_row_docs(study, rows, e_nom)
    holdout_rows = _holdout_docs(study, res)
    result = {
        "where": _where_doc(study, rows, e_nom, floor_all), "candidates": _candidate_docs(study, res, rows),
        "verdict": verdict,
        "steps": [[{"model": f.label, "holdout_gap_db": r(f.score.crit), "passed": bool(ok)} for f, ok in step]
                  for step in res.steps],
        "holdout": holdout_rows,
        "augmented_effect": "+".join(c.label for c in best.model) if best is not None else "none",
        "holdout_method": method, "holdout_runs": [x.name for x in study.held], "fit_runs": [x.name for x in rows],
        "gap": _gap_doc(e_nom, floor_all, per_row), **_method_docs(res, floor_all, budget, workers),
        "timing": {"fit_s": r(t_fit, 2), "diagnosis_s": r(time.perf_counter() - t0, 2)},
    }
    plots = {"kind": "table", "best": result["augmented_effect"], "rows": holdout_rows,
             "candidates": {f.label: f.score.detail[0].tolist()          # the three best single candidates
                            for f in sorted(res.singles, key=lambda f: (f.score.crit, f.label))[:3]}}
    return result, plots, (res, study, final_params)


def _where_doc(study: "TableStudy", rows: Sequence[Row], e_nom: np.ndarray, floor_all: float) -> dict:
    """Where the model and the table disagree: by intensity, controller and criterion."""
    from .words import ctrl_words, r, round_tree

    sig_all = study.sig_all
    row_gap = np.sqrt(np.mean(e_nom ** 2, axis=1))
    row_floor = np.sqrt(np.mean(sig_all ** 2, axis=1))
    excess = row_gap - row_floor
    top = float(np.max(excess))
    sel = [i for i in range(len(rows)) if excess[i] >= 0.5 * top] if top > 0 else list(range(len(rows)))
    worst = where.locate_runs([x.name for x in rows], row_gap, row_floor)
    ctrl, groups = where.locate_controller([x.controller for x in rows], row_gap, row_floor)
    z = np.sqrt(np.mean((e_nom / sig_all) ** 2, axis=0))
    shows = [bool(zc > 2.0) for zc in z]
    criterion = {(True, True): "both", (True, False): "tfe", (False, True): "s_tx", (False, False): "neither"}[
        tuple(shows)]
    rms_sel = sorted({rows[i].rms_ms2 for i in sel})
    mean_e = e_nom[sel].mean(axis=0)
    kinds = sorted({x.controller for x in rows})
    ctrl_txt = (f"in {'sky-hook' if kinds[0] == 'skyhook' else 'constant-voltage'} rows (the only controller "
                f"in the table)" if len(kinds) == 1 else ctrl_words(ctrl, "rows"))
    words = (f"the model {'over' if mean_e[0] > 0 else 'under'}-predicts TFE by {abs(_pct(mean_e[0])):.1f} % and "
             f"{'over' if mean_e[1] > 0 else 'under'}-predicts s_tx by {abs(_pct(mean_e[1])):.1f} % at "
             f"{_rng(rms_sel)} m/s^2 {ctrl_txt} (summary gap {summary_gap(e_nom):.2f} dB against a noise "
             f"floor of {floor_all:.2f} dB; beyond its own noise: {criterion})")
    if summary_gap(e_nom) <= floor_all:
        words += "; the summary gap is within what the noise explains"
    return {"band_hz": None, "runs": worst, "controller": ctrl, "time_s": None, "summary": words,
            "rms_ms2": [rms_sel[0], rms_sel[-1]], "criterion": criterion,
            "criterion_z": {"tfe": r(z[0]), "s_tx": r(z[1])}, "controller_groups": round_tree(groups)}


def _candidate_docs(study: "TableStudy", res, rows: Sequence[Row]) -> list[dict]:
    """One document per single candidate, best first."""
    from .words import candidate_doc, r

    docs = []
    for f in sorted(res.singles, key=lambda f: (f.score.crit, f.label)):
        fm, _ = row_criteria(f.params(study.nominal, len(f.fits) - 1), rows)
        docs.append(candidate_doc(f, summary_gap(db_errors(fm, rows)), {"holdout_gap_db": r(f.score.crit)},
                                  study.has_final))
    return docs


def _holdout_docs(study: "TableStudy", res) -> list[dict]:
    """The held-out rows: measured, nominal and augmented criteria and gaps."""
    from .words import r

    fin_score = res.best.score if res.best is not None else res.nominal
    h_nom, h_aug = res.nominal.detail[0], fin_score.detail[0]
    return [{"run": x.name, "measured": {"tfe": x.tfe, "s_tx_mm": x.s_tx_mm},
             "nominal": {"tfe": r(h_nom[i, 0]), "s_tx_mm": r(h_nom[i, 1], 2)},
             "augmented": {"tfe": r(h_aug[i, 0]), "s_tx_mm": r(h_aug[i, 1], 2)},
             "rms_ms2": x.rms_ms2, "load_kg": x.load_kg, "controller": x.controller,
             "gap_nominal_db": r(summary_gap(res.nominal.err_db[i])),
             "gap_augmented_db": r(summary_gap(fin_score.err_db[i]))} for i, x in enumerate(study.held)]


def _per_row_docs(study: "TableStudy", rows: Sequence[Row], e_nom: np.ndarray) -> list[dict]:
    """The fit rows: measured and nominal criteria, errors and noise."""
    from .words import r

    sig_all = study.sig_all
    return [{"run": x.name, "controller": x.controller, "load_kg": x.load_kg, "rms_ms2": x.rms_ms2,
             "measured": {"tfe": x.tfe, "s_tx_mm": x.s_tx_mm},
             "nominal": {"tfe": r(study.nom_mean[i, 0]), "s_tx_mm": r(study.nom_mean[i, 1], 2)},
             "nominal_sd": {"tfe": r(study.nom_sd[i, 0]), "s_tx_mm": r(study.nom_sd[i, 1], 2)},
             "tfe_err": r(study.nom_mean[i, 0] / x.tfe - 1.0),
             "s_tx_err": r(study.nom_mean[i, 1] / x.s_tx_mm - 1.0),
             "error_db": {"tfe": r(e_nom[i, 0]), "s_tx": r(e_nom[i, 1])},
             "noise_db": {"tfe": r(sig_all[i, 0]), "s_tx": r(sig_all[i, 1])}} for i, x in enumerate(rows)]


def _gap_doc(e_nom: np.ndarray, floor_all: float, per_row: list[dict]) -> dict:
    """The summary gap of the nominal model over the fit rows and how it is defined."""
    from .words import r

    return {"definition": "summary gap: RMS over rows and both criteria (TFE, s_tx) of 20 log10(model/measured); "
                          f"model = mean over seeds {list(SEEDS)} of {DURATION_S:g} s closed-loop runs of band-limited "
                          "white noise 0.5-10 Hz at the row's RMS (benchmark setup)",
            "gap_db": r(summary_gap(e_nom)), "noise_floor_db": r(floor_all),
            "tfe_err_mean_abs": r(float(np.mean([abs(x["tfe_err"]) for x in per_row]))),
            "s_tx_err_mean_abs": r(float(np.mean([abs(x["s_tx_err"]) for x in per_row]))),
            "rows": per_row}


def _method_docs(res, floor_all: float, budget, workers) -> dict:
    """The noise model and the fit method of a table diagnosis."""
    from .words import r

    return {
        "noise": {"method": "sigma per row and criterion = 8.69 sqrt(sd^2 (1 + 1/n_seeds) + step^2/12 + (tol value)^2) "
                            "/ value, sd the seed-to-seed SD of one simulated run (a measurement is one run), step the "
                            "table's rounding, tol a 2 % transducer tolerance; floor = RMS of sigma",
                  "fit_rows_db": r(floor_all), "holdout_db": r(res.thresholds.crit_floor),
                  "threshold_db": r(res.thresholds.crit), "seeds": list(SEEDS), "noise_seeds": list(NOISE_SEEDS),
                  "duration_s": DURATION_S},
        "fit": {"budget": budget.as_dict(), "parameter_space": "unit box; log scale for ranges of a decade or more",
                "search": "single candidates, then compound models refitted together (at most 3 components); each "
                          "fit: start design, then least_squares (trf, bounded) on the rows' dB errors divided by "
                          "their noise sigma (ranking and verdict use the unweighted summary gap)",
                "workers": fitmod.default_workers() if workers is None else int(workers)}}


def _difference_sd(e0: np.ndarray, e1: np.ndarray, sig_meas: np.ndarray, n: int = 4000) -> float:
    """SD of gap(e0) - gap(e1) when the measured values scatter by ``sig_meas`` (dB)."""
    rng = np.random.default_rng(12345)
    d = rng.normal(0.0, 1.0, (n,) + e0.shape) * sig_meas[None]
    g0 = np.sqrt(np.mean((e0[None] - d) ** 2, axis=(1, 2)))
    g1 = np.sqrt(np.mean((e1[None] - d) ** 2, axis=(1, 2)))
    return float(np.std(g0 - g1))


def _pct(db: float) -> float:
    return 100.0 * (10 ** (db / 20.0) - 1.0)


def _rng(vals: list) -> str:
    return f"{vals[0]:g}" if len(vals) == 1 else f"{vals[0]:g}-{vals[-1]:g}"

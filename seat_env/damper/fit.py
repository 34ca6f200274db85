"""The identification protocol of ``fit-damper`` (see :mod:`seat_env.damper`): split
the record in time, fit every model on the inner part, refine it on the fit part,
score it open loop over the whole record, select on the inner validation."""

from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from ..errors import InputError, SeatEnvError
from .data import DamperRecord, read_damper_csv
from .signals import NRMSE_DEFINITION, Signals, nrmse

MODELS = ("paper", "spencer", "best")
#: Fewest samples of the fit part and of the hold-out.
MIN_FIT, MIN_HOLDOUT = 1000, 200
HOLDOUT_RANGE = (0.05, 0.8)
#: Share of the fit part held back for the inner (model-selection) validation.
INNER_FRACTION = 0.2
#: Seconds of record on which each start of the Spencer fit is screened.
SCREEN_S = 4.0
PAPER_NOTE = "k_mr fixed at 1 A/V (degenerate with a1, b1, b2); z normalised: delta = beta + gamma"
SELECTED_BY_INNER = "lowest NRMSE on the inner validation (last 20 % of the fit part); the hold-out is not used"
#: Peak bytes of the fit per sample of the record, the largest part the Spencer
#: Jacobian's simulated outputs (16 x samples x 5 floats); measured 800 with
#: tracemalloc on 8,000- and 16,000-sample records, 1.5 times that as the bound.
FIT_BYTES_PER_SAMPLE = 1200
FIT_HINT = "fit a shorter record (cut the CSV) or raise SEAT_ENV_MEMORY_BUDGET"


def _fail(msg: str):
    raise InputError(msg)


def check_options(holdout: Any, model: Any) -> None:
    """Refuse a ``--holdout`` outside HOLDOUT_RANGE or an unknown ``--model``."""
    if model not in MODELS:
        _fail(f"--model: unknown model {model!r} (use {', '.join(MODELS)})")
    if isinstance(holdout, bool) or not isinstance(holdout, (int, float)) or not \
            HOLDOUT_RANGE[0] <= holdout <= HOLDOUT_RANGE[1]:
        _fail(f"--holdout: expected a fraction between {HOLDOUT_RANGE[0]} and {HOLDOUT_RANGE[1]}, got {holdout!r}")


def check_fit_memory(rec: DamperRecord) -> None:
    """Refuse, before fitting, a record whose fit would pass the memory budget."""
    from ..memory import check_memory

    check_memory(rec.n * FIT_BYTES_PER_SAMPLE, f"fit-damper: {rec.source} ({rec.n} samples)", FIT_HINT)


@dataclass
class Split:
    """The record's signals, its inner part (``n_in`` samples) and fit part (``n_fit``);
    the rest is the hold-out."""

    s: Signals
    n_in: int
    n_fit: int

    @classmethod
    def of(cls, rec: DamperRecord, holdout: float) -> "Split":
        n = rec.n
        n_fit = int(round((1.0 - holdout) * n))
        n_in = int(round((1.0 - INNER_FRACTION) * n_fit))
        if n_fit < MIN_FIT or n - n_fit < MIN_HOLDOUT or n_fit - n_in < 1:
            need = max(math.ceil(MIN_FIT / (1.0 - holdout)), math.ceil(MIN_HOLDOUT / holdout))
            _fail(f"{rec.source}: only {n} samples; at least {need} needed (fit part >= {MIN_FIT}, "
                  f"hold-out >= {MIN_HOLDOUT} samples at --holdout {holdout:g})")
        return cls(Signals.of(rec), n_in, n_fit)

    @property
    def inner(self) -> Signals:
        return self.s.head(self.n_in)

    @property
    def fit(self) -> Signals:
        return self.s.head(self.n_fit)


@dataclass
class Scores:
    """Each model's result entry and simulated force over the whole record."""

    split: Split
    progress: Callable[[str], None] | None = None
    results: dict[str, dict[str, Any]] = field(default_factory=dict)
    traces: dict[str, np.ndarray] = field(default_factory=dict)

    def note(self, msg: str) -> None:
        if self.progress is not None:
            self.progress(msg)

    def add(self, name, mdl, fit_in, fit, t_fit, params, units, extra=None) -> None:
        """Score ``mdl``: ``fit_in`` on the inner validation, ``fit`` on the fit part and the hold-out."""
        sp = self.split
        F, n_in, n_fit = sp.s.force, sp.n_in, sp.n_fit
        f_in = mdl.simulate(sp.fit, fit_in)
        f_all = mdl.simulate(sp.s, fit)
        if not (np.all(np.isfinite(f_in)) and np.all(np.isfinite(f_all))):
            self.results[name] = dict(formula=mdl.formula, failed="the simulation left the finite range",
                                      nrmse_inner_validation=None, nrmse_fit=None, nrmse_holdout=None,
                                      fit_time_s=round(t_fit, 2))
            self.note(f"{name:8s} failed: the simulation left the finite range")
            return
        self.traces[name] = f_all
        r = self.results[name] = dict(
            formula=mdl.formula,
            params={k: float(v) for k, v in params.items()}, units=units,
            nrmse_inner_validation=nrmse(f_in[n_in:], F[n_in:n_fit]),
            nrmse_fit=nrmse(f_all[:n_fit], F[:n_fit]),
            nrmse_holdout=nrmse(f_all[n_fit:], F[n_fit:]),
            fit_time_s=round(t_fit, 2), **(extra or {}))
        self.note(f"{name:8s} inner-val {r['nrmse_inner_validation']:.4f}  fit {r['nrmse_fit']:.4f}  "
                  f"hold-out {r['nrmse_holdout']:.4f}  ({t_fit:.1f} s)")


def fit_baseline(scores: Scores, nfev: tuple[int, int]) -> None:
    from .baseline import BaselineModel

    sp = scores.split
    t0 = time.perf_counter()
    base = BaselineModel(sp.s)
    b_in = base.fit(sp.inner, max_nfev=nfev[0])
    b_fit = base.fit(sp.fit, start=b_in["p"], max_nfev=nfev[1])
    scores.add("baseline", base, b_in, b_fit, time.perf_counter() - t0, base.params(b_fit), base.units)


def fit_paper(scores: Scores, nfev: tuple[int, int], model: str):
    """The paper model on the inner part (also the second start of Spencer's), refined
    and scored when ``model`` asks for it; returns the model, its inner fit and time."""
    from .paper import PaperModel

    sp = scores.split
    t0 = time.perf_counter()
    paper = PaperModel()
    p_in = paper.fit(sp.inner, max_nfev=nfev[0])
    t_paper = time.perf_counter() - t0
    if model in ("paper", "best"):
        p_fit = paper.fit(sp.fit, start=p_in["p"], max_nfev=nfev[1])
        t_paper = time.perf_counter() - t0
        scores.add("paper", paper, p_in, p_fit, t_paper, paper.params(p_fit), paper.units, dict(note=PAPER_NOTE))
    return paper, p_in, t_paper


def fit_spencer(scores: Scores, nfev: tuple[int, int], screen: tuple[int, int], start_from_paper: dict,
                t_before: float) -> None:
    """Spencer's model from its 1997 parameters and the fitted paper model's equivalent;
    ``t_before``: the paper model's time when it was fitted only as a start."""
    from .kernels import SPENCER_UNITS, spencer_1997_start
    from .spencer import SpencerModel

    sp = scores.split
    t0 = time.perf_counter()
    spencer = SpencerModel(sp.s)
    sp_in = spencer.fit(sp.inner, [spencer_1997_start(), start_from_paper], max_nfev=nfev[0], screen=screen)
    sp_fit = spencer.fit(sp.fit, [sp_in["q"]], max_nfev=nfev[1])
    scores.add("spencer", spencer, sp_in, sp_fit, time.perf_counter() - t0 + t_before,
               spencer.params(sp_fit, sp.s.h), SPENCER_UNITS | {"delay_s": "s", "skew_s": "s"},
               dict(starts=["Spencer et al. 1997 Table 1", "the fitted paper model"], stages=spencer.stages))


def summary(rec: DamperRecord, scores: Scores, holdout: float, model: str, t_start: float) -> dict[str, Any]:
    """The result mapping: the model selected on the inner validation, every model's scores."""
    results, sp = scores.results, scores.split
    candidates = [m for m in ("paper", "spencer") if m in results and not results[m].get("failed")]
    if not candidates or results["baseline"].get("failed"):
        raise SeatEnvError(f"{rec.source}: the identification diverged (see the model lines above)")
    chosen = min(candidates, key=lambda m: results[m]["nrmse_inner_validation"])
    winner = min(candidates, key=lambda m: results[m]["nrmse_holdout"])
    sel, base = results[chosen], results["baseline"]
    return {
        "command": "fit-damper", "file": rec.source, "columns": rec.columns,
        "n_samples": rec.n, "fs_hz": rec.fs, "holdout": holdout,
        "n_fit": sp.n_fit, "n_holdout": rec.n - sp.n_fit, "n_inner_train": sp.n_in,
        "nrmse_definition": NRMSE_DEFINITION,
        "model": chosen,
        "selected_by": ("--model " + model) if model != "best" else SELECTED_BY_INNER,
        "params": sel["params"], "nrmse_fit": sel["nrmse_fit"], "nrmse_holdout": sel["nrmse_holdout"],
        "baseline_nrmse_fit": base["nrmse_fit"], "baseline_nrmse_holdout": base["nrmse_holdout"],
        "baseline_params": base["params"],
        "beats_baseline": sel["nrmse_holdout"] < base["nrmse_holdout"],
        "winner_on_holdout": winner,
        "models": results,
        "fit_time_s": round(time.perf_counter() - t_start, 2),
        "_traces": scores.traces,
    }


def fit_record(rec: DamperRecord, holdout: float = 0.3, model: str = "best",
               progress: Callable[[str], None] | None = None, quick: bool = False) -> dict[str, Any]:
    """Identify the models on ``rec`` and score them (protocol: :mod:`seat_env.damper`).

    ``quick`` uses fewer optimiser iterations (for tests); the CLI never does.
    Returns the result mapping that ``--json`` writes; the simulated forces are
    under the private key ``"_traces"`` (dropped from the JSON)."""
    check_options(holdout, model)
    split = Split.of(rec, holdout)
    check_fit_memory(rec)
    nfev = (12, 6) if quick else (40, 20)
    screen = (min(split.n_in, max(MIN_FIT, int(round(SCREEN_S / rec.h)))), 8 if quick else 20)
    scores = Scores(split, progress)
    t_start = time.perf_counter()
    fit_baseline(scores, nfev)
    paper, p_in, t_paper = fit_paper(scores, nfev, model)
    if model in ("spencer", "best"):
        fit_spencer(scores, nfev, screen, paper.spencer_start(p_in), 0.0 if model == "best" else t_paper)
    return summary(rec, scores, holdout, model, t_start)


def fit_damper(path: str | os.PathLike, x_col: str, v_col: str, u_col: str, force_col: str,
               holdout: float = 0.3, *, model: str = "best", t_col: str | None = None,
               fs: float | None = None, progress: Callable[[str], None] | None = None,
               quick: bool = False) -> dict[str, Any]:
    """Read a damper test (:func:`~seat_env.damper.data.read_damper_csv`) and identify it
    (:func:`fit_record`).

    Returns the JSON mapping of ``--json`` (plus ``"_traces"``: the simulated
    forces of every model over the whole record, for plotting)."""
    rec = read_damper_csv(path, x_col, v_col, u_col, force_col, t_col=t_col, fs=fs)
    return fit_record(rec, holdout=holdout, model=model, progress=progress, quick=quick)

"""The search for an explanation: single candidates, then compound models.

Shared by measured runs (:mod:`.runs_study`) and criteria tables
(:class:`.summary.TableStudy`), which supply a :class:`Study`: the problems to fit
(one per fold) and the held-out evaluation of a model fitted on them.

1. **Single candidates.** Every candidate of :mod:`.candidates` (each effect
   in its template form, each calibration key) is fitted alone and scored on
   the held-out data. The noise floors and thresholds come from these fits
   (smallest over the models tried) and stay fixed for every later step.
2. **Acceptance** (:func:`passes`): a model replaces the current one if one
   of its held-out gaps (the band gap, the criteria gap, the phase gap of the
   transmissibility) falls by more than its threshold while none rises by more
   than its threshold (tables have only the criteria gap). Among the models
   that pass, the lowest combined held-out score ``sqrt(band^2 + criteria^2 +
   phase^2)`` wins.
3. **Forms.** When an effect is accepted and the held-out gap is still above
   the noise, its other natural forms (:attr:`seat_env.plant.effects.Effect.forms`) are fitted in its
   place, all parameters together, and a form is kept if it passes against
   the model with the template.
4. **Compound steps.** While the model holds fewer than :data:`MAX_COMPONENTS`
   components and its held-out gap is above the noise: every remaining
   candidate is *screened* on the fit data (its start design evaluated with
   the current model held at its optimum: what it adds to what is already
   explained); the :data:`POOL` whose screened fit cost is lowest are added
   in turn, all parameters of the model refitted together from the screened
   optimum, the :data:`RESTARTS` most promising also from a fresh start
   design over all their parameters (:func:`_restart`: a first component fitted
   alone may have absorbed the second), and the best that passes against the
   current model is kept. Nothing passes: stop.
5. **Backward step** (:func:`_backward`): with three components, each earlier
   one is dropped in turn and the rest refitted; a component the model no
   longer needs (the model with it does not pass against the model without)
   is dropped.
6. Throughout (measured runs), a calibration is not accepted ahead of an
   effect that passes too unless it also passes against that effect
   (:func:`_best_passing`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Protocol, Sequence

import numpy as np

from ..params import PlantParams
from . import fit as fitmod
from . import noise
from .candidates import Candidate, Space, apply_values, forms_of, neutral_values

MAX_COMPONENTS = 3
#: Candidates refitted at each compound step (the most promising by their screening).
POOL = 4


@dataclass
class Score:
    """A model on the held-out data."""

    band: float | None              # held-out band gap, dB (None for tables)
    crit: float                     # held-out criteria gap, dB
    err_db: np.ndarray              # (items, 2) dB errors of TFE and s_tx
    rel: np.ndarray                 # (items, 2) relative errors model / measured - 1
    detail: Any = None              # the study's own record (comparisons, predictions)
    phase: float | None = None      # held-out phase gap of T, dB-equivalent (None for tables)

    @property
    def combined(self) -> float:
        if self.band is None:
            return self.crit
        return float(math.sqrt(self.band ** 2 + self.crit ** 2 + (self.phase or 0.0) ** 2))


@dataclass(frozen=True)
class Thresholds:
    band_floor: float | None
    crit_floor: float
    band: float | None
    crit: float
    phase_floor: float | None = None
    phase: float | None = None

    def at_noise(self, s: Score) -> bool:
        band_ok = s.band is None or s.band - self.band_floor <= self.band
        phase_ok = s.phase is None or self.phase is None or s.phase - self.phase_floor <= self.phase
        return band_ok and phase_ok and s.crit - self.crit_floor <= self.crit


class Study(Protocol):
    kind: str
    nominal: PlantParams
    #: problems fitted per model: one per fold (and a last "final" one for leave-one-out)
    problems: list
    #: True when the last problem is a fit on all the data (leave-one-out), not a fold
    has_final: bool

    def evaluate(self, fold_params: Sequence[PlantParams]) -> Score: ...

    def thresholds(self, scores: Sequence[Score]) -> Thresholds: ...


def threshold(floor: float | None) -> float | None:
    """:func:`.noise.verdict_threshold` of a floor (None where a study has no such gap)."""
    return None if floor is None else noise.verdict_threshold(floor)


def passes(prev: Score, new: Score, th: Thresholds) -> bool:
    """``new`` lowers one held-out gap (band, criteria or phase) by more than its threshold and
    raises none by more than its threshold."""
    dc = prev.crit - new.crit
    if new.band is None:
        return dc > th.crit
    falls = [(prev.band - new.band, th.band), (dc, th.crit)]
    if new.phase is not None and prev.phase is not None and th.phase is not None:
        falls.append((prev.phase - new.phase, th.phase))
    return any(d > t for d, t in falls) and all(d > -t for d, t in falls)


@dataclass
class Fitted:
    """A model fitted on every problem of a study and scored on the held-out data."""

    model: tuple
    fits: list                      # fit results per problem
    score: Score
    nominal: PlantParams | None = None

    @property
    def label(self) -> str:
        return "+".join(c.label for c in self.model)

    @property
    def final(self) -> dict:
        return self.fits[-1]            # the fit on all the data, or the single fold

    def params(self, nominal: PlantParams, k: int) -> PlantParams:
        return apply_values(nominal, self.model, self.fits[k]["params"])

    @property
    def cost(self) -> float:
        return float(sum(f["cost"] for f in self.fits))


@dataclass
class SearchResult:
    nominal: Score
    singles: list                   # Fitted, one per single candidate
    steps: list = field(default_factory=list)     # per step: list of (Fitted, passed)
    accepted: list = field(default_factory=list)  # Fitted after each accepted component
    thresholds: Thresholds | None = None

    @property
    def best(self) -> Fitted | None:
        return self.accepted[-1] if self.accepted else None


def _score(study: Study, model: tuple, fits: list[dict]) -> Score:
    params = [apply_values(study.nominal, model, fits[k]["params"]) for k in range(_n_held(study))]
    return study.evaluate(params)


def _joint_starts(current: Fitted | None, model: tuple, budget: fitmod.Budget, k: int) -> list[dict] | None:
    """Starts of a joint fit: the current optimum (fold ``k``) for the kept keys, a
    start design over the new keys."""
    if current is None:
        return None
    kept = dict(current.fits[k]["params"])
    space = Space.of(model)
    new_keys = [key for key in space.keys if key not in kept]
    if not new_keys:
        return [{key: kept[key] for key in space.keys}]
    sub = Space.of(tuple(c for c in model if any(key in new_keys for key in c.keys)))
    design = fitmod.start_design(sub.n, budget.n_init(sub.n))
    # first start: the current optimum with the new keys at their neutral value (no worse than now)
    neutral = {key: v for c in sub.model for key, v in neutral_values(c, current.nominal).items()}
    starts = [{key: (kept[key] if key in kept else neutral[key]) for key in space.keys}]
    for x in design:
        vals = dict(kept)
        vals.update({key: v for key, v in sub.values(x).items() if key in new_keys})
        starts.append({key: vals[key] for key in space.keys})
    return starts


def _fit_joint(study: Study, models: Sequence[tuple], current, budget: fitmod.Budget,
               workers, progress: bool, bar, score: bool = True) -> list[Fitted]:
    """Fit ``models`` on every problem, started from ``current`` (one fitted model for
    all, one per model, or None for the start design)."""
    tasks = []
    for m, model in enumerate(models):
        cur = current[m] if isinstance(current, (list, tuple)) else current
        for k, prob in enumerate(study.problems):
            tasks.append((model, study.nominal, prob, (m, k), _joint_starts(cur, model, budget, k)))
    res = fitmod.run_tasks(tasks, budget, workers, progress, bar=bar)
    fits: list[list[dict]] = [[None] * len(study.problems) for _ in models]
    for r in res:
        m, k = r["tag"]
        fits[m][k] = r
    return [Fitted(model, f, _score(study, model, f) if score else None, nominal=study.nominal)
            for model, f in zip(models, fits)]


def _screen(study: Study, current: Fitted, rest: Sequence[Candidate], budget: fitmod.Budget, workers,
            progress: bool, bar) -> list[Fitted]:
    """Each remaining candidate added to the current model, evaluated on its start design
    only (no local search): a fit-data ranking of what it adds."""
    sb = fitmod.Budget(budget.init_per_param, budget.init_min, 0, 0, budget.name + "-screen")
    return _fit_joint(study, [current.model + (c,) for c in rest], current, sb, workers, progress, bar,
                      score=False)


def joint_budget(budget: fitmod.Budget) -> fitmod.Budget:
    """Compound fits start from the current optimum: fewer local searches."""
    return fitmod.Budget(budget.init_per_param, budget.init_min, min(2, budget.n_starts), budget.ls_per_param,
                         budget.name + "-joint")


def _best_passing(prev: Score, cands: Sequence[Fitted], th: Thresholds) -> Fitted | None:
    """The best model that passes against ``prev``; with measured runs, a calibration is not
    taken ahead of an effect that passes too unless it also passes against that effect (a
    refitted nominal value can mimic a missing effect, and the runs' spectra are what tells
    them apart; a table's two criteria per row cannot)."""
    ok = [f for f in cands if passes(prev, f.score, th)]
    if not ok:
        return None
    best = min(ok, key=lambda f: (f.score.combined, f.label))
    if best.model[-1].kind == "calibration" and best.score.band is not None:
        effects = [f for f in ok if f.model[-1].kind == "effect"]
        if effects:
            e = min(effects, key=lambda f: (f.score.combined, f.label))
            if not passes(e.score, best.score, th):
                return e
    return best


def search(study: Study, singles: Sequence[Candidate], budget: fitmod.Budget, workers=None,
           progress: bool = True, bar=None, max_components: int = MAX_COMPONENTS) -> SearchResult:
    nominal_score = study.evaluate([study.nominal] * _n_held(study))
    single = _fit_joint(study, [(c,) for c in singles], None, budget, workers, progress, bar)
    th = study.thresholds([nominal_score] + [f.score for f in single])
    res = SearchResult(nominal_score, single, thresholds=th)
    res.steps.append([(f, passes(nominal_score, f.score, th)) for f in single])
    current = _best_passing(nominal_score, single, th)
    if current is None:
        return res
    current = _refine_forms(study, current, nominal_score, th, budget, workers, progress, bar, res)
    res.accepted.append(current)
    jb = fitmod.Budget(0, 0, 1, budget.ls_per_param, budget.name + "-joint")
    while len(current.model) < max_components and not th.at_noise(current.score):
        used = {c.name for c in current.model}
        rest = [c for c in singles if c.name not in used]
        if not rest:
            break
        screened = _screen(study, current, rest, budget, workers, progress, bar)
        pool = sorted(screened, key=lambda f: (f.cost, f.label))[:POOL]
        tried = _fit_joint(study, [f.model for f in pool], pool, jb, workers, progress, bar)
        tried = _restart(study, tried, budget, workers, progress, bar)
        res.steps.append([(f, passes(current.score, f.score, th)) for f in tried])
        nxt = _best_passing(current.score, tried, th)
        if nxt is None:
            break
        current = _refine_forms(study, nxt, current.score, th, budget, workers, progress, bar, res)
        current = _backward(study, current, th, budget, workers, progress, bar, res)
        res.accepted.append(current)
    return res


#: Compound models refitted from a fresh joint start design as well (the most promising by fit cost).
RESTARTS = 2


def _restart(study: Study, tried: list[Fitted], budget: fitmod.Budget, workers, progress: bool, bar) -> list[Fitted]:
    """The :data:`RESTARTS` most promising compound models refitted from a start design over
    all their parameters (not only from the current optimum): a first component fitted alone
    may have absorbed the second and sit in the wrong basin. Each keeps the better fit."""
    best = sorted(tried, key=lambda f: (f.cost, f.label))[:RESTARTS]
    again = _fit_joint(study, [f.model for f in best], None, joint_budget(budget), workers, progress, bar)
    out = []
    for f in tried:
        alt = next((a for a, b in zip(again, best) if b is f), None)
        out.append(alt if alt is not None and alt.cost < f.cost else f)
    return out


def _backward(study: Study, current: Fitted, th: Thresholds, budget, workers, progress: bool, bar,
              res: SearchResult) -> Fitted:
    """After a compound step, each earlier component dropped in turn and the rest refitted: a
    component the later ones made redundant (the current model does not pass against the model
    without it) is dropped."""
    if len(current.model) < 3:
        return current
    drops = [tuple(c for j, c in enumerate(current.model) if j != i) for i in range(len(current.model) - 1)]
    tried = _fit_joint(study, drops, current, joint_budget(budget), workers, progress, bar)
    res.steps.append([(f, not passes(f.score, current.score, th)) for f in tried])
    keep = [f for f in tried if not passes(f.score, current.score, th)]
    return min(keep, key=lambda f: (f.score.combined, f.label)) if keep else current


def _refine_forms(study, fitted: Fitted, prev: Score, th: Thresholds, budget, workers, progress, bar,
                  res: SearchResult) -> Fitted:
    """Try the other forms of the component just added, unless the model is already at
    noise; keep one that passes against it."""
    last = fitted.model[-1]
    alts = forms_of(last)
    if not alts or th.at_noise(fitted.score):
        return fitted
    models = [fitted.model[:-1] + (a,) for a in alts]
    tried = _fit_joint(study, models, fitted, joint_budget(budget), workers, progress, bar)
    res.steps.append([(f, passes(fitted.score, f.score, th)) for f in tried])
    better = _best_passing(fitted.score, tried, th)
    return better if better is not None else fitted


def _n_held(study: Study) -> int:
    return len(study.problems) - (1 if getattr(study, "has_final", False) else 0)

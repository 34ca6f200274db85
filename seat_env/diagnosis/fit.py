"""Fitting a model's few parameters to measured runs (or criteria tables).

A model is a tuple of candidates (:mod:`.candidates`): effects of
:mod:`seat_env.plant.effects` switched on and nominal values refitted; only
their keys move, inside their ranges, all of them together. The cost for
measured runs (:class:`RunsProblem`) is the least-squares vector of per-bin
dB errors of the transmissibility (:func:`seat_env.diagnosis.gap.residuals`:
every band of every run weighs the same) and, beside it, the dB errors of
each run's TFE and s_tx (:mod:`.criteria`) weighted so that a run's two
criteria weigh as much as its bands together (each part's sum of squares is
a mean square in dB): a wrong stop position shows in the stroke far more
than in any band. The model is simulated by the same kernel.

Search (the cost is not convex: the delay's phase wraps, free play and
stiction switch regimes): parameters are mapped to the unit box (log scale for
ranges spanning a decade or more), a space-filling start design is evaluated
(evenly spaced for one parameter, a Latin hypercube with a fixed seed for
more), then ``scipy.optimize.least_squares`` (trust-region reflective,
bounded, forward differences) runs from the best few distinct starts. Every
evaluation counts against the budget (:class:`Budget`), finite-difference ones
included; the best point ever evaluated wins.

Uncertainty: the standard error of each parameter from the Jacobian at the
optimum, ``s^2 (J^T J)^-1`` with ``s^2`` the residual variance, mapped back to
physical units (an approximation that treats the bins as independent).

Candidates run in parallel worker processes (``fork`` where available, each
replaying with the serial kernel); every evaluation ticks a shared queue that
drives the progress bar. If the workers die, the fits run in this process.
"""

from __future__ import annotations

import atexit
import math
import multiprocessing as mp
import os
import queue as queue_mod
import warnings
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from typing import Any, Callable, Sequence

import numpy as np

from ..params import PlantParams
from . import candidates, criteria, gap

#: Fixed seed of the start design (the tool's own; it never sees a data seed).
DESIGN_SEED = 20170377
#: Residual given to a non-finite model output (dB).
BAD_DB = 60.0


@dataclass(frozen=True)
class Budget:
    """Evaluations per candidate: ``n_init(n)`` start points, ``starts(n)``
    local searches of at most ``ls_evals(n)`` evaluations each (none: a
    screening of the start design, without uncertainty)."""

    init_per_param: int = 10
    init_min: int = 12
    n_starts: int = 3
    ls_per_param: int = 10
    name: str = "standard"

    def n_init(self, n: int) -> int:
        return max(self.init_min, self.init_per_param * n)

    def ls_evals(self, n: int) -> int:
        return self.ls_per_param * (n + 1)

    def starts(self, n: int) -> int:
        """Local searches: one for a single parameter (its even grid already picks the basin)."""
        return min(self.n_starts, 1) if n == 1 else self.n_starts

    def total(self, n: int) -> int:
        return self.n_init(n) + self.starts(n) * self.ls_evals(n)

    def as_dict(self) -> dict:
        return {"name": self.name, "init_per_param": self.init_per_param, "init_min": self.init_min,
                "n_starts": self.n_starts, "ls_evals_per_param_plus_one": self.ls_per_param}


STANDARD = Budget()
#: A smaller budget (used by the blind tests to fit within their time limit).
QUICK = Budget(init_per_param=6, init_min=8, n_starts=2, ls_per_param=6, name="quick")


Space = candidates.Space


# ------------------------------------------------------------------ objective

class BudgetSpent(Exception):
    pass


class RunsProblem:
    """Measured runs: the residual is the per-bin dB error of the transmissibility
    and the dB errors of the criteria (``criteria_weight`` scales the latter)."""

    def __init__(self, rds: Sequence[gap.RunData], criteria_weight: float = 1.0):
        self.rds = list(rds)
        self.criteria_weight = float(criteria_weight)

    def residual(self, params: PlantParams) -> np.ndarray:
        return residual_vector(params, self.rds, self.criteria_weight)


class Objective:
    """Residual vector of the augmented plant on a problem; keeps the best point."""

    def __init__(self, space: Space, nominal: PlantParams, problem, cap: int,
                 tick: Callable[[int], None] | None = None):
        self.space, self.nominal, self.problem, self.cap, self.tick = space, nominal, problem, cap, tick
        self.n_eval = 0
        self.best_cost = math.inf
        self.best_x: np.ndarray | None = None
        self.cache: dict[bytes, np.ndarray] = {}

    def residual(self, x: np.ndarray) -> np.ndarray:
        x = np.clip(np.asarray(x, dtype=float), 0.0, 1.0)
        key = x.tobytes()
        if key in self.cache:
            return self.cache[key]
        if self.n_eval >= self.cap:
            raise BudgetSpent
        self.n_eval += 1
        if self.tick:
            self.tick(1)
        r = np.asarray(self.problem.residual(self.space.params(self.nominal, x)), dtype=float)
        r = np.where(np.isfinite(r), r, BAD_DB)
        cost = float(r @ r)
        if cost < self.best_cost:
            self.best_cost, self.best_x = cost, x.copy()
        self.cache[key] = r
        return r

    def cost(self, x: np.ndarray) -> float:
        r = self.residual(x)
        return float(r @ r)


def residual_vector(params: PlantParams, rds: Sequence[gap.RunData], criteria_weight: float = 1.0) -> np.ndarray:
    from ..plant import kernel as K

    recs = gap.replay_records([params] * len(rds), list(rds))
    a_seats = [rec[:, K.TRAJECTORY.a_seat] for rec in recs]
    crit_err = criteria.model_errors([rd.crit for rd in rds], a_seats, [rec[:, K.TRAJECTORY.x_rel] for rec in recs])
    parts = []
    scale = 1.0 / math.sqrt(len(rds))
    for rd, a_seat, ce in zip(rds, a_seats, crit_err):
        if not np.all(np.isfinite(a_seat)):
            db = np.full(rd.f.size, BAD_DB)
            ce = np.full(2, BAD_DB)
        else:
            db = rd.db_error(a_seat)
            db = np.where(np.isfinite(db), db, BAD_DB)
            ce = np.where(np.isfinite(ce), ce, BAD_DB)
        parts.append(gap.residuals(rd, db) * scale)
        if criteria_weight > 0.0:
            parts.append(ce * (criteria_weight * scale / math.sqrt(2.0)))
    return np.concatenate(parts)


def start_design(n: int, count: int) -> np.ndarray:
    if n == 1:
        return ((np.arange(count) + 0.5) / count)[:, None]
    from scipy.stats import qmc

    return qmc.LatinHypercube(d=n, seed=DESIGN_SEED + n).random(count)


def fit_model(model, nominal: PlantParams, problem, budget: Budget = STANDARD,
              tick: Callable[[int], None] | None = None, starts: Sequence[dict] | None = None) -> dict[str, Any]:
    """Fit a model (a candidate, a tuple of candidates, or an effect's name) on
    ``problem`` (a :class:`RunsProblem`, a list of
    :class:`~seat_env.diagnosis.gap.RunData`, or any object with
    ``residual(params)``); returns its parameters, cost, uncertainty and effort.
    ``starts`` (parameter mappings of the whole model) replace the start design."""
    from scipy.optimize import least_squares

    if isinstance(problem, (list, tuple)):
        problem = RunsProblem(problem)
    space = Space.of(model)
    n = space.n
    cap = budget.total(n) + n + 1 + (len(starts) if starts else 0)   # + the Jacobian at the optimum
    obj = Objective(space, nominal, problem, cap, tick)
    design = (start_design(n, budget.n_init(n)) if not starts
              else np.array([space.unit(s) for s in starts]))
    costs = []
    for x in design:
        try:
            costs.append(obj.cost(x))
        except BudgetSpent:
            costs.append(math.inf)
    order = np.argsort(costs)
    starts: list[np.ndarray] = []
    for i in order:
        if len(starts) >= budget.starts(n):
            break
        if all(np.max(np.abs(design[i] - s)) > 0.15 for s in starts):
            starts.append(design[i])
    runs = []
    for x0 in starts:
        local_cap = obj.n_eval + budget.ls_evals(n)
        saved = obj.cap
        obj.cap = min(saved, local_cap)
        try:
            res = least_squares(obj.residual, x0, bounds=(np.zeros(n), np.ones(n)), method="trf",
                                diff_step=0.02, x_scale=1.0, max_nfev=budget.ls_evals(n))
            runs.append({"x": res.x.tolist(), "cost": float(2 * res.cost), "status": int(res.status)})
        except BudgetSpent:
            runs.append({"x": None, "cost": None, "status": "budget"})
        finally:
            obj.cap = saved
    x_best = obj.best_x if obj.best_x is not None else np.full(n, 0.5)
    if budget.n_starts > 0:
        unc = _uncertainty(obj, x_best)
    else:                           # a screening: the start design only
        unc = {"sd": {k: None for k in space.keys}, "at_bound": {k: False for k in space.keys}}
    values = space.values(x_best)
    return {"model": [c.label for c in space.model], "effect": "+".join(c.label for c in space.model),
            "params": values, "x_unit": x_best.tolist(), "cost": obj.best_cost,
            "n_eval": obj.n_eval, "sd": unc["sd"], "at_bound": unc["at_bound"],
            "uncertainty_method": "least-squares Jacobian at the optimum (bins taken as independent)"}


def _uncertainty(obj: Objective, x: np.ndarray) -> dict[str, Any]:
    space = obj.space
    n = space.n
    at_bound = {k: bool(x[j] < 1e-3 or x[j] > 1 - 1e-3) for j, k in enumerate(space.keys)}
    obj.cap = obj.n_eval + n + 1
    try:
        r0 = obj.residual(x)
        J = np.empty((r0.size, n))
        for j in range(n):
            h = 0.01 if x[j] < 0.99 else -0.01
            xj = x.copy()
            xj[j] += h
            J[:, j] = (obj.residual(xj) - r0) / h
    except BudgetSpent:  # pragma: no cover - cap sized for it
        return {"sd": {k: None for k in space.keys}, "at_bound": at_bound}
    m = r0.size
    s2 = float(r0 @ r0) / max(m - n, 1)
    try:
        cov = s2 * np.linalg.pinv(J.T @ J)
        sd_u = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    except np.linalg.LinAlgError:  # pragma: no cover
        sd_u = np.full(n, np.nan)
    sd = sd_u * np.abs(space.dphys(x))
    return {"sd": {k: (float(v) if np.isfinite(v) else None) for k, v in zip(space.keys, sd)},
            "at_bound": at_bound}


# ------------------------------------------------------------------ parallel tasks

_QUEUE = None
_POOL: dict[int, tuple[ProcessPoolExecutor, Any]] = {}


def _init_worker(q) -> None:
    global _QUEUE
    _QUEUE = q
    gap.SERIAL = True


def _tick_queue(n: int) -> None:
    if _QUEUE is not None:
        try:
            _QUEUE.put_nowait(n)
        except Exception:  # pragma: no cover
            pass


def _task(args: tuple) -> dict[str, Any]:
    model, nominal, problem, budget, tag, starts = args
    out = fit_model(model, nominal, problem, budget, _tick_queue, starts)
    out["tag"] = tag
    return out


def _context():
    """``fork`` where the platform has it (workers then need no re-import of the
    caller's main module, and they never touch numba's thread pool), else ``spawn``."""
    return mp.get_context("fork" if "fork" in mp.get_all_start_methods() else "spawn")


def _pool(workers: int):
    if workers not in _POOL:
        ctx = _context()
        q = ctx.Queue()
        ex = ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_init_worker, initargs=(q,))
        _POOL[workers] = (ex, q)
    return _POOL[workers]


def _terminate(ex: ProcessPoolExecutor) -> None:
    """Stop a pool's worker processes at once (the executor keeps them in ``_processes``)."""
    procs = list(getattr(ex, "_processes", {}).values())
    ex.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        try:
            p.terminate()
        except Exception:  # pragma: no cover - already gone
            pass


@atexit.register
def _shutdown() -> None:  # pragma: no cover - process exit
    for ex, q in _POOL.values():
        ex.shutdown(wait=False, cancel_futures=True)
    _POOL.clear()


def task_evaluations(task: tuple, budget: Budget) -> int:
    """Largest number of simulations a fit task may take (for the progress bar)."""
    n = Space.of(task[0]).n
    starts = task[4] if len(task) > 4 else None
    return budget.total(n) + n + 1 + (len(starts) if starts else 0)


def default_workers() -> int:
    return max(1, min(2, os.cpu_count() or 1))


def run_tasks(tasks: Sequence[tuple], budget: Budget, workers: int | None = None, progress: bool = True,
              desc: str = "fitting candidates", bar=None) -> list[dict[str, Any]]:
    """Run fit tasks ``(model, nominal, problem, tag[, starts])``; results in task order."""
    from ..progress import Progress

    tasks = [tuple(t) + (None,) * (5 - len(t)) for t in tasks]
    workers = default_workers() if workers is None else max(1, int(workers))
    total = sum(task_evaluations(t, budget) for t in tasks)
    own_bar = bar is None
    if own_bar:
        bar = Progress(total, desc, "sim", enabled=progress, leave=False, mininterval=0.5)
    try:
        if workers == 1 or len(tasks) == 1:
            return [dict(fit_model(e, p, r, budget, bar.update, st), tag=tag) for e, p, r, tag, st in tasks]
        ex, q = _pool(workers)
        try:
            # longest first (the most parameters), so that no worker idles at the end
            order = sorted(range(len(tasks)), key=lambda i: -Space.of(tasks[i][0]).n)
            futs: list = [None] * len(tasks)
            for i in order:
                e, p, r, tag, st = tasks[i]
                futs[i] = ex.submit(_task, (e, p, r, budget, tag, st))
            pending = set(futs)
            while pending:
                try:
                    bar.update(q.get(timeout=0.2))
                except queue_mod.Empty:
                    pass
                pending = {f for f in pending if not f.done()}
            while True:
                try:
                    bar.update(q.get_nowait())
                except queue_mod.Empty:
                    break
            return [f.result() for f in futs]
        except BrokenProcessPool:
            _POOL.pop(workers, None)
            ex.shutdown(wait=False, cancel_futures=True)
            warnings.warn("fit worker processes failed; fitting in this process instead", RuntimeWarning)
            return [dict(fit_model(e, p, r, budget, bar.update, st), tag=tag) for e, p, r, tag, st in tasks]
        except BaseException:
            # an interrupted pool is not reused, and its workers stop now (Ctrl-C must not wait
            # for the fits under way)
            _POOL.pop(workers, None)
            _terminate(ex)
            raise
    finally:
        if own_bar:
            bar.close()


def imap_calls(fn: Callable, items: Sequence, workers: int | None = None):
    """``(index, fn(item))`` for every item, as each finishes, in the fit worker pool (each
    worker replays with the serial kernel); in this process with one worker. ``fn`` must be a
    module-level function (it is pickled). An interrupted pool is not reused."""
    from concurrent.futures import as_completed

    workers = default_workers() if workers is None else max(1, int(workers))
    if workers == 1 or len(items) <= 1:
        for i, x in enumerate(items):
            yield i, fn(x)
        return
    ex, _ = _pool(workers)
    try:
        futs = {ex.submit(fn, x): i for i, x in enumerate(items)}
        for f in as_completed(futs):
            yield futs[f], f.result()
    except BaseException:
        _POOL.pop(workers, None)
        _terminate(ex)
        raise

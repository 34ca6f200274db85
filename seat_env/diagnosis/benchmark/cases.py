"""Running the cases: one case end to end (:func:`run_case`), many in the worker pool or on Ray
(:func:`run_benchmark`)."""

from __future__ import annotations

import tempfile
import time
from pathlib import Path
from typing import Any

from ...presets import load_params
from .draws import DURATION_S, KIND_SHARE, MIN_EFFECT_DB, draw_case
from .scoring import score
from .stand import build_case, record
from .summary import summarise


def run_case(case: dict) -> dict:
    """Simulate, record and diagnose one case (module-level: it runs in a worker or on Ray)."""
    from .. import fit, run_diagnosis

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
    from .. import fit
    from ...progress import Progress

    cases = [draw_case(i, seed, duration_s) for i in range(n_cases)]
    t0 = time.perf_counter()
    cluster = None
    with Progress(n_cases, "benchmark diagnosis", "cases", enabled=progress) as bar:
        if address:
            import ray

            from ...sweep.cluster import connect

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

"""The verdict of a search (schema ``seat-env/diagnosis/2``, a superset of ``/1``).

``components`` lists what was accepted, in order, each with the held-out gap
of the model once it was added; ``effect`` is the first component's name (or
``none``). The gap before and after is the held-out band gap for measured runs
and the held-out summary gap for tables; ``shrink_tfe`` and ``shrink_s_tx``
are ``1 - mean|error after| / mean|error before|`` of the held-out TFE and
s_tx against the measurement; ``explained`` is ``complete`` when the final
held-out gap is within the threshold of the noise floor (in both the bands
and the criteria), ``partly`` otherwise; ``residual_above_noise_db`` is the
larger part of the final band or criteria gap above its floor (0 when
complete).
"""

from __future__ import annotations

import numpy as np

from .candidates import Space
from .search import SearchResult
from .words import r, round_params, sig


def _mean_abs(rel: np.ndarray, j: int) -> float:
    v = np.abs(np.asarray(rel, dtype=float)[:, j])
    v = v[np.isfinite(v)]
    return float(np.mean(v)) if v.size else float("nan")


def _shrink(before: float, after: float) -> float | None:
    return r(1.0 - after / before) if before > 0 else None


def component_docs(res: SearchResult) -> list[dict]:
    best = res.best
    if best is None:
        return []
    space = Space.of(best.model)
    vals = space.split(best.final["params"])
    sds = space.split({k: best.final["sd"].get(k) for k in space.keys})
    out = []
    for i, c in enumerate(best.model):
        s = res.accepted[i].score
        out.append({"kind": c.kind, "name": c.name, "form": c.form, "params": round_params(vals[i]),
                    "params_sd": {k: sig(v) for k, v in sds[i].items()},
                    "holdout_gap_db": r(s.band if s.band is not None else s.crit),
                    "holdout_criteria_gap_db": r(s.crit)})
    return out


def build(res: SearchResult, rule_unit: str) -> dict:
    th = res.thresholds
    nom = res.nominal
    best = res.best
    fin = best.score if best is not None else nom
    runs = nom.band is not None
    g0 = nom.band if runs else nom.crit
    g1 = fin.band if runs else fin.crit
    floor = th.band_floor if runs else th.crit_floor
    thr = th.band if runs else th.crit
    comps = component_docs(res)
    e = {"tfe_before": r(_mean_abs(nom.rel, 0)), "tfe_after": r(_mean_abs(fin.rel, 0)),
         "s_tx_before": r(_mean_abs(nom.rel, 1)), "s_tx_after": r(_mean_abs(fin.rel, 1))}
    if best is None:
        explained = "none"
    else:
        explained = "complete" if th.at_noise(fin) else "partly"
    residual = 0.0
    if explained == "partly":                    # the larger excess over its floor, bands or criteria
        excess = [fin.crit - th.crit_floor] + ([g1 - floor] if runs else [])
        residual = max(0.0, *excess)
    single = sorted(res.singles, key=lambda f: (f.score.combined, f.label))
    top = single[0] if single else None
    v = {
        "effect": comps[0]["name"] if comps else "none",
        "components": comps,
        "gap_before_db": r(g0), "gap_after_db": r(g1),
        "shrink": r(1.0 - g1 / g0) if best is not None and g0 > 0 else 0.0,
        "shrink_tfe": _shrink(_mean_abs(nom.rel, 0), _mean_abs(fin.rel, 0)) if best is not None else 0.0,
        "shrink_s_tx": _shrink(_mean_abs(nom.rel, 1), _mean_abs(fin.rel, 1)) if best is not None else 0.0,
        "errors": e,
        "explained": explained,
        "residual_above_noise_db": r(residual),
        "plant_file": None,
        "threshold_db": r(thr), "noise_floor_db": r(floor),
        "criteria": {"gap_before_db": r(nom.crit), "gap_after_db": r(fin.crit),
                     "noise_floor_db": r(th.crit_floor), "threshold_db": r(th.crit)},
        "best_candidate": ({"effect": top.label, "gap_after_db": r(top.score.band if runs else top.score.crit),
                            "criteria_gap_after_db": r(top.score.crit),
                            "shrink": r(1.0 - (top.score.band if runs else top.score.crit) / g0) if g0 > 0 else 0.0}
                           if top is not None else None),
        "rule": (f"a component is kept when, on held-out {rule_unit}, "
                 + ("the band gap falls by more than the band threshold and the criteria gap rises by no more "
                    "than the criteria threshold, or the other way round"
                    if runs else "the summary gap falls by more than the threshold")
                 + "; thresholds max(0.5 x noise floor, 0.01 dB) from the single-candidate step; at most 3 "
                   "components; stop when nothing passes or the gap is at noise"),
    }
    return v

"""The verdict of a search (schema ``seat-env/diagnosis/2``, a superset of ``/1``).

``components`` lists what was accepted, in order, each with the held-out gap
of the model once it was added: first the measurement chain's channels (kind
``sensor``, fitted before the plant search, :func:`merge_sensors`), then the
plant's effects and calibration errors; ``effect`` is the first plant
component's name, ``sensor:<channel>`` when only sensor components were
accepted, or ``none``. With sensor components the gap *before* is the
nominal model's against the record as it is, and ``sensors_gap_after_db`` the
nominal's through the fitted chain: what is left for the plant. The gap before and after is the held-out band gap for measured runs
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
        # a 90 % interval from the Jacobian's SD (measured runs replace it by a segment bootstrap)
        iv = {k: ([sig(vals[i][k] - 1.645 * v), sig(vals[i][k] + 1.645 * v)] if v is not None else [None, None])
              for k, v in sds[i].items()}
        out.append({"kind": c.kind, "name": c.name, "form": c.form, "params": round_params(vals[i]),
                    "params_sd": {k: sig(v) for k, v in sds[i].items()}, "params_interval": iv,
                    "interval_level": 0.9, "interval_method": "jacobian",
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
        if runs and fin.phase is not None and th.phase_floor is not None:
            excess.append(fin.phase - th.phase_floor)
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
        "phase": ({"gap_before_db": r(nom.phase), "gap_after_db": r(fin.phase),
                   "noise_floor_db": r(th.phase_floor), "threshold_db": r(th.phase)} if nom.phase is not None else None),
        "best_candidate": ({"effect": top.label, "gap_after_db": r(top.score.band if runs else top.score.crit),
                            "criteria_gap_after_db": r(top.score.crit),
                            "shrink": r(1.0 - (top.score.band if runs else top.score.crit) / g0) if g0 > 0 else 0.0}
                           if top is not None else None),
        "rule": (f"a component is kept when, on held-out {rule_unit}, "
                 + ("one of the band gap, the criteria gap and the transmissibility's phase gap falls by more "
                    "than its threshold and none rises by more than its threshold"
                    if runs else "the summary gap falls by more than the threshold")
                 + "; thresholds max(0.5 x noise floor, 0.01 dB) from the single-candidate step; at most 3 "
                   "components; stop when nothing passes or the gap is at noise"),
    }
    return v


def merge_sensors(v: dict, sensor_comps: list, raw, res: SearchResult) -> None:
    """The verdict with the accepted sensor components in front, judged from the record as it
    is (``raw``: the nominal model's held-out score with no chain)."""
    th, nom = res.thresholds, res.nominal
    fin = res.best.score if res.best is not None else nom
    plant = [c for c in v["components"] if c["kind"] != "sensor"]
    v["components"] = list(sensor_comps) + plant
    v["effect"] = plant[0]["name"] if plant else f"sensor:{sensor_comps[0]['name']}"
    g0, g_s, g1 = raw.band, nom.band, fin.band
    v["gap_before_db"], v["gap_after_db"] = r(g0), r(g1)
    v["sensors_gap_after_db"] = r(g_s)
    v["plant_share_of_gap"] = r(max(0.0, g_s - th.band_floor) / max(g0 - th.band_floor, 1e-12)) if g0 > 0 else None
    v["shrink"] = r(1.0 - g1 / g0) if g0 > 0 else 0.0
    v["shrink_tfe"] = _shrink(_mean_abs(raw.rel, 0), _mean_abs(fin.rel, 0))
    v["shrink_s_tx"] = _shrink(_mean_abs(raw.rel, 1), _mean_abs(fin.rel, 1))
    v["errors"].update({"tfe_before": r(_mean_abs(raw.rel, 0)), "s_tx_before": r(_mean_abs(raw.rel, 1))})
    v["criteria"]["gap_before_db"] = r(raw.crit)
    if v.get("phase") is not None:
        v["phase"]["gap_before_db"] = r(raw.phase)
    if not plant:
        v["explained"] = "complete" if th.at_noise(nom) else "partly"
        excess = [nom.crit - th.crit_floor, g_s - th.band_floor] + (
            [nom.phase - th.phase_floor] if nom.phase is not None and th.phase_floor is not None else [])
        v["residual_above_noise_db"] = r(0.0 if v["explained"] == "complete" else max(0.0, *excess))
    v["rule"] += ("; sensor components (the measurement chain, fitted from the kinematic identity before the plant "
                  "search) come first: kept when they remove at least half of the held-out identity statistic's "
                  "excess over its noise; the gap before is the nominal model's against the record as it is")


def add_command_delay(v: dict, evidence: dict) -> None:
    """A control delay before the recorded command (the command lags the sidecar's law on the
    measured signals, :func:`seat_env.diagnosis.phase.command_evidence`): a component of its
    own, after the sensors. The replay drives the model with the recorded command, so it
    changes no held-out gap; a closed-loop model needs it (``--export-plant`` adds it)."""
    if not evidence.get("delay_before_command"):
        return
    fit = evidence["fit_runs"]
    comp = {"kind": "effect", "name": "control_delay", "form": "command", "params": {"delay_s": r(fit["lag_s"], 5)},
            "params_interval": {"delay_s": [r(x, 5) for x in fit["interval_s"]]}, "interval_level": 0.9,
            "holdout_gap_db": v["gap_after_db"], "evidence": "the recorded command lags the sidecar's law evaluated "
            "on the measured signals: a delay in sensing or computing, before the command was recorded"}
    n_sensor = sum(1 for c in v["components"] if c["kind"] == "sensor")
    v["components"].insert(n_sensor, comp)
    if not [c for c in v["components"] if c["kind"] != "sensor" and c is not comp]:
        v["effect"] = "control_delay"
        if v["explained"] == "none":
            v["explained"] = "complete"

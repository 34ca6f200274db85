"""A finished (or interrupted) sweep's outputs: ``results.csv``, ``results.json``,
the summary over training seeds per setting (mean ± sd and a 95 % bootstrap
interval of the mean), ``best.zip`` and ``best.md``. Each trial's margins carry
their own 95 % interval over the validation excitation seeds."""

from __future__ import annotations

import csv
import io
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from ..atomic import atomic_write, write_json, write_text
from .validation import tag

STATUS_DONE = "done"


def setting_key(values: dict[str, Any]) -> str:
    """A setting's name: its ``--set`` values (``"shipped"`` when it has none)."""
    return " ".join(f"{k}={json.dumps(v)}" for k, v in sorted(values.items())) or "shipped"


def rows_from_grid(grid, ended: bool, early_stopping: bool) -> list[dict[str, Any]]:
    """One row per trial of a Tune ``ResultGrid``: config, seed, status (``done``,
    ``error``, ``stopped`` early by the scheduler, or ``unfinished`` when the run
    was interrupted), final metrics, margins at each point, the evaluation history,
    wall time."""
    rows = []
    for res in grid:
        m = dict(res.metrics or {})
        cfg = res.config or {}
        status = ("error" if res.error else STATUS_DONE if m.get("finished") else
                  "stopped" if ended and early_stopping else "unfinished")
        hist = []
        df = res.metrics_dataframe
        if df is not None and "timesteps" in df:
            hist = [{"timesteps": int(t), "worst_margin": float(w)} for t, w in zip(df["timesteps"], df["worst_margin"])]
        row = {"trial_id": m.get("trial_id") or Path(res.path).name, "setting": setting_key(cfg.get("set", {})),
               "seed": cfg.get("seed"), "set": cfg.get("set", {}), "status": status,
               "timesteps": m.get("timesteps", 0), "wall_s": m.get("wall_s"), "attempts": m.get("attempts"),
               "restored_from": m.get("restored_from"), "error": str(res.error).strip().splitlines()[-1]
               if res.error else "", "path": res.path, "history": hist}
        for k in ("worst_margin", "worst_lower_bound", "mean_margin", "worst_margin_vs_guard", "points_below_front",
                  "points_above_front", "meets_bar"):
            row[k] = m.get(k)
        tags = [k[len("tfe_"):] for k in m if k.startswith("tfe_")]
        row["points"] = {t: {"tfe": m.get(f"tfe_{t}"), "s_tx_mm": m.get(f"s_tx_mm_{t}"), "margin": m.get(f"margin_{t}"),
                             "ci": [m.get(f"margin_lo_{t}"), m.get(f"margin_hi_{t}")]} for t in tags}
        row["checkpoint"] = res.checkpoint.path if res.checkpoint is not None else None
        rows.append(row)
    return sorted(rows, key=lambda r: (r["setting"], r["seed"] if r["seed"] is not None else -1, r["trial_id"]))


def _mean_sd(values: list[float]) -> dict[str, Any]:
    """Mean, sd and a 95 % bootstrap interval of the mean (``scipy.stats.bootstrap``,
    BCa; none below three values) over training seeds."""
    v = np.asarray([x for x in values if x is not None], dtype=float)
    if v.size == 0:
        return {"mean": None, "sd": None, "n": 0, "ci": None}
    ci = None
    if v.size >= 3 and np.ptp(v) > 0:
        from scipy import stats

        res = stats.bootstrap((v,), np.mean, confidence_level=0.95, n_resamples=4999, method="BCa",
                              random_state=np.random.default_rng(0))
        ci = [float(res.confidence_interval.low), float(res.confidence_interval.high)]
    return {"mean": float(v.mean()), "sd": float(v.std(ddof=1)) if v.size > 1 else None, "n": int(v.size), "ci": ci}


def summarise_settings(rows: list[dict], point_tags: list[str]) -> list[dict[str, Any]]:
    """Mean ± sd over the finished seeds of each setting: worst margin, margin vs
    guards, points below the front and the margin at each point."""
    out = []
    for setting in sorted({r["setting"] for r in rows}):
        done = [r for r in rows if r["setting"] == setting and r["status"] == STATUS_DONE]
        s = {"setting": setting, "trials": sum(r["setting"] == setting for r in rows), "done": len(done),
             "seeds": [r["seed"] for r in done]}
        for k in ("worst_margin", "worst_margin_vs_guard", "points_below_front"):
            s[k] = _mean_sd([r[k] for r in done])
        s["points"] = {t: _mean_sd([r["points"].get(t, {}).get("margin") for r in done]) for t in point_tags}
        out.append(s)
    return out


def _pm(ms: dict) -> str:
    if ms["mean"] is None:
        return "—"
    txt = f"{ms['mean']:+.3f} ± {ms['sd']:.3f}" if ms["sd"] is not None else f"{ms['mean']:+.3f}"
    ci = ms.get("ci")
    return txt + (f" [{ci[0]:+.3f}, {ci[1]:+.3f}]" if ci and all(np.isfinite(ci)) else "")


def format_summary(summary: list[dict], front: dict) -> str:
    """The summary as a Markdown table (one row per setting, mean ± sd over seeds)."""
    tags = [tag(p["load_kg"], p["rms_ms2"]) for p in front["points"]]
    heads = [f"{p['load_kg']:g} kg {p['rms_ms2']:.2f}" for p in front["points"]]
    lines = [f"margins against the strongest causal front (every family) on validation seeds {front['seeds']} "
             f"({front['duration_s']:g} s each); per setting: mean ± sd over training seeds [95 % bootstrap interval of "
             "the mean] (positive = below the front); points below: below it with 95 % confidence over the excitation "
             "seeds", "",
             "| setting | seeds done | worst margin | " + " | ".join(heads) + " | worst vs guards | points below |",
             "|---|---|---|" + "---|" * len(heads) + "---|---|"]
    for s in summary:
        pb = s["points_below_front"]
        pb_txt = "—" if pb["mean"] is None else f"{pb['mean']:.1f} / {len(tags)}"
        lines.append(f"| {s['setting']} | {s['done']} of {s['trials']} | {_pm(s['worst_margin'])} | "
                     + " | ".join(_pm(s["points"][t]) for t in tags)
                     + f" | {_pm(s['worst_margin_vs_guard'])} | {pb_txt} |")
    return "\n".join(lines)


def _csv_text(rows: list[dict], point_tags: list[str]) -> str:
    set_keys = sorted({k for r in rows for k in r["set"]})
    cols = ["trial_id", "setting", "seed", *[f"set.{k}" for k in set_keys], "status", "timesteps", "wall_s",
            "attempts", "restored_from", "worst_margin", "worst_lower_bound", "mean_margin", "worst_margin_vs_guard",
            "points_below_front", "points_above_front", "meets_bar"]
    for t in point_tags:
        cols += [f"tfe_{t}", f"s_tx_mm_{t}", f"margin_{t}", f"margin_lo_{t}", f"margin_hi_{t}"]
    cols += ["error", "path"]
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(cols)
    for r in rows:
        flat = {**r, **{f"set.{k}": json.dumps(v) for k, v in r["set"].items()}}
        for t in point_tags:
            p = r["points"].get(t, {})
            ci = p.get("ci") or [None, None]
            flat.update({f"tfe_{t}": p.get("tfe"), f"s_tx_mm_{t}": p.get("s_tx_mm"), f"margin_{t}": p.get("margin"),
                         f"margin_lo_{t}": ci[0], f"margin_hi_{t}": ci[1]})
        w.writerow(["" if flat.get(c) is None else flat.get(c) for c in cols])
    return buf.getvalue()


def best_row(rows: list[dict], metric: str) -> dict | None:
    done = [r for r in rows if r["status"] == STATUS_DONE and r[metric] is not None and math.isfinite(r[metric])]
    return max(done, key=lambda r: r[metric]) if done else None


def model_card(best: dict, spec: dict, front: dict, summary: list[dict], command: str) -> str:
    setting = next(s for s in summary if s["setting"] == best["setting"])
    lines = ["# Model card: `best.zip` of a `seat-env sweep`", "",
             f"- **Sweep**: `{command}` (config `{spec['name']}`, {spec['algo'].upper()}, training config "
             f"`{spec['train_config'] or spec['algo']}`)",
             f"- **Trial**: {best['trial_id']}, seed {best['seed']}, setting `{best['setting']}`",
             f"- **Timesteps**: {best['timesteps']:,}; wall time {best['wall_s']} s; attempts {best['attempts']}",
             f"- **Chosen by**: the highest `{spec['metric']}` ({best[spec['metric']]:+.3f}) on the validation "
             f"seeds {front['seeds']}; the benchmark seeds were not used. Its setting over "
             f"{setting['done']} seeds: worst margin {_pm(setting['worst_margin'])}.",
             "- **Benchmark it** with `seat-env benchmark controllers --policy best.zip` (seeds 31001-31008).",
             "", f"## Validation ({front['duration_s']:g} s per run, plant `{front['plant']}`)", "",
             "| load kg | rms m/s² | policy TFE | policy s_tx mm | envelope TFE at that stroke | margin [95 % CI] |",
             "|---|---|---|---|---|---|"]
    for p in best["final_points"]:
        q = p["policy"]
        e = q["margins"]["envelope"]
        f = f"{e['front_tfe']:.3f}" + (" (edge)" if e["extrapolated"] else "")
        lo, hi = e["ci"]
        ci = f"[{lo:+.3f}, {hi:+.3f}]" if lo is not None and hi is not None else "[—]"
        lines.append(f"| {p['load_kg']:g} | {p['rms_ms2']:.2f} | {q['tfe']:.3f} | {q['s_tx_mm']:.1f} | {f} | "
                     f"{e['value']:+.3f} {ci} |")
    return "\n".join(lines) + "\n"


def write_outputs(out: Path, rows: list[dict], spec: dict, front: dict, command: str) -> dict[str, Any]:
    """Write every output of the sweep in ``out``; returns the ``results.json`` record."""
    tags = [tag(p["load_kg"], p["rms_ms2"]) for p in front["points"]]
    summary = summarise_settings(rows, tags)
    best = best_row(rows, spec["metric"])
    record: dict[str, Any] = {"command": command, "spec": spec, "validation_seeds": front["seeds"],
                              "trials": rows, "summary": summary, "best": None}
    if best is not None:
        with _checkpoint_dir(best["checkpoint"]) as d:
            policy = (Path(d) / "policy.zip").read_bytes()
            best["final_points"] = json.loads((Path(d) / "state.json").read_text())["points"]
        atomic_write(out / "best.zip", lambda fh: fh.write(policy), binary=True)
        write_text(out / "best.md", model_card(best, spec, front, summary, command))
        record["best"] = {"trial_id": best["trial_id"], "seed": best["seed"], "setting": best["setting"],
                          spec["metric"]: best[spec["metric"]], "policy": str(out / "best.zip"),
                          "card": str(out / "best.md"), "points": best.pop("final_points")}
    write_text(out / "results.csv", _csv_text(rows, tags))
    write_json(out / "results.json", record)
    return record


def _checkpoint_dir(path: str):
    from ray import tune

    return tune.Checkpoint(path).as_directory()

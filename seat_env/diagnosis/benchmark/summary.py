"""The benchmark's summary over its cases (rates, confusion, errors, coverage, shrink, time) and
its printed table."""

from __future__ import annotations

import numpy as np

from .draws import KINDS


def _q(v: list, q: float) -> float | None:
    return float(np.quantile(v, q)) if v else None


def summarise(results: list, wall_s: float) -> dict:
    """Rates, confusion, parameter errors, coverage, shrink and time over the cases."""
    by = {k: [r for r in results if r["kind"] == k] for k in KINDS}
    singles = by["effect"] + by["calibration"] + by["sensor"]

    def rate(rs, key):
        return {"n": len(rs), "hits": sum(bool(r[key]) for r in rs),
                "rate": (sum(bool(r[key]) for r in rs) / len(rs)) if rs else None}
    errors = {k: [e["rel_error"] for r in by[k] + by["compound"] for e in r["errors"] if e["part"].startswith(k)]
              for k in ("effect", "calibration", "sensor")}
    covered = [c["inside"] for r in results for c in r["covered"]]
    confusion: dict = {}
    for r in results:
        row = "+".join(r["truth_causes"]) or "none"
        col = "+".join(r["answer_causes"]) or "none"
        confusion.setdefault(row, {}).setdefault(col, 0)
        confusion[row][col] += 1
    shrink = [r["shrink"] for r in results if r["kind"] != "none" and r["shrink"] is not None]
    times, cpu = [r["time_s"] for r in results], [r["cpu_s"] for r in results]
    faults = {}
    for r in by["sensor"]:
        faults.setdefault(r["truth"][0]["fault"], []).append(r)
    return {"single": rate(singles, "exact"), "single_named": rate(singles, "all_parts"),
            "by_kind": {k: rate(by[k], "exact" if k != "compound" else "all_parts") for k in KINDS if k != "none"},
            "by_sensor_fault": {f: rate(rs, "exact") for f, rs in sorted(faults.items())},
            "compound_both": rate(by["compound"], "all_parts"),
            "none_false_positive": {"n": len(by["none"]), "hits": sum(bool(r["answer_causes"]) for r in by["none"]),
                                    "rate": (sum(bool(r["answer_causes"]) for r in by["none"]) / len(by["none"]))
                                    if by["none"] else None},
            "complete_with_wrong_cause": sum(bool(r["complete_wrong"]) for r in results),
            "param_rel_error": {k: {"n": len(v), "median": _q(v, 0.5), "p90": _q(v, 0.9)} for k, v in errors.items()},
            "coverage_90": {"n": len(covered), "rate": (sum(covered) / len(covered)) if covered else None},
            "shrink": {"n": len(shrink), "p10": _q(shrink, 0.1), "median": _q(shrink, 0.5), "p90": _q(shrink, 0.9)},
            "time_s": {"median": _q(times, 0.5), "p90": _q(times, 0.9), "max": max(times) if times else None,
                       "wall": round(wall_s, 1), "cpu_median": _q(cpu, 0.5), "cpu_p90": _q(cpu, 0.9)},
            "confusion": confusion}


def _pct(x) -> str:
    return "-" if x is None else f"{100 * x:.0f} %"


def format_benchmark(result: dict) -> str:
    s, st = result["summary"], result["settings"]
    lines = [f"diagnosis benchmark: {st['cases']} cases, seed {st['seed']}, runs of {st['duration_s']:g} s "
             f"(4 fit + 2 held out)", ""]
    for key, label in (("single", "single causes named exactly"), ("compound_both", "compounds with both parts"),
                       ("none_false_positive", "false positives on none")):
        x = s[key]
        lines.append(f"{label:<32} {x['hits']:>3} / {x['n']:<3} {_pct(x['rate'])}")
    for k, x in s["by_kind"].items():
        lines.append(f"  {k:<30} {x['hits']:>3} / {x['n']:<3} {_pct(x['rate'])}")
        if k == "sensor":
            for f, y in s.get("by_sensor_fault", {}).items():
                lines.append(f"    {f:<28} {y['hits']:>3} / {y['n']:<3} {_pct(y['rate'])}")
    lines.append(f"{'complete verdicts, wrong cause':<32} {s['complete_with_wrong_cause']:>3}")
    for k, x in s["param_rel_error"].items():
        med = "-" if x["median"] is None else f"{100 * x['median']:.1f} %"
        p90 = "-" if x["p90"] is None else f"{100 * x['p90']:.1f} %"
        lines.append(f"parameter error, {k:<15} median {med}, 90th pct {p90} (n {x['n']})")
    cov = s["coverage_90"]
    lines.append(f"90 % intervals holding the truth  {_pct(cov['rate'])} (n {cov['n']})")
    sh = s["shrink"]
    if sh["n"]:
        lines.append(f"shrink (not none)                 p10 {_pct(sh['p10'])}, median {_pct(sh['median'])}, "
                     f"p90 {_pct(sh['p90'])}")
    t = s["time_s"]
    cpu = f"; CPU median {t['cpu_median']:.0f} s, p90 {t['cpu_p90']:.0f} s" if t.get("cpu_median") is not None else ""
    lines.append(f"time per case                     median {t['median']:.0f} s, p90 {t['p90']:.0f} s{cpu}; "
                 f"wall {t['wall']:.0f} s")
    lines += ["", "confusion (truth -> answer: count)"]
    for row, cols in sorted(s["confusion"].items()):
        lines.append(f"  {row:<40} " + ", ".join(f"{c}: {n}" for c, n in sorted(cols.items(), key=lambda p: -p[1])))
    return "\n".join(lines)

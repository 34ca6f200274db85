"""The tables of ``seat-env benchmark controllers`` (Markdown, as printed)."""

from __future__ import annotations

from .families import FAMILIES
from .intervals import finite


def ci_text(est: dict | None, digits: int = 3) -> str:
    """``+0.012 [+0.004, +0.020]`` (an estimate and its 95 % interval)."""
    if est is None or not finite(est.get("value")):
        return "—"
    lo, hi = est["ci"]
    if not (finite(lo) and finite(hi)):
        return f"{est['value']:+.{digits}f} [—]"
    return f"{est['value']:+.{digits}f} [{lo:+.{digits}f}, {hi:+.{digits}f}]"


def share_text(est: dict | None) -> str:
    if est is None or not finite(est.get("value")):
        return "—"
    lo, hi = est["ci"]
    ci = f" [{lo:.0%}, {hi:.0%}]" if finite(lo) and finite(hi) else ""
    return f"{est['value']:.0%}{ci}"


def _heads(points) -> list[str]:
    return [f"{p['load_kg']:g} kg {p['rms_ms2']:.2f}" for p in points]


def family_tables(result: dict) -> list[str]:
    pts = result["points"]
    head = "| family | " + " | ".join(_heads(pts)) + " |"
    rule = "|---|" + "---|" * len(pts)
    out = []
    for key, title in (("margin_vs_classical", "best setting's margin over the classical (constant + sky-hook) front "
                                               "(*: it uses less stroke than any classical controller, compared with "
                                               "the least-stroke one)"),
                       ("margin_vs_guard", "best setting's margin over the stroke-guard front (*: as above)"),
                       ("gap_share", "largest share of the classical front -> clairvoyant limit gap one setting "
                                     "closes")):
        if not any(key in p["families"].get(f, {}) for p in pts for f in FAMILIES):
            continue
        out += ["", f"**{title}** (95 % CI over seeds)", "", head, rule]
        fmt = share_text if key == "gap_share" else ci_text
        for fam in FAMILIES:
            if not any(fam in p["families"] for p in pts):
                continue
            cells = []
            for p in pts:
                est = p["families"].get(fam, {}).get(key)
                cells.append(fmt(est) + ("*" if est and est.get("extrapolated") else ""))
            out.append(f"| {fam} | " + " | ".join(cells) + " |")
    return out


def policy_table(result: dict) -> list[str]:
    pts = result["points"]
    if "policy" not in pts[0]:
        return []
    out = ["", f"**policy** `{result['policy']}`: margin over each front at its own stroke (95 % CI; positive = "
           "below the front; * = less stroke than any controller of that front, compared with its least-stroke one)",
           "", "| load kg | RMS m/s² | TFE | s_tx mm | vs envelope | vs classical | vs guards | vs MPC | share of gap | "
           "share of envelope gap |", "|---|---|---|---|---|---|---|---|---|---|"]
    for p in pts:
        q = p["policy"]
        m = q["margins"]

        def cell(name):
            return ci_text(m.get(name)) + ("*" if m.get(name, {}).get("extrapolated") else "")

        out.append(f"| {p['load_kg']:g} | {p['rms_ms2']:.2f} | {q['tfe']:.3f} | {q['s_tx_mm']:.1f} | {cell('envelope')} | "
                   f"{cell('classical')} | {cell('guard')} | {cell('mpc')} | {share_text(q.get('gap_share'))} | "
                   f"{share_text(q.get('gap_share_envelope'))} |")
    s = result["summary"]
    e = s["envelope"]
    out += ["", f"below the envelope with 95 % confidence at {e['points_below']}/{s['points']} points, above it at "
            f"{e['points_above']}; worst margin {e['worst_margin']:+.3f} (worst lower bound "
            f"{'—' if e['worst_lower_bound'] is None else format(e['worst_lower_bound'], '+.3f')}); "
            f"bar (below at >= {s['points'] - 1}, above at none): {'meets' if s['meets_bar'] else 'FAILS'}"]
    out.append("  share of gap: of the classical front -> clairvoyant limit distance at the policy's stroke; "
               "share of envelope gap: of the envelope -> limit distance (negative: above the envelope)")
    for name in ("classical", "guard", "mpc"):
        if name in s:
            out.append(f"  against the {name} front: below at {s[name]['points_below']}/{s['points']}, above at "
                       f"{s[name]['points_above']}")
    return out


def format_front(result: dict) -> str:
    pts = result["points"]
    n = len(pts[0]["controllers"])
    lim = result.get("limit")
    lines = [f"{n} causal controllers in {len(result['families'])} families, seeds {result['seeds'][0]}-"
             f"{result['seeds'][-1]} ({len(result['seeds'])}), {result['duration_s']:g} s each, control "
             f"{result['control_hz']:g} Hz; intervals: 95 % bootstrap over seeds (paired)",
             "clairvoyant limit: " + (f"cached {lim['key']} ({lim['method']})" if lim else
                                      "not in the cache for these seeds (benchmark controllers --limit compute)")]
    lines += ["", "| load kg | RMS m/s² | 0 V: TFE @ s_tx | envelope's best setting | limit: lowest TFE @ s_tx |",
              "|---|---|---|---|---|"]
    for p in pts:
        zero = next(c for c in p["controllers"] if c["family"] == "constant")
        best = min(p["controllers"], key=lambda c: c["tfe"])
        ltxt = "—"
        if p.get("limit"):
            k = min(range(len(p["limit"]["tfe"])), key=lambda j: p["limit"]["tfe"][j])
            ltxt = f"{p['limit']['tfe'][k]:.3f} @ {p['limit']['s_tx_mm'][k]:.1f}"
        lines.append(f"| {p['load_kg']:g} | {p['rms_ms2']:.2f} | {zero['tfe']:.3f} @ {zero['s_tx_mm']:.1f} | "
                     f"{best['family']} {best['label']}: {best['tfe']:.3f} @ {best['s_tx_mm']:.1f} | {ltxt} |")
    lines += family_tables(result)
    lines += policy_table(result)
    t = result.get("timing")
    if t:
        lines += ["", f"run time: {t['wall_s']:.0f} s wall, {t['cpu_s']:.0f} s CPU (all threads)"]
    return "\n".join(lines)

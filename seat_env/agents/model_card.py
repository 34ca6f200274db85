"""The model card beside a shipped policy: how it was trained and how it scores."""

from __future__ import annotations

import json
import math
from pathlib import Path


def model_card(train_record: dict, front: dict, command: str, meta: dict, notes: str = "",
               name: str = "seat_env/agents/pretrained/best.zip", robustness: dict | None = None,
               config: str | None = None) -> str:
    cfg = train_record["config"]
    lines = [
        f"# Model card: `{name}`",
        "",
        f"- **Algorithm**: {train_record['algo'].upper()} (Stable-Baselines3), policy `{cfg.get('policy')}` "
        f"{cfg.get('policy_kwargs')}",
        f"- **Trained by**: `{command}`",
        f"- **Config**: `configs/train/{config or train_record['algo']}.yaml` with the overrides in the command; "
        f"env `{json.dumps(cfg.get('env', {}))}`",
        f"- **Timesteps**: {train_record['total_timesteps']:,} with {train_record['n_envs']} envs, seed "
        f"{train_record['seed']}",
        f"- **Wall time on this machine** (2 cores, shared): {train_record['wall_s']:.0f} s "
        f"({train_record['steps_per_s']:.0f} steps/s)",
        f"- **Actions**: [-1, 1] mapped onto [{meta['u_min']:g}, {meta['u_max']:g}] V; "
        f"observations divided by {cfg.get('obs_scale')}"
        + (f", the last {meta['frame_stack']} stacked (oldest first)" if int(meta.get("frame_stack", 1)) > 1 else ""),
    ]
    if notes:
        lines.append(f"- **Selection**: {notes}")
    lines += [""] + evaluation_section(front, name)
    if robustness:
        lines += robustness_section(robustness, name)
    return "\n".join(lines)


def _ci(est: dict) -> str:
    lo, hi = est["ci"]
    if lo is None or hi is None or not (math.isfinite(lo) and math.isfinite(hi)):
        return f"{est['value']:+.3f} [—]"
    return f"{est['value']:+.3f} [{lo:+.3f}, {hi:+.3f}]"


def evaluation_section(front: dict, name: str) -> list[str]:
    """Markdown: the policy's margins over the strongest causal front (the envelope of
    every family), the classical and the guard fronts, with 95 % intervals."""
    lines = [f"## Evaluation (`seat-env benchmark controllers --policy {name}`)", "",
             f"Excitation seeds {front['seeds'][0]}-{front['seeds'][-1]} ({len(front['seeds'])}, never used in "
             f"training), {front['duration_s']:g} s per evaluation, control at {front['control_hz']:g} Hz. A front is the "
             "lowest mean TFE of a family's settings using no more mean stroke; the envelope is that of every causal "
             "family (docs/results/front.md). Margins: front TFE at the policy's stroke minus its TFE (positive = below "
             "the front), with 95 % bootstrap intervals over the seeds (paired).", "",
             "| load kg | rms m/s² | policy TFE | policy s_tx mm | envelope at that stroke | margin vs envelope | "
             "vs classical | vs guards | share of gap |",
             "|---|---|---|---|---|---|---|---|---|"]
    for p in front["points"]:
        q = p["policy"]
        m = q["margins"]
        f = f"{m['envelope']['front_tfe']:.3f}" + (" (edge)" if m["envelope"]["extrapolated"] else "")
        share = q.get("gap_share")
        stxt = f"{share['value']:.0%}" if share and share["value"] is not None and math.isfinite(share["value"]) \
            else "—"
        lines.append(f"| {p['load_kg']:g} | {p['rms_ms2']:.2f} | {q['tfe']:.3f} | {q['s_tx_mm']:.1f} | {f} | "
                     f"{_ci(m['envelope'])} | {_ci(m['classical'])} | {_ci(m['guard'])} | {stxt} |")
    s = front["summary"]
    e = s["envelope"]
    lines += ["", f"Below the envelope with 95 % confidence at {e['points_below']} of {s['points']} points, above it "
              f"with 95 % confidence at {e['points_above']} (worst margin {e['worst_margin']:+.3f}): "
              + ("**meets** the bar" if s["meets_bar"] else "**fails** the bar")
              + f" (below at >= {s['points'] - 1}, above at none). Against the classical front: below at "
              f"{s['classical']['points_below']} of {s['points']}; against the guards: below at "
              f"{s['guard']['points_below']}. Share of gap: the share of the distance from the classical front down "
              "to the clairvoyant limit that the policy closes at its stroke.",
              "(edge): the policy uses less stroke than every controller; it is compared with the one of least "
              "stroke, a conservative reading since the front only rises towards less stroke.", ""]
    return lines


def robustness_section(result: dict, name: str) -> list[str]:
    """Markdown: the margin over the envelope recomputed on each plant (``benchmark robustness``)."""
    rows = result["rows"]
    points = sorted({(r["load_kg"], r["rms_ms2"]) for r in rows})
    lines = [f"## Robustness (`seat-env benchmark robustness --policy {name}`)", "",
             f"Excitation seeds {result['seeds'][0]}-{result['seeds'][-1]} ({len(result['seeds'])}), "
             f"{result['duration_s']:g} s; every causal family is recomputed on each plant; every controller reads the "
             "model preset, none the plant's truth. Margin over the envelope [95 % CI].", "",
             "| plant | " + " | ".join(f"{m:g} kg {r:.2f}" for m, r in points) + " | below | above | bar |",
             "|---|" + "---|" * (len(points) + 3)]
    for p in result["plants"]:
        ms = {(r["load_kg"], r["rms_ms2"]): r for r in rows if r["plant"] == p["plant"]}
        lines.append(f"| {p['plant']} | " + " | ".join(_ci({"value": ms[pt]["margin"], "ci": ms[pt]["ci"]})
                                                      for pt in points)
                     + f" | {p['points_below_front']}/{p['points']} | {p['points_above_front']} | "
                     + ("meets" if p["meets_bar"] else "**fails**") + " |")
    ok = sum(p["meets_bar"] for p in result["plants"])
    lines += ["", f"Bar: below the envelope with 95 % confidence at all points but one and above it with 95 % "
              f"confidence at none: met on {ok} of {len(result['plants'])} plants.", ""]
    return lines


def refresh_card(card: str | Path, front_json: str | Path, robustness_json: str | Path | None = None,
                 name: str | None = None) -> None:
    """Re-score an existing card: keep its header (everything above ``## Evaluation``:
    how the policy was trained and chosen) and write the evaluation section anew from a
    ``benchmark controllers`` JSON, and the robustness section from a ``benchmark
    robustness`` JSON when one is given (otherwise the card's own is kept as it was)."""
    from seat_env.atomic import write_text

    text = Path(card).read_text()
    head, _, rest = text.partition("\n## Evaluation")
    old_robustness = rest.partition("\n## Robustness")[2]
    front = json.loads(Path(front_json).read_text())
    name = name or front.get("policy") or str(card)
    lines = [head.rstrip("\n"), ""] + evaluation_section(front, name)
    if robustness_json:
        lines += robustness_section(json.loads(Path(robustness_json).read_text()), name)
    elif old_robustness:
        lines += ["## Robustness" + old_robustness.rstrip("\n"), ""]
    write_text(card, "\n".join(lines))

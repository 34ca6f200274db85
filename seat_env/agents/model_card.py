"""The model card beside a shipped policy: how it was trained and how it scores."""

from __future__ import annotations

import json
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
    lines += [
        "",
        f"## Evaluation (`seat-env benchmark controllers --policy {name}`)",
        "",
        f"Excitation seeds {front['seeds']} (never used in training), {front['duration_s']:g} s per "
        f"evaluation, control at {front['control_hz']:g} Hz; the classical front is the lowest TFE of "
        "constant voltages and sky-hook gains using no more stroke.",
        "",
        "| load kg | rms m/s² | policy TFE | policy s_tx mm | front TFE at that stroke | margin | "
        "guard front | margin vs guards |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for p in front["points"]:
        q = p["policy"]
        f = f"{q['front_tfe']:.3f}" + (" (edge)" if q["front_extrapolated"] else "")
        m = f"{q['margin']:+.3f}"
        g = f"{q['guard_front_tfe']:.3f}" + (" (edge)" if q["guard_front_extrapolated"] else "")
        mg = f"{q['margin_vs_guard']:+.3f}"
        lines.append(f"| {p['load_kg']:g} | {p['rms_ms2']:.2f} | {q['tfe']:.3f} | {q['s_tx_mm']:.1f} | {f} | {m} | "
                     f"{g} | {mg} |")
    s = front["summary"]
    lines += ["", f"Below the classical front by more than {front['win_margin']} at {s['points_below_front']} of "
              f"{s['points']} points; worst margin {s['worst_margin']:+.3f}. Below the stroke-guard front at "
              f"{s['points_below_guard_front']} of {s['points']} points (worst {s['worst_margin_vs_guard']:+.3f}).",
              "(edge): the policy uses less stroke than every controller of that family; it is compared with the "
              "one of least stroke, a conservative reading since the front only rises towards less stroke.", ""]
    if robustness:
        lines += robustness_section(robustness, name)
    return "\n".join(lines)


def robustness_section(result: dict, name: str) -> list[str]:
    """Markdown: the margin over the front recomputed on each plant (``benchmark robustness``)."""
    rows = result["rows"]
    points = sorted({(r["load_kg"], r["rms_ms2"]) for r in rows})
    lines = [f"## Robustness (`seat-env benchmark robustness --policy {name}`)", "",
             f"Excitation seeds {result['seeds']}, {result['duration_s']:g} s; the classical front is recomputed on "
             "each plant; every controller reads the model preset, none the plant's truth.", "",
             "| plant | " + " | ".join(f"{m:g} kg {r:.2f}" for m, r in points) + " | below front | worst | bar |",
             "|---|" + "---|" * (len(points) + 3)]
    for p in result["plants"]:
        ms = {(r["load_kg"], r["rms_ms2"]): r["margin"] for r in rows if r["plant"] == p["plant"]}
        lines.append(f"| {p['plant']} | " + " | ".join(f"{ms[pt]:+.3f}" for pt in points)
                     + f" | {p['points_below_front']}/{p['points']} | {p['worst_margin']:+.3f} | "
                     + ("meets" if p["meets_bar"] else "**fails**") + " |")
    ok = sum(p["meets_bar"] for p in result["plants"])
    lines += ["", f"Bar: below the front by more than {result['win_margin']} at all points but one and nowhere above "
              f"it by more than {result['loss_margin']}: met on {ok} of {len(result['plants'])} plants.", ""]
    return lines


def write_card(train_json: str | Path, front_json: str | Path, policy_zip: str | Path, out: str | Path,
               command: str, notes: str = "", robustness_json: str | Path | None = None,
               config: str | None = None) -> None:
    from seat_env.atomic import write_text

    from .policy import read_metadata

    rec = json.loads(Path(train_json).read_text())
    front = json.loads(Path(front_json).read_text())
    rob = json.loads(Path(robustness_json).read_text()) if robustness_json else None
    write_text(out, model_card(rec, front, command, read_metadata(policy_zip), notes, name=str(policy_zip),
                               robustness=rob, config=config))

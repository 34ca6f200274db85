"""The human-readable diagnosis: ``report.md`` and its PNG figures.

Figures (measured runs): measured vs nominal vs augmented (the accepted
model) transmissibility and seat-acceleration PSD of the held-out runs, the
band-wise gap (nominal vs accepted model vs noise floor), the ranking of the
single candidates. Summary-level tables: the
criteria per row (measured, nominal, augmented) and the ranking.

Everything is drawn into a temporary folder beside the target and moved into
place at the end, so a failure leaves no half-written report.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path
import numpy as np

from .. import metrics
from ..plant import kernel as K
from . import gap


def write_report(result: dict, plots: dict, out_dir) -> Path:
    out = Path(out_dir)
    parent = out.parent if str(out.parent) else Path(".")
    parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(dir=parent, prefix=f".{out.name}.", suffix=".tmp"))
    try:
        figures = _figures(result, plots, tmp)
        (tmp / "report.md").write_text(_markdown(result, figures))
        out.mkdir(parents=True, exist_ok=True)
        for f in sorted(tmp.iterdir()):
            os.replace(f, out / f.name)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return out / "report.md"


# ------------------------------------------------------------------ figures

def _figures(result: dict, plots: dict, d: Path) -> list[tuple[str, str]]:
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    figs: list[tuple[str, str]] = []
    if plots.get("kind") == "runs":
        held = plots["held"][:4]
        best = plots["best"]
        n = len(held)
        fig, axes = plt.subplots(n, 1, figsize=(7, 2.6 * n), squeeze=False)
        for ax, i in zip(axes[:, 0], range(n)):
            rd = held[i]
            sel = rd.excited & (rd.f >= 0.4) & (rd.f <= 11.5)
            ax.semilogx(rd.f[sel], 20 * np.log10(rd.Tm[sel]), "k-", lw=1.5, label="measured")
            ax.semilogx(rd.f[sel], 20 * np.log10(plots["held_T"]["nominal"][i][sel]), "C0--", label="nominal")
            ax.semilogx(rd.f[sel], 20 * np.log10(plots["held_T"]["augmented"][i][sel]), "C3-", lw=1,
                        label=f"+ {best}")
            ax.set_ylabel("|T| dB")
            ax.set_title(f"{rd.name} ({rd.controller}, {rd.load_kg:g} kg, {rd.rms_base:.2f} m/s²)", fontsize=9)
            ax.grid(True, which="both", alpha=0.3)
        axes[0, 0].legend(fontsize=8)
        axes[-1, 0].set_xlabel("frequency, Hz")
        _save(plt, fig, d, "transmissibility.png",
              "Held-out runs: transmissibility, measured vs nominal vs augmented", figs)

        fig, axes = plt.subplots(n, 1, figsize=(7, 2.6 * n), squeeze=False)
        for ax, i in zip(axes[:, 0], range(n)):
            rd = held[i]
            for sig, style, lab in ((rd.a_seat, "k-", "measured"),
                                    (plots["held_recs"]["nominal"][i][:, K.TRAJECTORY.a_seat], "C0--", "nominal"),
                                    (plots["held_recs"]["augmented"][i][:, K.TRAJECTORY.a_seat], "C3-", f"+ {best}")):
                f, p = metrics.psd(sig, rd.fs, seg_s=gap.SEG_S)
                sel = (f >= 0.4) & (f <= 20)
                ax.loglog(f[sel], p[sel], style, lw=1, label=lab)
            ax.set_ylabel("PSD (m/s²)²/Hz")
            ax.set_title(f"{rd.name}: seat acceleration", fontsize=9)
            ax.grid(True, which="both", alpha=0.3)
        axes[0, 0].legend(fontsize=8)
        axes[-1, 0].set_xlabel("frequency, Hz")
        _save(plt, fig, d, "psd.png", "Held-out runs: seat-acceleration PSD", figs)

        bands = result["gap"]["bands"]
        x = np.arange(len(bands["centres_hz"]))
        fig, ax = plt.subplots(figsize=(7.5, 3.2))
        w = 0.27
        ax.bar(x - w, _nan(bands["holdout_nominal_db"]), w, label="nominal")
        ax.bar(x, _nan(bands["holdout_best_db"]), w, label=f"+ {best}", color="C3")
        ax.bar(x + w, _nan(bands["holdout_floor_db"]), w, label="noise floor", color="0.6")
        ax.set_xticks(x, [f"{c:g}" for c in bands["centres_hz"]], fontsize=8)
        ax.set_xlabel("one-third-octave band centre, Hz")
        ax.set_ylabel("mean |dB error|")
        ax.set_title("gap per band, held-out runs", fontsize=10)
        ax.legend(fontsize=8)
        _save(plt, fig, d, "gap_bands.png",
              "Gap per band on held-out runs: nominal vs accepted model vs noise floor", figs)
    elif plots.get("kind") == "table":
        rows = plots["rows"]
        fig, axes = plt.subplots(1, 2, figsize=(9, 3.4))
        keys = sorted({(r["controller"], r["load_kg"]) for r in rows})
        for j, crit in enumerate(("tfe", "s_tx_mm")):
            ax = axes[j]
            for c_i, key in enumerate(keys):
                sel = sorted([r for r in rows if (r["controller"], r["load_kg"]) == key], key=lambda r: r["rms_ms2"])
                xs = [r["rms_ms2"] for r in sel]
                lab = f"{key[0]} {key[1]:g} kg"
                ax.plot(xs, [r["measured"][crit] for r in sel], "ko-", label=f"measured {lab}")
                ax.plot(xs, [r["nominal"][crit] for r in sel], "C0s--", label=f"nominal {lab}")
                ax.plot(xs, [r["augmented"][crit] for r in sel], "C3^-", label=f"+ {plots['best']} {lab}")
                idx = [rows.index(r) for r in sel]
                for k, (e, pred) in enumerate(sorted(plots.get("candidates", {}).items())):
                    if e == plots["best"]:
                        continue
                    ax.plot(xs, [pred[i][j] for i in idx], ":", color=f"C{4 + k}", lw=1,
                            label=f"+ {e}" if c_i == 0 else None)
            ax.set_xlabel("base RMS, m/s²")
            ax.set_ylabel("TFE" if crit == "tfe" else "s_tx, mm")
            ax.grid(True, alpha=0.3)
        axes[0].legend(fontsize=7)
        _save(plt, fig, d, "criteria.png",
              "Criteria per row: measured vs nominal vs augmented (held-out predictions)", figs)

    cands = result["candidates"]
    v = result["verdict"]
    fig, ax = plt.subplots(figsize=(6.5, 0.45 * len(cands) + 1.4))
    names = [c["effect"] for c in cands][::-1]
    vals = [c["holdout_gap_db"] for c in cands][::-1]
    kept = {c["name"] for c in v["components"]}
    ax.barh(names, vals, color=["C3" if n.split("/")[0] in kept else "C1" for n in names])
    ax.axvline(v["gap_before_db"], color="C0", ls="--", label="nominal")
    ax.axvline(v["gap_before_db"] - v["threshold_db"], color="k", ls=":", label="nominal - noise threshold")
    ax.axvline(v["noise_floor_db"], color="0.5", ls="-.", label="noise floor")
    if v["components"]:
        ax.axvline(v["gap_after_db"], color="C3", ls="-", lw=1, label="accepted model")
    ax.set_xlabel("held-out gap, dB")
    ax.legend(fontsize=7, loc="best", framealpha=0.6)
    _save(plt, fig, d, "ranking.png", "Single candidates ranked by held-out gap (red: accepted components)", figs)
    return figs


def _save(plt, fig, d, name: str, caption: str, figs: list) -> None:
    """Write ``fig`` as ``d/name`` and list it with its caption for the report."""
    fig.tight_layout()
    fig.savefig(d / name, dpi=110)
    plt.close(fig)
    figs.append((name, caption))


def _nan(vals):
    return [np.nan if v is None else v for v in vals]


# ------------------------------------------------------------------ markdown

def _md_params(c: dict) -> str:
    out = []
    for k, v in c["params"].items():
        sd = c.get("params_sd", {}).get(k)
        b = " (at bound)" if c.get("at_bound", {}).get(k) else ""
        out.append(f"{k} = {v:.4g}" + (f" ± {sd:.2g}" if sd is not None else "") + b)
    return ", ".join(out)


def _markdown(result: dict, figures: list) -> str:
    w, v = result["where"], result["verdict"]
    unit = "rows" if result["input"]["kind"] == "table" else "runs"
    L = ["# Sim-to-real diagnosis", "", f"**{result['line']}**", ""]
    L += ["## Where", "", f"- {w['summary']}"]
    if w.get("band_hz"):
        L.append(f"- band: {w['band_hz'][0]:g}-{w['band_hz'][1]:g} Hz (one-third-octave centres)")
    if w.get("rms_ms2"):
        L.append(f"- intensities: {', '.join(f'{x:g}' for x in w['rms_ms2'])} m/s²")
    L += [f"- {unit} with the largest gap: {', '.join(w['runs'])}", f"- controller: {w['controller']}",
          f"- time: {w['time_s'] if w['time_s'] else 'no growth through the runs'}", ""]
    L += ["## Verdict", "",
          f"- explanation: **{v['explained']}**" + (f" ({v['residual_above_noise_db']:.2f} dB remain above noise)"
                                                    if v["explained"] == "partly" else ""),
          f"- held-out gap: {v['gap_before_db']:.3f} dB (nominal) -> {v['gap_after_db']:.3f} dB; shrink "
          f"{100 * v['shrink']:.0f} %",
          f"- held-out TFE error {100 * v['errors']['tfe_before']:.1f} % -> {100 * v['errors']['tfe_after']:.1f} %, "
          f"s_tx error {100 * v['errors']['s_tx_before']:.1f} % -> {100 * v['errors']['s_tx_after']:.1f} %",
          f"- noise floor {v['noise_floor_db']:.3f} dB; threshold {v['threshold_db']:.3f} dB ({v['rule']})",
          f"- held out: {result['holdout_method']}"]
    if v.get("plant_file"):
        L.append(f"- corrected plant: `{v['plant_file']}`")
    L.append("")
    if v["components"]:
        L += ["| # | kind | component | parameters (± 1 sd) | held-out gap after it, dB |", "|---|---|---|---|---|"]
        for i, c in enumerate(v["components"], 1):
            form = "" if c["form"] in ("template", "value") else f" ({c['form']})"
            L.append(f"| {i} | {'calibration error' if c['kind'] == 'calibration' else 'effect'} | "
                     f"{c['name']}{form} | {_md_params(c)} | {c['holdout_gap_db']:.3f} |")
        L.append("")
    if result.get("steps"):
        L += ["### Search steps", ""]
        for i, step in enumerate(result["steps"], 1):
            tried = "; ".join(f"{t['model']} {t['holdout_gap_db']:.3f} dB{' (passes)' if t['passed'] else ''}"
                              for t in step)
            L.append(f"{i}. {tried}")
        L.append("")
    L += ["## Candidates (best held-out gap first)", "",
          "| candidate | kind | fitted alone (± 1 sd) | fit gap dB | held-out gap dB |", "|---|---|---|---|---|"]
    for c in result["candidates"]:
        L.append(f"| {c['effect']} | {c['kind']} | {_md_params(c)} | {c['fit_gap_db']:.3f} | "
                 f"{c['holdout_gap_db']:.3f} |")
    L += ["", f"## Held-out {unit}", "",
          "| name | measured TFE | s_tx mm | nominal TFE | s_tx mm | augmented TFE | s_tx mm |",
          "|---|---|---|---|---|---|---|"]
    for h in result["holdout"]:
        m, n, a = h["measured"], h["nominal"], h["augmented"]
        L.append(f"| {h['run']} | {m['tfe']:.3f} | {m['s_tx_mm']:.1f} | {n['tfe']:.3f} | {n['s_tx_mm']:.1f} | "
                 f"{a['tfe']:.3f} | {a['s_tx_mm']:.1f} |")
    L += ["", f"(augmented: the nominal model + {result['augmented_effect']}, as fitted)", ""]
    L += ["## Figures", ""]
    for fname, caption in figures:
        L += [f"![{caption}]({fname})", "", f"*{caption}*", ""]
    L += ["## Method", "", f"- gap: {result['gap']['definition']}", f"- noise: {result['noise']['method']}",
          f"- fit: {result['fit']['search']}; budget {result['fit']['budget']['name']}",
          f"- timing: {result['timing']}", ""]
    return "\n".join(L)

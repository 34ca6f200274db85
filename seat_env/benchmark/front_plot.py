"""The front figure of ``seat-env benchmark controllers``: every family's front,
the envelope, the clairvoyant limit and the policy, TFE against stroke."""

from __future__ import annotations

import numpy as np

from .families import FAMILIES
from .intervals import front_at

STYLES = {"constant": ("tab:blue", "o"), "skyhook": ("tab:orange", "s"), "guard": ("tab:green", "^"),
          "guard+skyhook": ("tab:olive", "v"), "add": ("tab:purple", "D"), "sh-add": ("tab:pink", "P"),
          "groundhook": ("tab:brown", "X"), "hybrid": ("tab:gray", "*"), "lqg": ("tab:cyan", "h"),
          "mpc": ("tab:red", "p")}


def _step(ax, T, S, xs, **kw):
    f, ex = front_at(np.asarray(T, float)[:, None] * np.ones((1, xs.size)),
                     np.asarray(S, float)[:, None] * np.ones((1, xs.size)), xs)
    ax.plot(xs[~ex], f[~ex], drawstyle="steps-post", **kw)


def plot_front(result: dict, path: str) -> None:
    from ..atomic import atomic_write
    from ..plotting import pyplot

    plt = pyplot()
    pts = result["points"]
    loads = sorted({p["load_kg"] for p in pts})
    rmss = sorted({p["rms_ms2"] for p in pts})
    fig, axes = plt.subplots(len(loads), len(rmss), figsize=(4.6 * len(rmss), 3.7 * len(loads)), squeeze=False)
    for p in pts:
        ax = axes[loads.index(p["load_kg"])][rmss.index(p["rms_ms2"])]
        cs = p["controllers"]
        smin = min(c["s_tx_mm"] for c in cs)
        smax = max(c["s_tx_mm"] for c in cs)
        if p.get("limit"):
            smin = min(smin, min(p["limit"]["s_tx_mm"]))
        xs = np.linspace(smin * 0.98, smax * 1.02, 400)
        for fam in FAMILIES:
            f = [c for c in cs if c["family"] == fam]
            if not f:
                continue
            col, mk = STYLES[fam]
            ax.plot([c["s_tx_mm"] for c in f], [c["tfe"] for c in f], mk, color=col, ms=2.5, alpha=0.45, lw=0)
            _step(ax, [c["tfe"] for c in f], [c["s_tx_mm"] for c in f], xs, color=col, lw=0.9, label=fam)
        _step(ax, [c["tfe"] for c in cs], [c["s_tx_mm"] for c in cs], xs, color="k", lw=2.2, alpha=0.55,
              label="envelope (strongest causal)")
        if p.get("limit"):
            lim = p["limit"]
            ax.plot(lim["s_tx_mm"], lim["tfe"], "k.", ms=5)
            _step(ax, lim["tfe"], lim["s_tx_mm"], xs, color="k", lw=1.4, ls="--", label="clairvoyant limit")
        if "policy" in p:
            q = p["policy"]
            ax.plot(q["s_tx_mm"], q["tfe"], "r*", ms=13, mec="k", mew=0.5, label="policy", zorder=5)
        ax.set_title(f"{p['load_kg']:g} kg, {p['rms_ms2']:.2f} m/s²", fontsize=9)
        ax.set_xlabel("s_tx [mm]", fontsize=8)
        ax.set_ylabel("TFE", fontsize=8)
        ax.tick_params(labelsize=7)
        ax.grid(alpha=0.3)
        tf = [c["tfe"] for c in cs] + (list(p["limit"]["tfe"]) if p.get("limit") else [])
        ax.set_ylim(min(tf) - 0.01, min(max(tf), min(tf) + 0.25) + 0.01)
    axes[0][0].legend(fontsize=5.5, ncol=2)
    fig.tight_layout()
    atomic_write(path, lambda fh: fig.savefig(fh, format="png", dpi=110), binary=True)
    plt.close(fig)

"""The result of ``fit-damper``: its JSON (without the private traces) and a plot of
measured vs model vs baseline force."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

from ..atomic import atomic_write, write_json
from .data import DamperRecord


def write_result_json(path: str | os.PathLike, result: dict[str, Any]) -> None:
    """The result as JSON, its private keys (``_traces``) left out."""
    data = {k: v for k, v in result.items() if not k.startswith("_")}
    write_json(Path(path), data)


def plot_fit(path: str | os.PathLike, rec: DamperRecord, result: dict[str, Any], window_s: float = 0.5) -> None:
    """Measured vs model vs baseline force over a hold-out window, and force-velocity loops."""
    from ..plotting import pyplot

    plt = pyplot()
    tr = result["_traces"]
    chosen = result["model"]
    n_fit = result["n_fit"]
    m = max(int(window_s / rec.h), 10)
    k0 = n_fit + max((rec.n - n_fit - m) // 2, 0)
    sl = slice(k0, min(k0 + m, rec.n))
    t = np.arange(rec.n)[sl] * rec.h
    fig = plt.figure(figsize=(11, 8), dpi=100)
    gs = fig.add_gridspec(3, 2, height_ratios=[2.2, 0.8, 2.6])
    ax = fig.add_subplot(gs[0, :])
    ax.plot(t, rec.force[sl], "k", lw=1.2, label="measured")
    ax.plot(t, tr[chosen][sl], "r", lw=0.9,
            label=f"{chosen} (hold-out NRMSE {result['models'][chosen]['nrmse_holdout']:.3f})")
    for other in (m for m in ("paper", "spencer") if m in tr and m != chosen):
        ax.plot(t, tr[other][sl], color="tab:orange", lw=0.7,
                label=f"{other} ({result['models'][other]['nrmse_holdout']:.3f})")
    ax.plot(t, tr["baseline"][sl], "b--", lw=0.8,
            label=f"baseline ({result['baseline_nrmse_holdout']:.3f})")
    ax.set_ylabel("force [N]")
    ax.legend(fontsize=8, loc="upper right")
    ax.set_title(f"{Path(rec.source).name}: hold-out window")
    axu = fig.add_subplot(gs[1, :], sharex=ax)
    axu.plot(t, rec.u[sl], "g", lw=0.8)
    axu.set_ylabel("u [V]")
    axu.set_xlabel("t [s]")
    for j, (name, col) in enumerate(((chosen, "r"), ("baseline", "b"))):
        a = fig.add_subplot(gs[2, j])
        a.plot(rec.v[sl], rec.force[sl], "k", lw=0.6, label="measured")
        a.plot(rec.v[sl], tr[name][sl], col, lw=0.6, alpha=0.8, label=name)
        a.set_xlabel("v [m/s]")
        a.set_ylabel("force [N]")
        a.legend(fontsize=8)
    fig.tight_layout()
    atomic_write(Path(path), lambda fh: fig.savefig(fh, format="png"), binary=True)
    plt.close(fig)

"""Matplotlib figures (imported only when something is drawn)."""

from __future__ import annotations

import numpy as np


def pyplot():
    """matplotlib's pyplot on the Agg backend (no display needed)."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt


def render_signals(history: np.ndarray, dt: float, names, which, title: str = "") -> np.ndarray:
    """An RGB image (H x W x 3, uint8) of the chosen observation columns over time."""
    plt = pyplot()
    fig, axes = plt.subplots(len(which), 1, figsize=(6.4, 4.8), dpi=80, sharex=True)
    t = np.arange(history.shape[0]) * dt
    for ax, j in zip(np.atleast_1d(axes), which):
        ax.plot(t, history[:, j], lw=0.8)
        ax.set_ylabel(names[j], fontsize=8)
        ax.tick_params(labelsize=7)
    np.atleast_1d(axes)[-1].set_xlabel("t [s] (last steps)", fontsize=8)
    if title:
        fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    fig.canvas.draw()
    image = np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()
    plt.close(fig)
    return image

"""Intervals for the fitted plant parameters: a one-step bootstrap over the runs'
Welch segments and criteria blocks.

The fit (:mod:`.fit`) minimises the least-squares vector of per-bin dB errors
of the transmissibility and the runs' TFE and s_tx dB errors
(:func:`~seat_env.diagnosis.fit.residual_vector`). A bootstrap draw takes each
run's segments (and, for the criteria, its 10 s blocks) with multinomial
multiplicities, rebuilds that vector for the model at the optimum and at a
step along each parameter (the replays are done once: only the sums over
segments change), and takes one Gauss-Newton step; the draw's parameter is
the optimum moved by that step less the full data's own step (the optimizer's
budget may leave the optimum a little short of converged). The interval at
:data:`LEVEL` is the percentile interval of the draws, mapped to physical
units (the unit box's log scale where a range spans a decade or more), the
SD their spread. What the draws see is the measurement's noise and the finite
record; a model whose form is not the truth's can be wrong by more.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from ..params import PlantParams
from ..plant import kernel as K
from . import criteria, gap
from .candidates import Space

LEVEL = 0.90
N_BOOT = 300
BOOT_SEED = 20170380
#: Step along each parameter in the unit box (as the fit's own Jacobian).
STEP = 0.01


def _run_parts(rd: gap.RunData, rec: np.ndarray) -> tuple[np.ndarray, tuple]:
    """A model's per-segment cross-spectra with the base and its criteria blocks on one run."""
    Y = rd.seat_fft(rec[:, K.TRAJECTORY.a_seat])
    return np.conj(rd.Xb) * Y, criteria.model_blocks(rd.crit, rec[:, K.TRAJECTORY.a_seat], rec[:, K.TRAJECTORY.x_rel])


def _residual(rds: Sequence[gap.RunData], parts: list, w_seg: list, w_blk: list, cw: float) -> np.ndarray:
    """The fit's residual vector (as :func:`~seat_env.diagnosis.fit.residual_vector`) with
    segments and blocks weighted."""
    out = []
    scale = 1.0 / math.sqrt(len(rds))
    for rd, (cross, blocks), ws, wb in zip(rds, parts, w_seg, w_blk):
        pxx = ws @ (np.abs(rd.Xb) ** 2)
        t_mod = np.abs(ws @ cross) / np.maximum(pxx, 1e-300)
        t_meas = np.abs(ws @ (np.conj(rd.Xb) * rd.Ym)) / np.maximum(pxx, 1e-300)
        db = gap.DB * (np.log(np.maximum(t_mod, 1e-300)) - np.log(np.maximum(t_meas, 1e-300)))
        out.append(gap.residuals(rd, np.where(np.isfinite(db), db, 60.0)) * scale)
        if cw > 0.0:
            ce = criteria.weighted_err_db(rd.crit, blocks, wb)
            out.append(np.where(np.isfinite(ce), ce, 60.0) * (cw * scale / math.sqrt(2.0)))
    return np.concatenate(out)


def plant_intervals(problem, model: tuple, values: dict, nominal: PlantParams, level: float = LEVEL,
                    n_boot: int = N_BOOT) -> dict[str, dict]:
    """``{key: {"interval": [low, high], "sd": sd}}`` of a model fitted on ``problem`` (a
    :class:`~seat_env.diagnosis.fit.RunsProblem`) at ``values``."""
    rds, cw = list(problem.rds), float(problem.criteria_weight)
    space = Space.of(model)
    u_hat = space.unit(values)
    points = [u_hat]
    for j in range(space.n):
        u = u_hat.copy()
        u[j] += STEP if u[j] <= 1.0 - STEP else -STEP
        points.append(u)
    recs = gap.replay_records([space.params(nominal, u) for u in points for _ in rds], rds * len(points))
    parts = [[_run_parts(rd, recs[p * len(rds) + i]) for i, rd in enumerate(rds)] for p in range(len(points))]
    steps = np.array([points[j + 1][j] - u_hat[j] for j in range(space.n)])

    def one_step(w_seg, w_blk) -> np.ndarray:
        r0 = _residual(rds, parts[0], w_seg, w_blk, cw)
        J = np.column_stack([(_residual(rds, parts[j + 1], w_seg, w_blk, cw) - r0) / steps[j]
                             for j in range(space.n)])
        return -np.linalg.lstsq(J, r0, rcond=None)[0]

    full = one_step([np.ones(rd.Xb.shape[0]) for rd in rds], [np.ones(rd.crit.k) for rd in rds])
    rng = np.random.default_rng(BOOT_SEED)
    draws = []
    for _ in range(n_boot):
        w_seg = [rng.multinomial(rd.Xb.shape[0], np.full(rd.Xb.shape[0], 1.0 / rd.Xb.shape[0])).astype(float)
                 for rd in rds]
        w_blk = [rng.multinomial(rd.crit.k, np.full(rd.crit.k, 1.0 / rd.crit.k)).astype(float) for rd in rds]
        draws.append(space.phys(np.clip(u_hat + one_step(w_seg, w_blk) - full, 0.0, 1.0)))
    draws = np.array(draws)
    a = (1.0 - level) / 2.0
    return {k: {"interval": [float(np.quantile(draws[:, j], a)), float(np.quantile(draws[:, j], 1.0 - a))],
                "sd": float(np.std(draws[:, j], ddof=1))} for j, k in enumerate(space.keys)}

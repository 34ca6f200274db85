"""What the damper models share: the record's signals as the simulators read them,
scaled least squares, bounded nonlinear least squares and the NRMSE score."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from .data import DamperRecord

#: The score of every model (see :func:`nrmse`).
NRMSE_DEFINITION = ("RMS(F_model - F_measured) / std(F_measured) over the scored segment "
                    "(std about the segment's own mean)")


def nrmse(model: np.ndarray, measured: np.ndarray) -> float:
    """RMS(model - measured) / std(measured) (see :data:`NRMSE_DEFINITION`)."""
    sd = float(np.std(measured))
    return float(np.sqrt(np.mean((model - measured) ** 2)) / sd) if sd > 0 else math.inf


def lstsq(A: np.ndarray, b: np.ndarray, fast: bool = False) -> np.ndarray:
    """Least squares with the columns scaled to unit norm (the regressors differ by
    orders of magnitude). ``fast``: through the normal equations (inside the
    optimisers, where only the residual matters); otherwise by SVD."""
    s = np.sqrt(np.einsum("ij,ij->j", A, A))
    s[s == 0] = 1.0
    As = A / s
    if fast:
        c, *_ = np.linalg.lstsq(As.T @ As, As.T @ b, rcond=1e-13)
    else:
        c, *_ = np.linalg.lstsq(As, b, rcond=None)
    return c / s


@dataclass
class Signals:
    """The record's arrays the simulators read."""

    h: float
    x: np.ndarray
    v: np.ndarray
    u: np.ndarray
    force: np.ndarray
    vc: np.ndarray          # central difference of x
    a: np.ndarray           # dv/dt

    @classmethod
    def of(cls, rec: DamperRecord) -> "Signals":
        f = lambda s: np.ascontiguousarray(s, dtype=np.float64)  # noqa: E731
        return cls(rec.h, f(rec.x), f(rec.v), f(rec.u), f(rec.force),
                   f(np.gradient(rec.x, rec.h)), f(np.gradient(rec.v, rec.h)))

    def head(self, m: int) -> "Signals":
        return Signals(self.h, self.x[:m], self.v[:m], self.u[:m], self.force[:m], self.vc[:m], self.a[:m])

    @property
    def n(self) -> int:
        return int(self.x.size)


def least_squares(fun, p0, lo, hi, max_nfev, jac="2-point"):
    """scipy's bounded least squares from ``p0`` nudged inside the bounds."""
    from scipy.optimize import least_squares as scipy_least_squares

    p0 = np.clip(p0, lo + 1e-9 * (hi - lo), hi - 1e-9 * (hi - lo))
    kw = dict(diff_step=1e-4) if jac == "2-point" else {}
    return scipy_least_squares(fun, p0, jac=jac, bounds=(lo, hi), x_scale=1.0, max_nfev=max_nfev,
                         ftol=1e-6, xtol=1e-6, gtol=1e-10, **kw)

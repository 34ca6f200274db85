"""The paper's damper model, eqs. (2)-(5), identified by variable projection.

``k_mr`` is fixed at 1 A/V (it is degenerate with ``a1, b1, b2``), so ``i`` is the
lagged command in volts; ``z`` is normalised to saturate at 1 (``delta = beta +
gamma``). ``t_mr``, ``beta + gamma`` and the shape ``r`` are found by bounded least
squares from the best points of a grid; ``a1, a0, c, b2, b1, b0, f0`` enter
linearly and are solved exactly for each of them. The force is evaluated by the
plant's own ``kernel.damper_force``.
"""

from __future__ import annotations

import math

import numpy as np

from ..plant import kernel as K
from .kernels import paper_force, paper_states
from .signals import Signals, least_squares, lstsq


class PaperModel:
    """Eqs. (2)-(5): variable projection over (t_mr, beta + gamma, shape r)."""

    name = "paper"
    formula = ("F = (a1 i + a0) v + c x + (b2 i^2 + b1 i + b0) z + f0,  "
               "z' = delta v - beta v|z| - gamma z|v|,  t_mr i' + i = k_mr u")
    LIN = ("a1", "a0", "c", "b2", "b1", "b0", "f0")
    K_MR = 1.0
    # (log t_mr [s], log lam [1/m], r = (beta - gamma) / (beta + gamma))
    lo = np.array([math.log(1e-4), math.log(10.0), -20.0])
    hi = np.array([math.log(0.5), math.log(2e5), 1.0])

    def _P(self, p) -> np.ndarray:
        t_mr, lam, r = math.exp(p[0]), math.exp(p[1]), float(p[2])
        P = np.zeros(K.PARAM.size)
        P[K.PARAM.delta] = lam
        P[K.PARAM.beta] = 0.5 * lam * (1.0 + r)
        P[K.PARAM.gamma] = 0.5 * lam * (1.0 - r)
        P[K.PARAM.inv_t_mr] = 1.0 / t_mr
        P[K.PARAM.k_mr] = self.K_MR
        return P

    def _states(self, s: Signals, p):
        z, i = np.empty(s.n), np.empty(s.n)
        paper_states(s.x, s.v, s.u, self._P(p), s.h, z, i)
        return z, i

    def _design(self, s: Signals, p) -> np.ndarray:
        z, i = self._states(s, p)
        return np.column_stack([i * s.v, s.v, s.x, i * i * z, i * z, z, np.ones(s.n)])

    def fit(self, s: Signals, start=None, max_nfev=60):
        def res(p):
            A = self._design(s, p)
            out = A @ lstsq(A, s.force, fast=True) - s.force
            return out if np.all(np.isfinite(out)) else np.full(s.n, 1e3 * float(np.std(s.force)))

        if start is None:
            grid = [np.array([math.log(t), math.log(lam), r])
                    for t in (0.002, 0.005, 0.01, 0.03) for lam in (100.0, 300.0, 1e3, 3e3, 1e4, 3e4, 1e5)
                    for r in (-1.0, 0.0, 0.5)]
            costs = [float(np.sum(res(p) ** 2)) for p in grid]
            starts = [grid[k] for k in np.argsort(costs)[:2]]
        else:
            starts = [start]
        best = min((least_squares(res, p0, self.lo, self.hi, max_nfev) for p0 in starts), key=lambda r: r.cost)
        A = self._design(s, best.x)
        return {"p": best.x, "c": lstsq(A, s.force)}

    def plant_vector(self, fit) -> np.ndarray:
        P = self._P(fit["p"])
        a1, a0, c, b2, b1, b0, f0 = fit["c"]
        P[K.PARAM.a1], P[K.PARAM.a0], P[K.PARAM.c], P[K.PARAM.b2], P[K.PARAM.b1], P[K.PARAM.b0], P[K.PARAM.f0] = a1, a0, c, b2, b1, b0, f0
        return P

    def simulate(self, s: Signals, fit) -> np.ndarray:
        """The fitted model's force through ``kernel.damper_force`` (eqs. 2, 4)."""
        P = self.plant_vector(fit)
        z, i = self._states(s, fit["p"])
        out = np.empty(s.n)
        paper_force(s.x, s.v, z, i, P, out)
        return out

    def params(self, fit) -> dict[str, float]:
        """PlantParams keys (``delta = beta + gamma``: z saturates at 1)."""
        P = self.plant_vector(fit)
        return dict(c=P[K.PARAM.c], f0=P[K.PARAM.f0], delta=P[K.PARAM.delta], beta=P[K.PARAM.beta], gamma=P[K.PARAM.gamma],
                    a1=P[K.PARAM.a1], a0=P[K.PARAM.a0], b2=P[K.PARAM.b2], b1=P[K.PARAM.b1], b0=P[K.PARAM.b0],
                    t_mr=1.0 / P[K.PARAM.inv_t_mr], k_mr=P[K.PARAM.k_mr])

    units = dict(c="N/m", f0="N", delta="1/m", beta="1/m", gamma="1/m", a1="N s/(m A)", a0="N s/m",
                 b2="N/A^2", b1="N/A", b0="N", t_mr="s", k_mr="A/V (fixed; i is the lagged command)")

    def spencer_start(self, fit) -> dict[str, float]:
        """The Spencer parameters that reproduce this fit (stiff series dashpot)."""
        q = self.params(fit)
        lam = q["beta"] + q["gamma"]
        return dict(c0a=max(q["a0"], 1.0), c0b=max(q["a1"], 0.0), k0=0.0, c1a=50.0 * max(q["a0"], 1.0),
                    c1b=0.0, c1c=0.0, aa=max(q["b0"], 0.0), ab=max(q["b1"], 0.0), ac=max(q["b2"], 0.0),
                    lam=lam, r=(q["beta"] - q["gamma"]) / lam, n=1.0, eta_up=1.0 / q["t_mr"],
                    eta_down=1.0 / q["t_mr"], delay=0.0, skew=0.0)

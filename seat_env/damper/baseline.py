"""The baseline model: viscous + Coulomb friction with voltage terms,
``F = (c0 + c1 i) v + (f1 + f2 i) tanh(v / v0) + k x + f0`` with ``i`` the eq. (5)
lag of the command; linear in all but ``t_mr`` and ``v0``."""

from __future__ import annotations

import math

import numpy as np

from .kernels import lag_current
from .signals import Signals, least_squares, lstsq


class BaselineModel:
    """Viscous + Coulomb with voltage terms, eq. (5) lag for the current."""

    name = "baseline"
    formula = "F = (c0 + c1 i) v + (f1 + f2 i) tanh(v/v0) + k x + f0,  t_mr i' + i = u"
    LIN = ("c0", "c1", "f1", "f2", "k", "f0")

    def __init__(self, s: Signals):
        self.vs = float(np.std(s.v)) or 1.0
        self.lo = np.array([math.log(1e-4), math.log(1e-4 * self.vs)])
        self.hi = np.array([math.log(0.5), math.log(10.0 * self.vs)])

    def _design(self, s: Signals, p) -> np.ndarray:
        t_mr, v0 = math.exp(p[0]), math.exp(p[1])
        i = np.empty(s.n)
        lag_current(s.u, s.h, t_mr, t_mr, 1.0, i)
        th = np.tanh(s.v / v0)
        return np.column_stack([s.v, i * s.v, th, i * th, s.x, np.ones(s.n)])

    def fit(self, s: Signals, start=None, max_nfev=60):
        def res(p):
            A = self._design(s, p)
            return A @ lstsq(A, s.force, fast=True) - s.force

        if start is None:
            grid = [np.array([math.log(t), math.log(f * self.vs)])
                    for t in (0.002, 0.005, 0.01, 0.03) for f in (0.003, 0.01, 0.03, 0.1, 0.3)]
            start = min(grid, key=lambda p: float(np.sum(res(p) ** 2)))
        r = least_squares(res, start, self.lo, self.hi, max_nfev)
        A = self._design(s, r.x)
        return {"p": r.x, "c": lstsq(A, s.force)}

    def simulate(self, s: Signals, fit) -> np.ndarray:
        return self._design(s, fit["p"]) @ fit["c"]

    def params(self, fit) -> dict[str, float]:
        out = {k: float(v) for k, v in zip(self.LIN, fit["c"])}
        out.update(t_mr=math.exp(fit["p"][0]), v0=math.exp(fit["p"][1]))
        return out

    units = dict(c0="N s/m", c1="N s/(m V)", f1="N", f2="N/V", k="N/m", f0="N", t_mr="s", v0="m/s")

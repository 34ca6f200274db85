"""Spencer et al. (1997), generalised (:mod:`seat_env.damper.kernels` lists the
generalisations): bounded least squares in scaled parameters (logarithms of the
scale parameters) with the linear output terms projected out; the Jacobian's
columns are simulated in parallel threads."""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from .kernels import NOUT, SPENCER_LIN, SPENCER_NL, spencer_batch
from .signals import Signals, least_squares, lstsq

#: Residuals per second of record in the Spencer fit (every k-th sample; the simulation runs at the full rate).
RESIDUAL_HZ = 1000.0


class SpencerModel:
    """Spencer et al. (1997), generalised (see :mod:`seat_env.damper.kernels`)."""

    name = "spencer"
    formula = ("Spencer et al. 1997: F = c1 y' + k1 x + f0 + m a + e v|v|, y' = (alpha z + c0 v + "
               "k0 (x - y)) / (c0 + c1), Bouc-Wen z on x' - y', first-order field filter uf")

    def __init__(self, s: Signals):
        fs_ = float(np.std(s.force)) or 1.0
        vs = float(np.std(s.v)) or 1.0
        xs = float(np.std(s.x)) or 1.0
        us = float(np.max(np.abs(s.u))) or 1.0
        cv = fs_ / vs
        ms = 1.0 / s.h
        # name: (log?, scale, lo, hi)
        spec = dict(
            c0a=(True, 1, 1e-3 * cv, 1e3 * cv), c0b=(False, cv / us, 0.0, 1e3 * cv / us),
            k0=(False, fs_ / xs, 0.0, 1e3 * fs_ / xs),
            c1a=(True, 1, 1e-2 * cv, 1e3 * cv), c1b=(False, 10 * cv / us, 0.0, 1e4 * cv / us),
            c1c=(False, 10 * cv / us ** 2, 0.0, 1e4 * cv / us ** 2),
            aa=(False, fs_, 0.0, 100 * fs_), ab=(False, fs_ / us, 0.0, 100 * fs_ / us),
            ac=(False, fs_ / us ** 2, 0.0, 100 * fs_ / us ** 2),
            lam=(True, 1, 10.0, 2e5), r=(False, 1.0, -5.0, 0.99), n=(False, 1.0, 0.3, 3.0),
            eta_up=(True, 1, 1.0, 1e4), eta_down=(True, 1, 1.0, 1e4),
            delay=(False, 1.0, 0.0, 0.010 * ms), skew=(False, 1.0, -0.002 * ms, 0.002 * ms),
        )
        self.names = SPENCER_NL
        self.log = np.array([spec[k][0] for k in self.names])
        self.scale = np.array([spec[k][1] for k in self.names], dtype=float)
        self.qlo = np.array([spec[k][2] for k in self.names], dtype=float)
        self.qhi = np.array([spec[k][3] for k in self.names], dtype=float)
        self.lo, self.hi = self.to_p(self.qlo), self.to_p(self.qhi)
        self.stages: list[dict[str, Any]] = []
        #: residual stride: about RESIDUAL_HZ residuals per second of record
        self.stride = max(1, int(s.h ** -1 // RESIDUAL_HZ))

    def to_q(self, p):
        q = p * np.where(self.log, 1.0, self.scale)
        q[self.log] = np.exp(p[self.log])
        return q

    def to_p(self, q):
        q = np.asarray(q, dtype=float)
        p = q / np.where(self.log, 1.0, self.scale)
        p[self.log] = np.log(q[self.log])
        return p

    def q_of(self, d: dict[str, float]) -> np.ndarray:
        q = np.array([d[k] for k in self.names], dtype=float)
        return np.clip(q, self.qlo, self.qhi)

    @staticmethod
    def _run(s: Signals, Q: np.ndarray):
        out = np.empty((Q.shape[0], s.n, NOUT))
        ok = np.zeros(Q.shape[0], dtype=np.bool_)
        spencer_batch(s.x, s.v, s.vc, s.a, s.u, np.ascontiguousarray(Q), s.h, out, ok)
        return out, ok

    @staticmethod
    def _project(o: np.ndarray, force: np.ndarray, fast: bool = True):
        L = o[:, 1:]
        c = lstsq(L, force - o[:, 0], fast=fast)
        return o[:, 0] + L @ c - force, c

    def _solve(self, s: Signals, p0, max_nfev):
        # residuals at every stride-th sample (the simulation runs at the full rate)
        st = self.stride
        force = s.force[::st]
        bad = np.full(force.size, 1e3 * float(np.std(s.force)))
        cache: dict[bytes, np.ndarray] = {}

        def res(p):
            key = p.tobytes()
            if key not in cache:
                out, ok = self._run(s, self.to_q(p)[None, :])
                r = self._project(out[0, ::st], force)[0] if ok[0] else bad
                cache.clear()
                cache[key] = r if np.all(np.isfinite(r)) else bad
            return cache[key]

        def jac(p):
            # forward differences, all columns simulated in parallel threads
            r0 = res(p)
            steps = np.where(p + 1e-4 <= self.hi, 1e-4, -1e-4)
            P = np.repeat(p[None, :], p.size, axis=0) + np.diag(steps)
            out, ok = self._run(s, np.array([self.to_q(row) for row in P]))
            J = np.zeros((force.size, p.size))
            for j in range(p.size):
                if ok[j]:
                    rj = self._project(out[j, ::st], force)[0]
                    if np.all(np.isfinite(rj)):
                        J[:, j] = (rj - r0) / steps[j]
            return J

        t0 = time.perf_counter()
        r = least_squares(res, p0, self.lo, self.hi, max_nfev, jac=jac)
        self.stages.append(dict(samples=s.n, residual_stride=st, evaluations=int(r.nfev), jacobians=int(r.njev or 0),
                             nrmse=float(math.sqrt(2.0 * r.cost / force.size) / (np.std(s.force) or 1.0)),
                             seconds=round(time.perf_counter() - t0, 2)))
        return r

    def fit(self, s: Signals, starts, max_nfev=40, screen: tuple[int, int] | None = None):
        """Bounded least squares from each start (a parameter dict or vector ``q``).
        With several starts and ``screen = (samples, nfev)`` every start is first
        run on the record's first ``samples`` samples; the best continues on all."""
        ps = [self.to_p(self.q_of(st) if isinstance(st, dict) else np.clip(st, self.qlo, self.qhi))
              for st in starts]
        if len(ps) > 1 and screen is not None and screen[0] < s.n:
            sub = s.head(screen[0])
            trial = [self._solve(sub, p0, screen[1]) for p0 in ps]
            ps = [min(trial, key=lambda r: r.cost).x]
        best = min((self._solve(s, p0, max_nfev) for p0 in ps), key=lambda r: r.cost)
        q = self.to_q(best.x)
        out, ok = self._run(s, q[None, :])
        return {"q": q, "c": self._project(out[0], s.force, fast=False)[1]}

    def simulate(self, s: Signals, fit) -> np.ndarray:
        out, ok = self._run(s, fit["q"][None, :])
        o = out[0]
        return o[:, 0] + o[:, 1:] @ fit["c"] if ok[0] else np.full(s.n, np.nan)

    def params(self, fit, h: float) -> dict[str, float]:
        d = {k: float(v) for k, v in zip(self.names, fit["q"])}
        d.update({k: float(v) for k, v in zip(SPENCER_LIN, fit["c"])})
        d["delay_s"] = d["delay"] * h
        d["skew_s"] = d["skew"] * h
        return d

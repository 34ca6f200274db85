"""The clairvoyant limit: non-causal optimal control of the nominal model.

The whole excitation is known in advance. For a stroke bound ``b`` the voltage
sequence (one voltage per control step, held, within the driver's range
``[u_min, u_max]``: the interface every controller has) minimises

    J(u) = mean_{t >= 2 s} a_w(t)^2 / a_w,base^2  +  w sum_t max(0, |x(t)| - b)^2 / n   (x in mm)

i.e. TFE^2 with the stroke bound ``|x| <= b`` as a quadratic penalty. The method is
gradient descent on ``u(t)`` through a differentiable copy of the kernel
(:mod:`seat_env.benchmark.adjoint`): L-BFGS-B (``scipy.optimize.minimize``) with
the exact gradient of the copy (its discrete adjoint; the Wd filter's adjoint is
the filter run backwards in time). The bounds are fractions of the passive run's
largest excursion (``u_min`` throughout, on the same excitation), swept from
``FRACTIONS[-1]`` down, each solution starting the next (the first starts at
``u_min``). The optimiser may stop in a local optimum, so each point is an
achievable upper bound on the true limit.

The reported point of each bound is the optimised voltage re-simulated through the
project's own kernel (:func:`seat_env.simulate.replay_arrays`), open loop: the
limit is what the real kernel gives for that ``u``, not what the optimiser's copy
says. Results are cached in a JSON file keyed by plant, loads, intensities, seeds
and run length (:func:`limit_key`); the nominal plant's is shipped.
"""

from __future__ import annotations

import hashlib
import json
import os
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any, Sequence

import numpy as np
from scipy import optimize, signal

from .. import metrics
from ..params import PlantParams
from ..plant import kernel as K
from ..simulate import Setup, padded_wd_sos, replay_arrays
from . import adjoint

#: Stroke bounds as fractions of the passive run's largest |x| (one limit setting each).
FRACTIONS = (1.0, 0.91, 0.82, 0.73, 0.64, 0.55)
#: L-BFGS-B iterations per bound (the first bound's from u_min, the others warm-started).
MAXITER = 60
#: Weight of the stroke penalty (per mm^2, against TFE^2).
PENALTY_W = 10.0
#: Changes whenever the method changes: part of the cache key.
METHOD = "lbfgsb-adjoint-v2"
SHIPPED_DIR = Path(__file__).resolve().parent / "limits"


def _samples(u: np.ndarray, spc: int, n: int) -> np.ndarray:
    """Per-sample held commands of the per-step voltages ``u`` (length ``n``)."""
    out = np.repeat(u, spc)[:n]
    return np.concatenate([out, np.full(n - out.size, u[-1])]) if out.size < n else out


class _Problem:
    """The cost and its gradient for one excitation and bound."""

    def __init__(self, M, a_base, spc, fs, bound):
        self.M, self.a_base, self.spc, self.fs, self.bound = M, a_base, spc, fs, bound
        self.N = a_base.size
        self.Y = np.zeros((self.N, adjoint.NSTATE))
        self.Z = np.zeros((self.N, adjoint.NSTAGE))
        self.a_seat = np.zeros(self.N)
        self.sos = padded_wd_sos(fs)
        self.n0 = int(round(metrics.SKIP_S * fs))
        self.wr2 = metrics.weighted_rms(a_base, fs) ** 2
        self.n_u = (self.N - 1 + spc - 1) // spc

    def tfe2_and_grad(self, u, w):
        """``(J, dJ/du)`` scaled by the number of voltages (gradients of order one)."""
        adjoint.forward(u, self.a_base, self.spc, 1.0 / self.fs, self.M, self.Y, self.a_seat, self.Z)
        aw = signal.sosfilt(self.sos, self.a_seat)
        n = self.N - self.n0
        x = self.Y[:, 0]
        over = np.maximum(x - self.bound, 0.0) + np.minimum(x + self.bound, 0.0)
        J = np.sum(aw[self.n0:] ** 2) / (n * self.wr2) + w * np.sum((over * 1e3) ** 2) / n
        g_aw = np.zeros(self.N)
        g_aw[self.n0:] = 2.0 * aw[self.n0:] / (n * self.wr2)
        g_seat = np.ascontiguousarray(signal.sosfilt(self.sos, g_aw[::-1])[::-1])
        g_x = 2.0 * w * over * 1e6 / n
        grad = np.zeros(u.size)
        adjoint.backward(u, self.a_base, self.spc, 1.0 / self.fs, self.M, self.Y, self.Z, g_seat, g_x, grad)
        return J * self.n_u, grad * self.n_u


def limit_for_excitation(params: PlantParams, load_kg: float, a_base: np.ndarray, setup: Setup,
                         fractions: Sequence[float] = FRACTIONS, maxiter: int = MAXITER) -> list[dict[str, float]]:
    """One row per bound fraction: the bound (mm), the re-simulated TFE and s_tx, the
    optimiser's own TFE (its copy of the plant) and the iterations used."""
    M = adjoint.model_params(params, load_kg)
    fs, spc = setup.fs, setup.samples_per_control
    a_base = np.ascontiguousarray(a_base, dtype=float)
    n_u = (a_base.size - 1 + spc - 1) // spc
    u = np.full(n_u, params.u_min)
    passive = replay_arrays(params, load_kg, a_base, _samples(u, spc, a_base.size), fs, setup.internal_hz)
    x_max = float(np.max(np.abs(passive[:, K.TRAJECTORY.x_rel])))
    rows = []
    for f in sorted(fractions, reverse=True):
        prob = _Problem(M, a_base, spc, fs, f * x_max)
        res = optimize.minimize(prob.tfe2_and_grad, u, args=(PENALTY_W,), jac=True, method="L-BFGS-B",
                                bounds=[(params.u_min, params.u_max)] * n_u,
                                options={"maxiter": int(maxiter), "maxcor": 20, "ftol": 1e-12, "gtol": 1e-9})
        u = np.clip(res.x, params.u_min, params.u_max)
        rec = replay_arrays(params, load_kg, a_base, _samples(u, spc, a_base.size), fs, setup.internal_hz)
        crit = metrics.criteria(a_base, rec[:, K.TRAJECTORY.a_seat], rec[:, K.TRAJECTORY.x_rel], fs)
        model_tfe = float(np.sqrt(np.mean(signal.sosfilt(prob.sos, prob.a_seat)[prob.n0:] ** 2) / prob.wr2))
        rows.append({"fraction": float(f), "bound_mm": f * x_max * 1e3, "tfe": crit.tfe, "s_tx_mm": crit.s_tx_mm,
                     "model_tfe": model_tfe, "iterations": int(res.nit), "mean_u": float(np.mean(u))})
    return sorted(rows, key=lambda r: r["fraction"])


def limit_point(params: PlantParams, load_kg: float, excitations: np.ndarray, setup: Setup,
                fractions: Sequence[float] = FRACTIONS, maxiter: int = MAXITER, workers: int = 2) -> dict[str, Any]:
    """The limit at one load x intensity on every excitation (row): per fraction, the
    per-seed TFE and s_tx (seeds in threads: the copy's loops release the GIL)."""
    with ThreadPoolExecutor(max_workers=max(1, workers)) as pool:
        per_seed = list(pool.map(lambda a: limit_for_excitation(params, load_kg, a, setup, fractions, maxiter),
                                 list(excitations)))
    out = {"settings": [r["fraction"] for r in per_seed[0]], "bound_mm": [], "tfe": [], "s_tx_mm": [],
           "model_tfe": [], "iterations": []}
    for k in range(len(out["settings"])):
        for key in ("bound_mm", "tfe", "s_tx_mm", "model_tfe", "iterations"):
            out[key].append([rows[k][key] for rows in per_seed])
    return out


def limit_key(params: PlantParams, loads, rms_values, seeds, duration_s: float, setup: Setup,
              fractions: Sequence[float] = FRACTIONS, maxiter: int = MAXITER) -> str:
    """The cache key: everything the limit depends on."""
    desc = {"plant": params.to_dict(), "loads": [float(m) for m in loads], "rms": [float(r) for r in rms_values],
            "seeds": [int(s) for s in seeds], "duration_s": float(duration_s), "fs": setup.fs,
            "control_hz": setup.control_hz, "internal_hz": setup.internal_hz, "fractions": list(fractions),
            "maxiter": int(maxiter), "penalty_w": PENALTY_W, "method": METHOD}
    blob = json.dumps(desc, sort_keys=True, default=repr).encode()
    return hashlib.sha256(blob).hexdigest()[:16]


def cache_dirs() -> list[Path]:
    """Where cached limits are looked for: ``$SEAT_ENV_CACHE/limits`` (or
    ``~/.cache/seat-env/limits``), then the ones shipped with the package."""
    base = Path(os.environ.get("SEAT_ENV_CACHE", Path.home() / ".cache" / "seat-env"))
    return [base / "limits", SHIPPED_DIR]


def load_limit(key: str) -> dict[str, Any] | None:
    for d in cache_dirs():
        path = d / f"{key}.json"
        if path.is_file():
            return json.loads(path.read_text())
    return None


def compute_limit(params: PlantParams, plant_name: str, loads, rms_values, seeds, duration_s: float,
                  excitations: dict[float, np.ndarray], setup: Setup, out_dir: Path | None = None,
                  progress=None, fractions: Sequence[float] = FRACTIONS, maxiter: int = MAXITER) -> dict[str, Any]:
    """The limit at every load x intensity, written to the cache (``out_dir`` or the
    first of :func:`cache_dirs`); returns the record."""
    from ..atomic import write_json

    key = limit_key(params, loads, rms_values, seeds, duration_s, setup, fractions, maxiter)
    t0, c0 = time.time(), time.process_time()
    points = []
    for load in loads:
        for r in rms_values:
            pt = limit_point(params, load, excitations[float(r)], setup, fractions, maxiter)
            points.append({"load_kg": float(load), "rms_ms2": float(r), **pt})
            if progress:
                progress(f"limit {load:g} kg, {r:.2f} m/s^2: TFE "
                         + " ".join(f"{np.mean(t):.3f}@{np.mean(s):.1f}" for t, s in zip(pt["tfe"], pt["s_tx_mm"])))
    record = {"key": key, "plant": plant_name, "seeds": [int(s) for s in seeds], "duration_s": float(duration_s),
              "control_hz": setup.control_hz, "method": METHOD, "fractions": list(fractions), "maxiter": int(maxiter),
              "penalty_w": PENALTY_W, "wall_s": round(time.time() - t0, 1),
              "cpu_s": round(time.process_time() - c0, 1), "points": points}
    folder = Path(out_dir) if out_dir else cache_dirs()[0]
    folder.mkdir(parents=True, exist_ok=True)
    write_json(folder / f"{key}.json", record)
    return record

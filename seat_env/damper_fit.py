"""``seat-env fit-damper``: identify the paper's MR-damper model from measured force.

Input: a CSV file (optionally gzip-compressed; comma separated, one header row
of column names, quotes around names allowed, extra columns ignored) holding
the damper displacement, its velocity, the command voltage and the force.
Columns are named on the command line with an optional unit: ``x`` in ``m``,
``cm`` or ``mm``; ``v`` in ``m/s``, ``cm/s`` or ``mm/s``; ``u`` in ``V`` or
``mV``; the force in ``N`` or ``kN`` (SI when no unit is given). The sample
period comes from a time column (``t`` unless ``--t`` names another; its
stamps may be rounded, they must increase and lie within half a step of a
uniform grid) or, in a file without one, from ``--fs``.

Protocol (no choice is made on the hold-out):

* the record is split in time: the first ``1 - holdout`` is the *fit part*,
  the last ``holdout`` the *hold-out*;
* every model is identified on the first 80 % of the fit part and scored on
  its last 20 % (the *inner validation*), then refined on the whole fit part;
* each model is then run open loop over the whole record from rest (so its
  states are warm when the hold-out starts) and scored on both parts;
* ``--model best`` (the default) fits ``paper`` and ``spencer`` and selects
  the one with the lower inner-validation NRMSE; the hold-out figures of both
  are reported, and which one wins there, but the hold-out never selects.

NRMSE = RMS(F_model - F_measured) / std(F_measured) over the scored segment
(``std`` about the segment's own mean): 0 is a perfect fit, 1 is no better
than the segment's mean force.

Models (simulators in :mod:`seat_env.damper_models`):

``paper``
    eqs. (2)-(5) exactly (``kernel.damper_force``). ``k_mr`` is fixed at 1 A/V
    (it is degenerate with ``a1, b1, b2``), so ``i`` is the lagged command in
    volts; ``z`` is normalised to saturate at 1 (``delta = beta + gamma``, the
    scaling Table 1 also has), which removes the ``alpha``/``z`` scale
    degeneracy. ``t_mr, beta, gamma`` are found by bounded least squares from
    the best points of a grid; for each of them ``a1, a0, c, b2, b1, b0, f0``
    enter linearly and are solved exactly (variable projection).
``spencer``
    Spencer et al. (1997) with the generalisations listed in
    :mod:`seat_env.damper_models` (asymmetric field filter, quadratic voltage
    terms, free Bouc-Wen exponent and shape, inertia and quadratic-viscous
    output terms, command delay and sensor skew). Bounded least squares in
    scaled parameters (logarithms of the scale parameters) from two starts:
    Spencer's published parameters and the equivalent of the fitted paper
    model; the linear output terms are projected out.
``baseline``
    ``F = (c0 + c1 i) v + (f1 + f2 i) tanh(v / v0) + k x + f0`` with ``i`` the
    eq. (5) lag of the command: a viscous + Coulomb model with voltage terms,
    linear in all but ``t_mr`` and ``v0``, fitted the same way.
"""

from __future__ import annotations

import argparse
import gzip
import io
import json
import math
import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np

from .atomic import atomic_write, check_target
from .errors import InputError, SeatEnvError

MODELS = ("paper", "spencer", "best")
#: Accepted units per role: name -> factor to SI.
UNITS = {
    "x": {"m": 1.0, "cm": 1e-2, "mm": 1e-3},
    "v": {"m/s": 1.0, "cm/s": 1e-2, "mm/s": 1e-3},
    "u": {"V": 1.0, "mV": 1e-3},
    "force": {"N": 1.0, "kN": 1e3},
}
SI_UNIT = {"x": "m", "v": "m/s", "u": "V", "force": "N"}
OPTION = {"x": "--x", "v": "--v", "u": "--u", "force": "--force"}
#: Fewest samples of the fit part and of the hold-out.
MIN_FIT, MIN_HOLDOUT = 1000, 200
HOLDOUT_RANGE = (0.05, 0.8)
#: Share of the fit part held back for the inner (model-selection) validation.
INNER_FRACTION = 0.2
#: Seconds of record on which each start of the Spencer fit is screened.
SCREEN_S = 4.0
#: Residuals per second of record in the Spencer fit (every k-th sample; the simulation runs at the full rate).
RESIDUAL_HZ = 1000.0
NRMSE_DEFINITION = ("RMS(F_model - F_measured) / std(F_measured) over the scored segment "
                    "(std about the segment's own mean)")


# ============================================================================ reading


@dataclass
class DamperRecord:
    """One measured damper test, SI units, uniformly sampled at period ``h``."""

    source: str
    h: float
    x: np.ndarray
    v: np.ndarray
    u: np.ndarray
    force: np.ndarray
    columns: dict[str, str] = field(default_factory=dict)

    @property
    def n(self) -> int:
        return int(self.x.size)

    @property
    def fs(self) -> float:
        return 1.0 / self.h


def _fail(msg: str):
    raise InputError(msg)


def parse_column_spec(spec: str, role: str, header: list[str]) -> tuple[str, str, float]:
    """``COL[:unit]`` -> (column, unit, factor to SI). A spec that is itself a
    column name of the file is taken whole (names may hold colons)."""
    opt = OPTION[role]
    if not isinstance(spec, str) or not spec.strip():
        _fail(f"{opt}: expected COL[:unit], got {spec!r}")
    spec = spec.strip()
    units = UNITS[role]
    if spec in header or ":" not in spec:
        return spec, SI_UNIT[role], 1.0
    col, unit = spec.rsplit(":", 1)
    col, unit = col.strip(), unit.strip()
    if unit not in units:
        _fail(f"{opt} {spec!r}: unknown unit {unit!r} (use {', '.join(units)})")
    if not col:
        _fail(f"{opt} {spec!r}: no column name before the unit")
    return col, unit, units[unit]


#: Peak bytes of ``fit-damper`` per byte of (decompressed) CSV text: the parsed
#: columns, the simulated states and the fits' Jacobians (measured 25 with --quick
#: on a 20,000-sample record; the full fit keeps more candidates).
FIT_BYTES_PER_CSV_BYTE = 40


def _read_text(path: Path) -> str:
    """The file's text; refused, before it is read whole, if parsing and fitting it
    would pass the memory budget (a compressed file is counted decompressed)."""
    from .memory import budget_bytes, check_memory, format_size

    if not path.exists():
        _fail(f"{path}: no such file")
    if path.is_dir():
        _fail(f"{path}: is a folder, not a CSV file")
    hint = "fit a shorter record (cut the CSV) or raise SEAT_ENV_MEMORY_BUDGET"
    try:
        with open(path, "rb") as fh:
            gz = fh.read(2) == b"\x1f\x8b"
        if not gz:
            check_memory(path.stat().st_size * FIT_BYTES_PER_CSV_BYTE,
                         f"fit-damper: {path} ({format_size(path.stat().st_size)})", hint)
            raw = path.read_bytes()
        else:
            limit = int(budget_bytes()[0] / FIT_BYTES_PER_CSV_BYTE)
            with gzip.open(path, "rb") as fh:
                raw = fh.read(limit + 1)
            if len(raw) > limit:
                check_memory((limit + 1) * FIT_BYTES_PER_CSV_BYTE,
                             f"fit-damper: {path} (more than {format_size(limit)} decompressed)", hint)
        return raw.decode("utf-8-sig")
    except (OSError, EOFError, gzip.BadGzipFile) as exc:
        _fail(f"{path}: cannot be read ({exc})")
    except UnicodeDecodeError:
        _fail(f"{path}: not a text (CSV) file")
    raise AssertionError  # pragma: no cover


def _clean(name: str) -> str:
    name = name.strip()
    if len(name) >= 2 and name[0] == name[-1] and name[0] in "\"'":
        name = name[1:-1].strip()
    return name


def read_damper_csv(path: str | os.PathLike, x_col: str, v_col: str, u_col: str, force_col: str,
                    t_col: str | None = None, fs: float | None = None) -> DamperRecord:
    """Read and check a damper test (see the module docstring for the format).

    Every refusal is an :class:`InputError` with one line naming the file, the
    line or column and the problem."""
    p = Path(path)
    text = _read_text(p)
    lines = text.splitlines()
    head_at = next((k for k, ln in enumerate(lines) if ln.strip()), None)
    if head_at is None:
        _fail(f"{p}: empty file, expected a header row of column names")
    header = [_clean(c) for c in lines[head_at].split(",")]
    specs = {"x": x_col, "v": v_col, "u": u_col, "force": force_col}
    cols: dict[str, tuple[str, str, float]] = {r: parse_column_spec(s, r, header) for r, s in specs.items()}
    named = [c for c, _, _ in cols.values()]
    if fs is not None and not (isinstance(fs, (int, float)) and math.isfinite(fs) and fs > 0):
        _fail(f"--fs: expected a positive sample rate in Hz, got {fs!r}")
    t_name = "t" if t_col is None else t_col
    use_t = t_name in header
    if t_col is not None and not use_t:
        _fail(f"{p}: line {head_at + 1}: no time column {t_col!r} (--t); columns: {_list(header)}")
    if not use_t and fs is None:
        _fail(f"{p}: no time column 't'; name it with --t COL or give the sample rate with --fs HZ")
    for role, (c, _, _) in cols.items():
        if c not in header:
            _fail(f"{p}: line {head_at + 1}: no column {c!r} ({OPTION[role]}); columns: {_list(header)}")
    wanted = named + ([t_name] if use_t else [])
    for c in set(wanted):
        if header.count(c) > 1:
            _fail(f"{p}: line {head_at + 1}: column {c!r} appears more than once")
    idx = [header.index(c) for c in wanted]
    body = "\n".join(lines[head_at + 1:])
    if not body.strip():
        _fail(f"{p}: no data rows below the header")
    try:
        data = np.loadtxt(io.StringIO(body), delimiter=",", usecols=idx, ndmin=2, quotechar='"')
    except ValueError:
        _locate_bad_cell(p, lines, head_at, header, wanted)
        raise  # pragma: no cover - _locate_bad_cell raises
    bad = ~np.isfinite(data)
    if bad.any():
        r, j = np.argwhere(bad)[0]
        line_no = _data_lines(lines, head_at)[r]
        cell = lines[line_no - 1].split(",")[idx[j]].strip()
        _fail(f"{p}: line {line_no}: column {wanted[j]!r}: value {cell!r} is not a finite number")
    n = data.shape[0]
    if use_t:
        h = _check_time(p, data[:, -1], lines, head_at, t_name, fs)
    else:
        h = 1.0 / float(fs)
    sig = {role: data[:, k] * cols[role][2] for k, role in enumerate(("x", "v", "u", "force"))}
    rec = DamperRecord(source=str(p), h=h, x=sig["x"], v=sig["v"], u=sig["u"], force=sig["force"],
                       columns={r: f"{c}:{u}" for r, (c, u, _) in cols.items()} | ({"t": t_name} if use_t else {}))
    if n < 3:
        _fail(f"{p}: only {n} data rows")
    for role in ("x", "v", "force"):
        if float(np.ptp(sig[role])) == 0.0:
            _fail(f"{p}: column {cols[role][0]!r} ({OPTION[role]}) is constant; nothing to identify")
    _check_units(p, rec, specs)
    return rec


def _list(header: list[str]) -> str:
    names = [h for h in header if h]
    return ", ".join(names[:12]) + (", ..." if len(names) > 12 else "")


def _data_lines(lines: list[str], head_at: int) -> list[int]:
    return [k + 1 for k in range(head_at + 1, len(lines)) if lines[k].strip()]


def _locate_bad_cell(p: Path, lines: list[str], head_at: int, header: list[str], wanted: list[str]) -> None:
    idx = [header.index(c) for c in wanted]
    for k in range(head_at + 1, len(lines)):
        ln = lines[k]
        if not ln.strip():
            continue
        cells = ln.split(",")
        for c, j in zip(wanted, idx):
            if j >= len(cells):
                _fail(f"{p}: line {k + 1}: {len(cells)} values, no value for column {c!r}")
            cell = cells[j].strip().strip('"')
            if not cell:
                _fail(f"{p}: line {k + 1}: column {c!r} is empty")
            try:
                float(cell)
            except ValueError:
                _fail(f"{p}: line {k + 1}: column {c!r}: value {cell!r} is not a number")
    _fail(f"{p}: could not be read as numbers")


def _check_time(p: Path, t: np.ndarray, lines: list[str], head_at: int, name: str, fs: float | None) -> float:
    n = t.size
    if n < 3:
        _fail(f"{p}: only {n} data rows")
    dt = np.diff(t)
    if np.any(dt <= 0):
        k = int(np.argmax(dt <= 0))
        line_no = _data_lines(lines, head_at)[k + 1]
        _fail(f"{p}: line {line_no}: column {name!r}: time does not increase ({t[k]!r} then {t[k + 1]!r})")
    step = float((t[-1] - t[0]) / (n - 1))
    dev = np.abs(t - (t[0] + step * np.arange(n)))
    if float(np.max(dev)) > 0.5 * step:
        k = int(np.argmax(dev))
        line_no = _data_lines(lines, head_at)[k]
        _fail(f"{p}: line {line_no}: column {name!r}: non-uniform sampling (t = {t[k]!r} is "
              f"{dev[k] / step:.2g} steps off the uniform grid of {step:.6g} s)")
    if fs is not None and abs(1.0 / step - fs) > 0.01 * fs:
        _fail(f"{p}: column {name!r} gives {1.0 / step:.6g} Hz but --fs says {fs:g} Hz")
    return step


def _check_units(p: Path, rec: DamperRecord, specs: dict[str, str]) -> None:
    """The velocity must match the displacement's rate of change (catches a missing
    unit). Both are smoothed over 5 ms first, so sensor noise does not count."""
    k = max(1, int(round(0.005 / rec.h)))
    box = np.ones(k) / k
    dxdt = np.convolve(np.gradient(rec.x, rec.h), box, mode="valid")
    v = np.convolve(rec.v, box, mode="valid")
    ratio = float(np.sqrt(np.mean(v ** 2)) / max(float(np.sqrt(np.mean(dxdt ** 2))), 1e-300))
    if not 1.0 / 3.0 <= ratio <= 3.0:
        _fail(f"{p}: --v {specs['v']!r} has {ratio:.3g} x the RMS of dx/dt from --x {specs['x']!r}; "
              "check the units (e.g. D:cm, V:cm/s)")


# ============================================================================ fitting


def nrmse(model: np.ndarray, measured: np.ndarray) -> float:
    """RMS(model - measured) / std(measured) (see :data:`NRMSE_DEFINITION`)."""
    sd = float(np.std(measured))
    return float(np.sqrt(np.mean((model - measured) ** 2)) / sd) if sd > 0 else math.inf


def _lstsq(A: np.ndarray, b: np.ndarray, fast: bool = False) -> np.ndarray:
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
class _Signals:
    """The record's arrays the simulators read."""

    h: float
    x: np.ndarray
    v: np.ndarray
    u: np.ndarray
    force: np.ndarray
    vc: np.ndarray          # central difference of x
    a: np.ndarray           # dv/dt

    @classmethod
    def of(cls, rec: DamperRecord) -> "_Signals":
        f = lambda s: np.ascontiguousarray(s, dtype=np.float64)  # noqa: E731
        return cls(rec.h, f(rec.x), f(rec.v), f(rec.u), f(rec.force),
                   f(np.gradient(rec.x, rec.h)), f(np.gradient(rec.v, rec.h)))

    def head(self, m: int) -> "_Signals":
        return _Signals(self.h, self.x[:m], self.v[:m], self.u[:m], self.force[:m], self.vc[:m], self.a[:m])

    @property
    def n(self) -> int:
        return int(self.x.size)


def _least_squares(fun, p0, lo, hi, max_nfev, jac="2-point"):
    from scipy.optimize import least_squares

    p0 = np.clip(p0, lo + 1e-9 * (hi - lo), hi - 1e-9 * (hi - lo))
    kw = dict(diff_step=1e-4) if jac == "2-point" else {}
    return least_squares(fun, p0, jac=jac, bounds=(lo, hi), x_scale=1.0, max_nfev=max_nfev,
                         ftol=1e-6, xtol=1e-6, gtol=1e-10, **kw)


# ---------------------------------------------------------------------------- baseline


class BaselineModel:
    """Viscous + Coulomb with voltage terms, eq. (5) lag for the current."""

    name = "baseline"
    formula = "F = (c0 + c1 i) v + (f1 + f2 i) tanh(v/v0) + k x + f0,  t_mr i' + i = u"
    LIN = ("c0", "c1", "f1", "f2", "k", "f0")

    def __init__(self, s: _Signals):
        self.vs = float(np.std(s.v)) or 1.0
        self.lo = np.array([math.log(1e-4), math.log(1e-4 * self.vs)])
        self.hi = np.array([math.log(0.5), math.log(10.0 * self.vs)])

    def _design(self, s: _Signals, p) -> np.ndarray:
        from .damper_models import lag_current

        t_mr, v0 = math.exp(p[0]), math.exp(p[1])
        i = np.empty(s.n)
        lag_current(s.u, s.h, t_mr, t_mr, 1.0, i)
        th = np.tanh(s.v / v0)
        return np.column_stack([s.v, i * s.v, th, i * th, s.x, np.ones(s.n)])

    def fit(self, s: _Signals, start=None, max_nfev=60):
        def res(p):
            A = self._design(s, p)
            return A @ _lstsq(A, s.force, fast=True) - s.force

        if start is None:
            grid = [np.array([math.log(t), math.log(f * self.vs)])
                    for t in (0.002, 0.005, 0.01, 0.03) for f in (0.003, 0.01, 0.03, 0.1, 0.3)]
            start = min(grid, key=lambda p: float(np.sum(res(p) ** 2)))
        r = _least_squares(res, start, self.lo, self.hi, max_nfev)
        A = self._design(s, r.x)
        return {"p": r.x, "c": _lstsq(A, s.force)}

    def simulate(self, s: _Signals, fit) -> np.ndarray:
        return self._design(s, fit["p"]) @ fit["c"]

    def params(self, fit) -> dict[str, float]:
        out = {k: float(v) for k, v in zip(self.LIN, fit["c"])}
        out.update(t_mr=math.exp(fit["p"][0]), v0=math.exp(fit["p"][1]))
        return out

    units = dict(c0="N s/m", c1="N s/(m V)", f1="N", f2="N/V", k="N/m", f0="N", t_mr="s", v0="m/s")


# ---------------------------------------------------------------------------- paper, eqs. (2)-(5)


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
        from .plant import kernel as K

        t_mr, lam, r = math.exp(p[0]), math.exp(p[1]), float(p[2])
        P = np.zeros(K.PARAM.size)
        P[K.PARAM.delta] = lam
        P[K.PARAM.beta] = 0.5 * lam * (1.0 + r)
        P[K.PARAM.gamma] = 0.5 * lam * (1.0 - r)
        P[K.PARAM.inv_t_mr] = 1.0 / t_mr
        P[K.PARAM.k_mr] = self.K_MR
        return P

    def _states(self, s: _Signals, p):
        from .damper_models import paper_states

        z, i = np.empty(s.n), np.empty(s.n)
        paper_states(s.x, s.v, s.u, self._P(p), s.h, z, i)
        return z, i

    def _design(self, s: _Signals, p) -> np.ndarray:
        z, i = self._states(s, p)
        return np.column_stack([i * s.v, s.v, s.x, i * i * z, i * z, z, np.ones(s.n)])

    def fit(self, s: _Signals, start=None, max_nfev=60):
        def res(p):
            A = self._design(s, p)
            out = A @ _lstsq(A, s.force, fast=True) - s.force
            return out if np.all(np.isfinite(out)) else np.full(s.n, 1e3 * float(np.std(s.force)))

        if start is None:
            grid = [np.array([math.log(t), math.log(lam), r])
                    for t in (0.002, 0.005, 0.01, 0.03) for lam in (100.0, 300.0, 1e3, 3e3, 1e4, 3e4, 1e5)
                    for r in (-1.0, 0.0, 0.5)]
            costs = [float(np.sum(res(p) ** 2)) for p in grid]
            starts = [grid[k] for k in np.argsort(costs)[:2]]
        else:
            starts = [start]
        best = min((_least_squares(res, p0, self.lo, self.hi, max_nfev) for p0 in starts), key=lambda r: r.cost)
        A = self._design(s, best.x)
        return {"p": best.x, "c": _lstsq(A, s.force)}

    def plant_vector(self, fit) -> np.ndarray:
        from .plant import kernel as K

        P = self._P(fit["p"])
        a1, a0, c, b2, b1, b0, f0 = fit["c"]
        P[K.PARAM.a1], P[K.PARAM.a0], P[K.PARAM.c], P[K.PARAM.b2] = a1, a0, c, b2
        P[K.PARAM.b1], P[K.PARAM.b0], P[K.PARAM.f0] = b1, b0, f0
        return P

    def simulate(self, s: _Signals, fit) -> np.ndarray:
        """The fitted model's force through ``kernel.damper_force`` (eqs. 2, 4)."""
        from .damper_models import paper_force

        P = self.plant_vector(fit)
        z, i = self._states(s, fit["p"])
        out = np.empty(s.n)
        paper_force(s.x, s.v, z, i, P, out)
        return out

    def params(self, fit) -> dict[str, float]:
        """PlantParams keys (``delta = beta + gamma``: z saturates at 1)."""
        from .plant import kernel as K

        P = self.plant_vector(fit)
        return dict(c=P[K.PARAM.c], f0=P[K.PARAM.f0], delta=P[K.PARAM.delta], beta=P[K.PARAM.beta],
                    gamma=P[K.PARAM.gamma],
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


# ---------------------------------------------------------------------------- Spencer et al. 1997


class SpencerModel:
    """Spencer et al. (1997), generalised (see :mod:`seat_env.damper_models`)."""

    name = "spencer"
    formula = ("Spencer et al. 1997: F = c1 y' + k1 x + f0 + m a + e v|v|, y' = (alpha z + c0 v + "
               "k0 (x - y)) / (c0 + c1), Bouc-Wen z on x' - y', first-order field filter uf")

    def __init__(self, s: _Signals):
        from .damper_models import SPENCER_NL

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
    def _run(s: _Signals, Q: np.ndarray):
        from .damper_models import NOUT, spencer_batch

        out = np.empty((Q.shape[0], s.n, NOUT))
        ok = np.zeros(Q.shape[0], dtype=np.bool_)
        spencer_batch(s.x, s.v, s.vc, s.a, s.u, np.ascontiguousarray(Q), s.h, out, ok)
        return out, ok

    @staticmethod
    def _project(o: np.ndarray, force: np.ndarray, fast: bool = True):
        L = o[:, 1:]
        c = _lstsq(L, force - o[:, 0], fast=fast)
        return o[:, 0] + L @ c - force, c

    def _solve(self, s: _Signals, p0, max_nfev):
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
        r = _least_squares(res, p0, self.lo, self.hi, max_nfev, jac=jac)
        self.stages.append(dict(samples=s.n, residual_stride=st, evaluations=int(r.nfev), jacobians=int(r.njev or 0),
                             nrmse=float(math.sqrt(2.0 * r.cost / force.size) / (np.std(s.force) or 1.0)),
                             seconds=round(time.perf_counter() - t0, 2)))
        return r

    def fit(self, s: _Signals, starts, max_nfev=40, screen: tuple[int, int] | None = None):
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

    def simulate(self, s: _Signals, fit) -> np.ndarray:
        out, ok = self._run(s, fit["q"][None, :])
        o = out[0]
        return o[:, 0] + o[:, 1:] @ fit["c"] if ok[0] else np.full(s.n, np.nan)

    def params(self, fit, h: float) -> dict[str, float]:
        from .damper_models import SPENCER_LIN

        d = {k: float(v) for k, v in zip(self.names, fit["q"])}
        d.update({k: float(v) for k, v in zip(SPENCER_LIN, fit["c"])})
        d["delay_s"] = d["delay"] * h
        d["skew_s"] = d["skew"] * h
        return d


# ---------------------------------------------------------------------------- protocol


def _note(progress, msg):
    if progress is not None:
        progress(msg)


def check_options(holdout: Any, model: Any) -> None:
    """Refuse a ``--holdout`` outside HOLDOUT_RANGE or an unknown ``--model``."""
    if model not in MODELS:
        _fail(f"--model: unknown model {model!r} (use {', '.join(MODELS)})")
    if isinstance(holdout, bool) or not isinstance(holdout, (int, float)) or not \
            HOLDOUT_RANGE[0] <= holdout <= HOLDOUT_RANGE[1]:
        _fail(f"--holdout: expected a fraction between {HOLDOUT_RANGE[0]} and {HOLDOUT_RANGE[1]}, got {holdout!r}")


def fit_record(rec: DamperRecord, holdout: float = 0.3, model: str = "best",
               progress: Callable[[str], None] | None = None, quick: bool = False) -> dict[str, Any]:
    """Identify the models on ``rec`` and score them (protocol: module docstring).

    ``quick`` uses fewer optimiser iterations (for tests); the CLI never does.
    Returns the result mapping that ``--json`` writes; the simulated forces are
    under the private key ``"_traces"`` (dropped from the JSON)."""
    check_options(holdout, model)
    n = rec.n
    n_fit = int(round((1.0 - holdout) * n))
    n_in = int(round((1.0 - INNER_FRACTION) * n_fit))
    if n_fit < MIN_FIT or n - n_fit < MIN_HOLDOUT or n_fit - n_in < 1:
        need = max(math.ceil(MIN_FIT / (1.0 - holdout)), math.ceil(MIN_HOLDOUT / holdout))
        _fail(f"{rec.source}: only {n} samples; at least {need} needed (fit part >= {MIN_FIT}, "
              f"hold-out >= {MIN_HOLDOUT} samples at --holdout {holdout:g})")
    s = _Signals.of(rec)
    s_in, s_fit = s.head(n_in), s.head(n_fit)
    F = s.force
    nfev = (12, 6) if quick else (40, 20)
    screen = (min(n_in, max(MIN_FIT, int(round(SCREEN_S / rec.h)))), 8 if quick else 20)
    results: dict[str, dict[str, Any]] = {}
    traces: dict[str, np.ndarray] = {}

    def score(name, mdl, fit_in, fit, t_fit, params, units, extra=None):
        f_in = mdl.simulate(s_fit, fit_in)
        f_all = mdl.simulate(s, fit)
        if not (np.all(np.isfinite(f_in)) and np.all(np.isfinite(f_all))):
            results[name] = dict(formula=mdl.formula, failed="the simulation left the finite range",
                                 nrmse_inner_validation=None, nrmse_fit=None, nrmse_holdout=None,
                                 fit_time_s=round(t_fit, 2))
            _note(progress, f"{name:8s} failed: the simulation left the finite range")
            return
        traces[name] = f_all
        results[name] = dict(
            formula=mdl.formula,
            params={k: float(v) for k, v in params.items()}, units=units,
            nrmse_inner_validation=nrmse(f_in[n_in:], F[n_in:n_fit]),
            nrmse_fit=nrmse(f_all[:n_fit], F[:n_fit]),
            nrmse_holdout=nrmse(f_all[n_fit:], F[n_fit:]),
            fit_time_s=round(t_fit, 2), **(extra or {}))
        _note(progress, f"{name:8s} inner-val {results[name]['nrmse_inner_validation']:.4f}  "
                        f"fit {results[name]['nrmse_fit']:.4f}  hold-out {results[name]['nrmse_holdout']:.4f}  "
                        f"({t_fit:.1f} s)")

    t_start = time.perf_counter()
    # baseline
    t0 = time.perf_counter()
    base = BaselineModel(s)
    b_in = base.fit(s_in, max_nfev=nfev[0])
    b_fit = base.fit(s_fit, start=b_in["p"], max_nfev=nfev[1])
    score("baseline", base, b_in, b_fit, time.perf_counter() - t0, base.params(b_fit), base.units)
    # paper (also the second start of Spencer)
    t0 = time.perf_counter()
    paper = PaperModel()
    p_in = paper.fit(s_in, max_nfev=nfev[0])
    t_paper = time.perf_counter() - t0
    if model in ("paper", "best"):
        p_fit = paper.fit(s_fit, start=p_in["p"], max_nfev=nfev[1])
        t_paper = time.perf_counter() - t0
        score("paper", paper, p_in, p_fit, t_paper, paper.params(p_fit), paper.units,
              dict(note="k_mr fixed at 1 A/V (degenerate with a1, b1, b2); z normalised: delta = beta + gamma"))
    if model in ("spencer", "best"):
        from .damper_models import SPENCER_UNITS, spencer_1997_start

        t0 = time.perf_counter()
        sp = SpencerModel(s)
        starts = [spencer_1997_start(), paper.spencer_start(p_in)]
        sp_in = sp.fit(s_in, starts, max_nfev=nfev[0], screen=screen)
        sp_fit = sp.fit(s_fit, [sp_in["q"]], max_nfev=nfev[1])
        score("spencer", sp, sp_in, sp_fit, time.perf_counter() - t0 + (0.0 if model == "best" else t_paper),
              sp.params(sp_fit, s.h), SPENCER_UNITS | {"delay_s": "s", "skew_s": "s"},
              dict(starts=["Spencer et al. 1997 Table 1", "the fitted paper model"], stages=sp.stages))
    candidates = [m for m in ("paper", "spencer") if m in results and not results[m].get("failed")]
    if not candidates or results["baseline"].get("failed"):
        raise SeatEnvError(f"{rec.source}: the identification diverged (see the model lines above)")
    chosen = min(candidates, key=lambda m: results[m]["nrmse_inner_validation"])
    winner = min(candidates, key=lambda m: results[m]["nrmse_holdout"])
    sel = results[chosen]
    out = {
        "command": "fit-damper",
        "file": rec.source,
        "columns": rec.columns,
        "n_samples": n, "fs_hz": rec.fs, "holdout": holdout,
        "n_fit": n_fit, "n_holdout": n - n_fit, "n_inner_train": n_in,
        "nrmse_definition": NRMSE_DEFINITION,
        "model": chosen,
        "selected_by": ("--model " + model) if model != "best" else
        "lowest NRMSE on the inner validation (last 20 % of the fit part); the hold-out is not used",
        "params": sel["params"],
        "nrmse_fit": sel["nrmse_fit"],
        "nrmse_holdout": sel["nrmse_holdout"],
        "baseline_nrmse_fit": results["baseline"]["nrmse_fit"],
        "baseline_nrmse_holdout": results["baseline"]["nrmse_holdout"],
        "baseline_params": results["baseline"]["params"],
        "beats_baseline": sel["nrmse_holdout"] < results["baseline"]["nrmse_holdout"],
        "winner_on_holdout": winner,
        "models": results,
        "fit_time_s": round(time.perf_counter() - t_start, 2),
        "_traces": traces,
    }
    return out


def fit_damper(path: str | os.PathLike, x_col: str, v_col: str, u_col: str, force_col: str,
               holdout: float = 0.3, *, model: str = "best", t_col: str | None = None,
               fs: float | None = None, progress: Callable[[str], None] | None = None,
               quick: bool = False) -> dict[str, Any]:
    """Read a damper test (:func:`read_damper_csv`) and identify it (:func:`fit_record`).

    Returns the JSON mapping of ``--json`` (plus ``"_traces"``: the simulated
    forces of every model over the whole record, for plotting)."""
    rec = read_damper_csv(path, x_col, v_col, u_col, force_col, t_col=t_col, fs=fs)
    return fit_record(rec, holdout=holdout, model=model, progress=progress, quick=quick)


# ============================================================================ output


def write_result_json(path: str | os.PathLike, result: dict[str, Any]) -> None:
    data = {k: v for k, v in result.items() if not k.startswith("_")}
    atomic_write(Path(path), lambda fh: (json.dump(data, fh, indent=2), fh.write("\n")))


def plot_fit(path: str | os.PathLike, rec: DamperRecord, result: dict[str, Any], window_s: float = 0.5) -> None:
    """Measured vs model vs baseline force over a hold-out window, and force-velocity loops."""
    from .plotting import _pyplot

    plt = _pyplot()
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


# ============================================================================ command line


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Register ``fit-damper`` on an ``argparse`` sub-parser collection."""
    p = subparsers.add_parser(
        "fit-damper", help="identify the MR-damper model from measured force",
        description="Fit the paper's damper model (eqs. 2-5), a generalised Spencer et al. (1997) model "
                    "and a linear viscous + Coulomb baseline to a measured force record; fit on the first "
                    "1-FRAC of the record, score on the last FRAC.")
    p.add_argument("file", metavar="FILE", help="CSV or CSV.gz with a header row")
    p.add_argument("--x", required=True, metavar="COL[:unit]", help="displacement column (m, cm, mm)")
    p.add_argument("--v", required=True, metavar="COL[:unit]", help="velocity column (m/s, cm/s, mm/s)")
    p.add_argument("--u", required=True, metavar="COL[:unit]", help="command voltage column (V, mV)")
    p.add_argument("--force", required=True, metavar="COL[:unit]", help="force column (N, kN)")
    p.add_argument("--holdout", type=float, default=0.3, metavar="FRAC",
                   help="share of the record at its end kept for validation (default 0.3)")
    p.add_argument("--model", choices=MODELS, default="best",
                   help="best (default): fit paper and spencer, select on an inner validation split")
    p.add_argument("--t", dest="t_col", metavar="COL", help="time column in s (default: t)")
    p.add_argument("--fs", type=float, metavar="HZ", help="sample rate when the file has no time column")
    p.add_argument("--json", metavar="OUT", help="write the result as JSON")
    p.add_argument("--plot", metavar="OUT.png", help="measured vs model vs baseline plot")
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    p.set_defaults(func=cmd_fit_damper)
    return p


def cmd_fit_damper(args: argparse.Namespace) -> int:
    """Handler of ``seat-env fit-damper``; ``args`` needs ``file, x, v, u, force``
    (the other options default as on the command line)."""
    g = lambda k, d=None: getattr(args, k, d)  # noqa: E731
    json_out, plot_out = g("json"), g("plot")
    check_target(json_out, "--json")
    check_target(plot_out, "--plot")
    if plot_out is not None and not str(plot_out).lower().endswith(".png"):
        _fail(f"{plot_out}: --plot writes PNG; name the file *.png")
    holdout = g("holdout", 0.3)
    holdout = 0.3 if holdout is None else holdout
    model = g("model", "best") or "best"
    check_options(holdout, model)
    rec = read_damper_csv(args.file, args.x, args.v, args.u, args.force, t_col=g("t_col"), fs=g("fs"))
    quiet = bool(g("quiet", False))
    progress = None if quiet else (lambda msg: print(f"fit-damper: {msg}", flush=True))
    if progress:
        progress(f"{rec.source}: {rec.n} samples at {rec.fs:.6g} Hz; fitting on the first "
                 f"{100 * (1 - holdout):.0f} %, scoring on the last {100 * holdout:.0f} %")
    result = fit_record(rec, holdout=holdout, model=model, progress=progress,
                        quick=bool(g("quick", False)))
    if json_out is not None:
        write_result_json(json_out, result)
    if plot_out is not None:
        plot_fit(plot_out, rec, result)
    print(f"model {result['model']} ({result['selected_by']})")
    print(f"  NRMSE fit {result['nrmse_fit']:.4f}  hold-out {result['nrmse_holdout']:.4f}  "
          f"(baseline hold-out {result['baseline_nrmse_holdout']:.4f}); best on the hold-out: "
          f"{result['winner_on_holdout']}; {result['fit_time_s']:.1f} s")
    if json_out:
        print(f"  wrote {json_out}")
    if plot_out:
        print(f"  wrote {plot_out}")
    return 0

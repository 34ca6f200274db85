"""Reading a measured damper test: displacement, velocity, command voltage and force.

Input: a CSV file (optionally gzip-compressed; read by :mod:`seat_env.csvtable`,
the reader of measured runs: comma separated, one header row of column names,
quotes around names allowed, ``#`` comments, extra columns ignored). Columns are
named on the command line with an optional unit: ``x`` in ``m``, ``cm`` or
``mm``; ``v`` in ``m/s``, ``cm/s`` or ``mm/s``; ``u`` in ``V`` or ``mV``; the force
in ``N`` or ``kN`` (SI when no unit is given). The sample period comes from a
time column (``t`` unless ``--t`` names another; its stamps may be rounded, they
must increase and lie within half a step of a uniform grid) or, in a file
without one, from ``--fs``. Every refusal is an :class:`~seat_env.errors.InputError`
with one line naming the file, the line or column and the problem.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..csvtable import MemoryCheck, Table, read_table
from ..errors import InputError

#: Accepted units per role: name -> factor to SI.
UNITS = {
    "x": {"m": 1.0, "cm": 1e-2, "mm": 1e-3},
    "v": {"m/s": 1.0, "cm/s": 1e-2, "mm/s": 1e-3},
    "u": {"V": 1.0, "mV": 1e-3},
    "force": {"N": 1.0, "kN": 1e3},
}
SI_UNIT = {"x": "m", "v": "m/s", "u": "V", "force": "N"}
OPTION = {"x": "--x", "v": "--v", "u": "--u", "force": "--force"}
ROLES = ("x", "v", "u", "force")
#: Peak bytes of ``fit-damper`` per byte of (decompressed) CSV text: the parsed
#: columns, the simulated states and the fits' Jacobians (measured 25 with --quick
#: on a 20,000-sample record; the full fit keeps more candidates). Checked before
#: the file is parsed; the fit checks its own estimate from the sample count.
FIT_BYTES_PER_CSV_BYTE = 40
READ_HINT = "fit a shorter record (cut the CSV) or raise SEAT_ENV_MEMORY_BUDGET"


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


def _names(header: list[str]) -> str:
    names = [h for h in header if h]
    return ", ".join(names[:12]) + (", ..." if len(names) > 12 else "")


class _Columns:
    """The header check of a damper record: the columns the specs name, and the time column."""

    def __init__(self, path: Path, specs: dict[str, str], t_col: str | None, fs: float | None):
        self.path, self.specs, self.t_col, self.fs = path, specs, t_col, fs
        self.cols: dict[str, tuple[str, str, float]] = {}
        self.t_name, self.use_t = "t" if t_col is None else t_col, False

    def __call__(self, header: list[str], line_no: int) -> list[str]:
        p = self.path
        self.cols = {r: parse_column_spec(s, r, header) for r, s in self.specs.items()}
        fs = self.fs
        if fs is not None and not (isinstance(fs, (int, float)) and math.isfinite(fs) and fs > 0):
            _fail(f"--fs: expected a positive sample rate in Hz, got {fs!r}")
        self.use_t = self.t_name in header
        if self.t_col is not None and not self.use_t:
            _fail(f"{p}: line {line_no}: no time column {self.t_col!r} (--t); columns: {_names(header)}")
        if not self.use_t and fs is None:
            _fail(f"{p}: no time column 't'; name it with --t COL or give the sample rate with --fs HZ")
        for role, (c, _, _) in self.cols.items():
            if c not in header:
                _fail(f"{p}: line {line_no}: no column {c!r} ({OPTION[role]}); columns: {_names(header)}")
        return [c for c, _, _ in self.cols.values()] + ([self.t_name] if self.use_t else [])


def read_damper_csv(path: str | os.PathLike, x_col: str, v_col: str, u_col: str, force_col: str,
                    t_col: str | None = None, fs: float | None = None) -> DamperRecord:
    """Read and check a damper test (see the module docstring for the format)."""
    p = Path(path)
    specs = {"x": x_col, "v": v_col, "u": u_col, "force": force_col}
    select = _Columns(p, specs, t_col, fs)
    memory = MemoryCheck(FIT_BYTES_PER_CSV_BYTE, lambda size: f"fit-damper: {p} ({size})", READ_HINT)
    table = read_table(p, memory, select=select, strict_header=False, allow_gzip=True, leading_blank=True)
    data = table.data
    if data.shape[0] < 3:
        _fail(f"{p}: only {data.shape[0]} data rows")
    h = _check_time(table, select.t_name, fs) if select.use_t else 1.0 / float(fs)
    cols = select.cols
    sig = {role: data[:, k] * cols[role][2] for k, role in enumerate(ROLES)}
    rec = DamperRecord(source=str(p), h=h, x=sig["x"], v=sig["v"], u=sig["u"], force=sig["force"],
                       columns={r: f"{c}:{u}" for r, (c, u, _) in cols.items()}
                       | ({"t": select.t_name} if select.use_t else {}))
    for role in ("x", "v", "force"):
        if float(np.ptp(sig[role])) == 0.0:
            _fail(f"{p}: column {cols[role][0]!r} ({OPTION[role]}) is constant; nothing to identify")
    _check_units(p, rec, specs)
    return rec


def _check_time(table: Table, name: str, fs: float | None) -> float:
    """The sample period of the time column: increasing, within half a step of a uniform grid."""
    p, t = table.path, table.data[:, -1]
    n = t.size
    dt = np.diff(t)
    if np.any(dt <= 0):
        k = int(np.argmax(dt <= 0))
        _fail(f"{p}: line {table.line_of_row(k + 1)}: column {name!r}: time does not increase "
              f"({t[k]!r} then {t[k + 1]!r})")
    step = float((t[-1] - t[0]) / (n - 1))
    dev = np.abs(t - (t[0] + step * np.arange(n)))
    if float(np.max(dev)) > 0.5 * step:
        k = int(np.argmax(dev))
        _fail(f"{p}: line {table.line_of_row(k)}: column {name!r}: non-uniform sampling (t = {t[k]!r} is "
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

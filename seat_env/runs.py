"""Measured runs: reading, validating and writing the data contract
(spec ``measured-runs.md``): ``NAME.csv`` (samples) beside ``NAME.json`` (sidecar).

Every refusal is a :class:`~seat_env.errors.RunFormatError` whose one-line
message names the file, the line or column, and what is wrong. A run that is
merely short or noisy is read with a :class:`RunWarning`.
"""

from __future__ import annotations

import io
import json
import math
import os
import tempfile
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .errors import RunFormatError

REQUIRED = ("t", "a_base", "a_seat", "x_rel", "u")
OPTIONAL = ("i", "f_damper", "v_rel", "v_abs")
UNITS = {"t": "s", "a_base": "m/s^2", "a_seat": "m/s^2", "x_rel": "m", "u": "V",
         "i": "A", "f_damper": "N", "v_rel": "m/s", "v_abs": "m/s"}
CONTROLLER_TYPES = ("constant", "skyhook", "other")

MIN_DURATION_S = 10.0
SHORT_DURATION_S = 30.0
FS_RANGE_HZ = (200.0, 10_000.0)
#: Magnitudes no SI reading of a seat test can reach (a stroke in mm, an acceleration in mm/s^2...).
SI_LIMITS = {"x_rel": 0.5, "a_base": 500.0, "a_seat": 500.0, "u": 100.0, "i": 50.0,
             "f_damper": 1.0e5, "v_rel": 20.0, "v_abs": 20.0}
#: RMS of a_seat above this frequency, relative to its RMS below, beyond which a run is "noisy".
NOISE_SPLIT_HZ, NOISE_RATIO = 40.0, 0.25


class RunWarning(UserWarning):
    """A run that is read but deserves a look (short, noisy)."""


@dataclass
class MeasuredRun:
    """One test: uniformly sampled signals (SI) and the sidecar's metadata."""

    name: str
    t: np.ndarray
    a_base: np.ndarray
    a_seat: np.ndarray
    x_rel: np.ndarray
    u: np.ndarray
    meta: dict[str, Any]
    extra: dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def fs(self) -> float:
        return float((self.t.size - 1) / (self.t[-1] - self.t[0]))

    @property
    def duration_s(self) -> float:
        return float(self.t[-1] - self.t[0] + 1.0 / self.fs)

    @property
    def load_kg(self) -> float:
        return float(self.meta["load_kg"])

    @property
    def controller(self) -> dict[str, Any]:
        return self.meta["controller"]

    def column(self, name: str) -> np.ndarray:
        if name in REQUIRED:
            return getattr(self, name)
        return self.extra[name]

    def columns(self) -> dict[str, np.ndarray]:
        cols = {k: getattr(self, k) for k in REQUIRED}
        cols.update(self.extra)
        return cols


def _fail(msg: str):
    raise RunFormatError(msg)


def run_stem(path: str | os.PathLike) -> Path:
    """The common stem of a run given its CSV, its JSON or the stem itself (names may hold dots)."""
    p = Path(path)
    return p.with_suffix("") if p.suffix.lower() in (".csv", ".json") else p


def _pair(path: str | os.PathLike) -> tuple[Path, Path]:
    stem = run_stem(path)
    csv_path, json_path = Path(f"{stem}.csv"), Path(f"{stem}.json")
    if not csv_path.is_file() and not json_path.is_file():
        _fail(f"{stem}: no such run (neither {csv_path.name} nor {json_path.name} exists)")
    if not csv_path.is_file():
        _fail(f"{csv_path}: missing CSV half of the run ({json_path.name} has no samples beside it)")
    if not json_path.is_file():
        _fail(f"{json_path}: missing JSON half of the run (sidecar of {csv_path.name})")
    return csv_path, json_path


def list_runs(folder: str | os.PathLike) -> list[Path]:
    """Stems of the runs in ``folder`` (every ``*.csv`` or ``*.json``), sorted."""
    d = Path(folder)
    if not d.is_dir():
        _fail(f"{d}: not a folder of runs")
    stems = sorted({run_stem(p) for p in d.iterdir() if p.suffix.lower() in (".csv", ".json")})
    if not stems:
        _fail(f"{d}: holds no runs (no NAME.csv / NAME.json pairs)")
    return stems


def read_runs(folder: str | os.PathLike) -> list[MeasuredRun]:
    return [read_run(s) for s in list_runs(folder)]


def read_run(path: str | os.PathLike) -> MeasuredRun:
    """Read and validate one run given its CSV, its JSON or their common stem."""
    csv_path, json_path = _pair(path)
    meta = _read_sidecar(json_path)
    names, data = _read_csv(csv_path)
    cols = {n: data[:, j] for j, n in enumerate(names)}
    run = MeasuredRun(name=run_stem(csv_path).name, t=cols["t"], a_base=cols["a_base"], a_seat=cols["a_seat"],
                      x_rel=cols["x_rel"], u=cols["u"], meta=meta,
                      extra={n: c for n, c in cols.items() if n not in REQUIRED})
    _check_signals(run, str(csv_path))
    return run


def _read_sidecar(path: Path) -> dict[str, Any]:
    try:
        meta = json.loads(path.read_text(encoding="utf-8-sig"))
    except UnicodeDecodeError:
        _fail(f"{path}: not a text file")
    except json.JSONDecodeError as exc:
        _fail(f"{path}: line {exc.lineno}: not valid JSON ({exc.msg})")
    check_meta(meta, str(path))
    return meta


def check_meta(meta: Any, where: str) -> None:
    """Validate a sidecar mapping (spec ``measured-runs.md``, NAME.json)."""
    if not isinstance(meta, dict):
        _fail(f"{where}: the sidecar must be a JSON object")
    if "load_kg" not in meta:
        _fail(f"{where}: missing required field 'load_kg'")
    load = meta["load_kg"]
    if isinstance(load, bool) or not isinstance(load, (int, float)) or not math.isfinite(load) \
            or not 0.0 <= load <= 1000.0:
        _fail(f"{where}: field 'load_kg' must be a mass in kg between 0 and 1000, got {load!r}")
    if "controller" not in meta:
        _fail(f"{where}: missing required field 'controller'")
    ctrl = meta["controller"]
    if not isinstance(ctrl, dict) or "type" not in ctrl:
        _fail(f"{where}: field 'controller' must be an object with a 'type'")
    kind = ctrl["type"]
    if kind not in CONTROLLER_TYPES:
        _fail(f"{where}: unknown controller type {kind!r} (known: {', '.join(CONTROLLER_TYPES)})")
    numeric = {"constant": ("u",), "skyhook": ("g_sky",), "other": ()}[kind]
    for key in numeric:
        if key not in ctrl:
            _fail(f"{where}: controller {kind!r} needs field {key!r}")
    for key in ("u", "g_sky", "u_min", "u_max"):
        if key in ctrl:
            val = ctrl[key]
            if isinstance(val, bool) or not isinstance(val, (int, float)) or not math.isfinite(val):
                _fail(f"{where}: controller field {key!r} must be a finite number, got {val!r}")
    if kind == "other" and not isinstance(ctrl.get("name"), str):
        _fail(f"{where}: controller 'other' needs a 'name' string")
    exc = meta.get("excitation")
    if exc is not None and not isinstance(exc, dict):
        _fail(f"{where}: field 'excitation' must be an object")


def _unquote(name: str) -> str:
    return name[1:-1].strip() if len(name) >= 2 and name[0] == name[-1] == '"' else name


def _read_csv(path: Path) -> tuple[list[str], np.ndarray]:
    try:
        text = path.read_text(encoding="utf-8-sig")  # a spreadsheet's byte-order mark is not a column name
    except UnicodeDecodeError:
        _fail(f"{path}: not a text file")
    lines = text.splitlines()
    if not lines or not lines[0].strip():
        _fail(f"{path}: line 1: empty file, expected a header of column names")
    names = [_unquote(c.strip()) for c in lines[0].split(",")]
    if any(not n for n in names):
        _fail(f"{path}: line 1: empty column name in the header")
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        _fail(f"{path}: line 1: column {dup[0]!r} appears more than once")
    missing = [n for n in REQUIRED if n not in names]
    if missing:
        _fail(f"{path}: line 1: missing required column {missing[0]!r} (need {', '.join(REQUIRED)})")
    if len(lines) < 2:
        _fail(f"{path}: no data rows below the header")
    try:
        data = np.loadtxt(io.StringIO(text), delimiter=",", skiprows=1, ndmin=2)
    except ValueError:
        _locate_bad_cell(path, lines, names)
        raise  # pragma: no cover - _locate_bad_cell always raises
    if data.shape[1] != len(names):
        _locate_bad_cell(path, lines, names)
    bad = ~np.isfinite(data)
    if bad.any():
        r, c = np.argwhere(bad)[0]
        line_no = _data_line_numbers(lines)[r]
        _fail(f"{path}: line {line_no}: column {names[c]!r}: value {lines[line_no - 1].split(',')[c].strip()!r}"
              " is not finite")
    return names, data


def _data_line_numbers(lines: list[str]) -> list[int]:
    return [i + 1 for i, ln in enumerate(lines) if i > 0 and ln.strip()]


def _locate_bad_cell(path: Path, lines: list[str], names: list[str]) -> None:
    for i in range(1, len(lines)):
        ln = lines[i]
        if not ln.strip():
            continue
        cells = ln.split(",")
        if len(cells) != len(names):
            _fail(f"{path}: line {i + 1}: {len(cells)} values for {len(names)} columns")
        for name, cell in zip(names, cells):
            try:
                float(cell)
            except ValueError:
                _fail(f"{path}: line {i + 1}: column {name!r}: value {cell.strip()!r} is not a number")
    _fail(f"{path}: could not be read as numbers")


def _check_signals(run: MeasuredRun, where: str) -> None:
    t = run.t
    n = t.size
    if n < 3:
        _fail(f"{where}: only {n} samples")
    dt = np.diff(t)
    if np.any(dt <= 0):
        k = int(np.argmax(dt <= 0))
        _fail(f"{where}: line {k + 3}: column 't': time does not increase ({t[k]!r} then {t[k + 1]!r})")
    step = (t[-1] - t[0]) / (n - 1)
    dev = np.abs(dt - step)
    if np.max(dev) > 1e-3 * step + 1e-9:
        k = int(np.argmax(dev))
        _fail(f"{where}: line {k + 3}: column 't': non-uniform sampling (step {dt[k]:.6g} s, "
              f"expected {step:.6g} s)")
    fs = 1.0 / step
    if not FS_RANGE_HZ[0] <= fs <= FS_RANGE_HZ[1]:
        _fail(f"{where}: column 't': sample rate {fs:.6g} Hz is outside {FS_RANGE_HZ[0]:g}-"
              f"{FS_RANGE_HZ[1]:g} Hz (is t in seconds?)")
    duration = n * step
    if duration < MIN_DURATION_S:
        _fail(f"{where}: only {duration:.3g} s of data, at least {MIN_DURATION_S:g} s needed")
    for name, limit in SI_LIMITS.items():
        if name in run.columns():
            col = run.column(name)
            peak = float(np.max(np.abs(col)))
            if peak > limit:
                k = int(np.argmax(np.abs(col)))
                _fail(f"{where}: line {k + 2}: column {name!r}: {col[k]:.6g} {UNITS[name]} is beyond "
                      f"+-{limit:g} {UNITS[name]}; values must be SI")
    if duration < SHORT_DURATION_S:
        warnings.warn(f"{where}: only {duration:.1f} s of data; spectra will be coarse", RunWarning,
                      stacklevel=3)
    if fs > 2.5 * NOISE_SPLIT_HZ:
        ratio = _noise_ratio(run.a_seat, fs)
        if ratio > NOISE_RATIO:
            warnings.warn(f"{where}: column 'a_seat' is noisy (RMS above {NOISE_SPLIT_HZ:g} Hz is "
                          f"{100 * ratio:.0f} % of that below)", RunWarning, stacklevel=3)


def _noise_ratio(a: np.ndarray, fs: float) -> float:
    spec = np.abs(np.fft.rfft(a - a.mean())) ** 2
    f = np.fft.rfftfreq(a.size, 1.0 / fs)
    lo = spec[(f > 0) & (f <= NOISE_SPLIT_HZ)].sum()
    hi = spec[f > NOISE_SPLIT_HZ].sum()
    return float(np.sqrt(hi / lo)) if lo > 0 else math.inf


def _format_columns(run: MeasuredRun) -> tuple[list[str], np.ndarray]:
    cols = run.columns()
    order = list(REQUIRED) + [c for c in OPTIONAL if c in cols] + \
        sorted(c for c in cols if c not in REQUIRED and c not in OPTIONAL)
    data = np.column_stack([np.asarray(cols[c], dtype=float) for c in order])
    return order, data


def write_run(run: MeasuredRun, out_dir: str | os.PathLike, name: str | None = None) -> Path:
    """Validate ``run`` and write ``NAME.csv`` + ``NAME.json`` into ``out_dir``.

    Both files appear together or not at all (written to temporary files first,
    then renamed). Returns the stem path."""
    stem_name = name or run.name
    out = Path(out_dir)
    where = str(out / f"{stem_name}.csv")
    check_meta(run.meta, str(out / f"{stem_name}.json"))
    names, data = _format_columns(run)
    if data.shape[0] != run.t.size or not np.all(np.isfinite(data)):
        bad = np.argwhere(~np.isfinite(data))
        col = names[bad[0][1]] if bad.size else "?"
        _fail(f"{where}: column {col!r} holds non-finite values; nothing written")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RunWarning)
        _check_signals(run, where)
    out.mkdir(parents=True, exist_ok=True)
    buf = io.StringIO()
    fmts = ["%.10g"] + ["%.9g"] * (len(names) - 1)
    np.savetxt(buf, data, delimiter=",", fmt=fmts, header=",".join(names), comments="")
    payload = {out / f"{stem_name}.csv": buf.getvalue(),
               out / f"{stem_name}.json": json.dumps(run.meta, indent=2) + "\n"}
    tmp_paths = []
    try:
        for final, text in payload.items():
            fd, tmp = tempfile.mkstemp(dir=out, prefix=f".{final.name}.", suffix=".tmp")
            with os.fdopen(fd, "w") as fh:
                fh.write(text)
            tmp_paths.append((tmp, final))
        for tmp, final in tmp_paths:
            os.replace(tmp, final)
    finally:
        for tmp, _ in tmp_paths:
            if os.path.exists(tmp):
                os.unlink(tmp)
    return out / stem_name

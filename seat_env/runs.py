"""Measured runs: reading, validating and writing the data contract
(spec ``measured-runs.md``): ``NAME.csv`` (samples) beside ``NAME.json`` (sidecar).

Every refusal is a :class:`~seat_env.errors.RunFormatError` whose one-line
message names the file, the line or column, and what is wrong. A run that is
merely short or noisy is read with a :class:`RunWarning`. Beyond the format,
each run is checked for physical sanity (:mod:`seat_env.sanity`): dead
channels, the kinematic identity, accelerations in g, the driver's range; a
folder is checked for duplicate runs, and :func:`check_disjoint` keeps
held-out runs apart from fit runs.
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import math
import os
import re
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterator, Sequence

import numpy as np

from . import sanity
from .atomic import temp_beside
from .csvtable import MemoryCheck, Table, read_table, show
from .config import is_number, is_whole
from .errors import RunFormatError
from .memory import format_size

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
#: Peak memory of reading a run, as a multiple of its CSV's size: the bound the estimate uses
#: (docs/formats/measured-runs.md).
READ_MEMORY_FACTOR = 4.0


class RunWarning(UserWarning):
    """A run that is read but deserves a look (short, noisy, implausible)."""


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
    #: where the run was read from (its CSV), for messages; None for a run made in memory
    source: str | None = None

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

    def label(self) -> str:
        return self.source or self.name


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
    stems = sorted({run_stem(p) for p in d.iterdir()
                    if p.suffix.lower() in (".csv", ".json") and not p.name.startswith(".")})
    if not stems:
        _fail(f"{d}: holds no runs (no NAME.csv / NAME.json pairs)")
    return stems


def read_runs(folder: str | os.PathLike) -> list[MeasuredRun]:
    """Every run of ``folder``; refuses a folder holding the same run twice (by content)."""
    runs = [read_run(s) for s in list_runs(folder)]
    for a, b in sanity.same_content_pairs(runs, runs):
        _fail(f"{b.label()}: holds the same samples as {a.label()}; a folder must not hold a run twice")
    return runs


def check_disjoint(fit_runs: Sequence[MeasuredRun], holdout_runs: Sequence[MeasuredRun],
                   what: str = "held-out") -> None:
    """Refuse ``holdout_runs`` that repeat a run of ``fit_runs`` (same samples, whatever
    the names): a held-out run must be another test, or it validates nothing."""
    for f, h in sanity.same_content_pairs(fit_runs, holdout_runs):
        _fail(f"{h.label()}: this {what} run holds the same samples as the fit run {f.label()}; "
              f"{what} runs must be other tests")


def read_run(path: str | os.PathLike) -> MeasuredRun:
    """Read and validate one run given its CSV, its JSON or their common stem."""
    stem = run_stem(path)
    if not stem.parent.is_dir():
        _pair(path)  # says which half is missing
    with _folder_lock(stem.parent, shared=True):  # both halves from one writer
        csv_path, json_path = _pair(path)
        meta = _read_sidecar(json_path)
        table = _read_csv(csv_path)
    cols = {n: table.data[:, j] for j, n in enumerate(table.columns)}
    run = MeasuredRun(name=run_stem(csv_path).name, t=cols["t"], a_base=cols["a_base"], a_seat=cols["a_seat"],
                      x_rel=cols["x_rel"], u=cols["u"], meta=meta,
                      extra={n: c for n, c in cols.items() if n not in REQUIRED}, source=str(csv_path))
    _check_signals(run, str(csv_path), lambda row: f"line {table.line_of_row(row)}")
    return run


def _read_sidecar(path: Path) -> dict[str, Any]:
    if path.stat().st_size > 1 << 20:
        _fail(f"{path}: {format_size(path.stat().st_size)} is too large for a sidecar (at most 1 MB)")
    try:
        meta = json.loads(path.read_text(encoding="utf-8-sig"), parse_constant=_no_constant,
                          object_pairs_hook=_unique_keys)
    except UnicodeDecodeError:
        _fail(f"{path}: not a text file")
    except json.JSONDecodeError as exc:
        _fail(f"{path}: line {exc.lineno}: not valid JSON ({exc.msg})")
    except ValueError as exc:  # NaN or Infinity, which JSON does not have
        _fail(f"{path}: {exc}")
    except RecursionError:
        _fail(f"{path}: nested too deeply to be a sidecar")
    check_meta(meta, str(path))
    return meta


def _check_excitation(exc: Any, where: str) -> None:
    """The sidecar's optional ``excitation`` object, its fields of the types the schema gives."""
    if exc is None:
        return
    if not isinstance(exc, dict):
        _fail(f"{where}: field 'excitation' must be an object")
    if "kind" in exc and not isinstance(exc["kind"], str):
        _fail(f"{where}: excitation field 'kind' must be a string, got {_show(exc['kind'])}")
    if "rms_ms2" in exc and not is_number(exc["rms_ms2"]):
        _fail(f"{where}: excitation field 'rms_ms2' must be a finite number, got {_show(exc['rms_ms2'])}")
    band = exc.get("band_hz")
    if band is not None and not (isinstance(band, list) and len(band) == 2 and all(is_number(b) for b in band)):
        _fail(f"{where}: excitation field 'band_hz' must be two numbers [low, high] in Hz, got {_show(band)}")
    seed = exc.get("seed")
    if seed is not None and not is_whole(seed):
        _fail(f"{where}: excitation field 'seed' must be a whole number >= 0, got {_show(seed)}")


def _unique_keys(pairs: list) -> dict:
    keys = [k for k, _ in pairs]
    twice = next((k for k in keys if keys.count(k) > 1), None)
    if twice is not None:
        raise ValueError(f"key {twice!r} appears twice in one object")
    return dict(pairs)


def _no_constant(name: str):
    raise ValueError(f"{name} is not a JSON number; numbers must be finite")


def check_meta(meta: Any, where: str) -> None:
    """Validate a sidecar mapping (spec ``measured-runs.md``, NAME.json)."""
    if not isinstance(meta, dict):
        _fail(f"{where}: the sidecar must be a JSON object")
    if "load_kg" not in meta:
        _fail(f"{where}: missing required field 'load_kg'")
    load = meta["load_kg"]
    if not is_number(load) or not 0.0 <= load <= 1000.0:
        _fail(f"{where}: field 'load_kg' must be a mass in kg between 0 and 1000, got {_show(load)}")
    if "controller" not in meta:
        _fail(f"{where}: missing required field 'controller'")
    ctrl = meta["controller"]
    if not isinstance(ctrl, dict) or "type" not in ctrl:
        _fail(f"{where}: field 'controller' must be an object with a 'type'")
    kind = ctrl["type"]
    if not isinstance(kind, str) or kind not in CONTROLLER_TYPES:
        _fail(f"{where}: unknown controller type {_show(kind)} (known: {', '.join(CONTROLLER_TYPES)})")
    numeric = {"constant": ("u",), "skyhook": ("g_sky",), "other": ()}[kind]
    for key in numeric:
        if key not in ctrl:
            _fail(f"{where}: controller {kind!r} needs field {key!r}")
    for key in ("u", "g_sky", "u_min", "u_max"):
        if key in ctrl and not is_number(ctrl[key]):
            _fail(f"{where}: controller field {key!r} must be a finite number, got {_show(ctrl[key])}")
    if "u_min" in ctrl and "u_max" in ctrl and ctrl["u_max"] < ctrl["u_min"]:
        _fail(f"{where}: controller field 'u_max' ({ctrl['u_max']:g}) is below 'u_min' ({ctrl['u_min']:g})")
    if kind == "other" and not isinstance(ctrl.get("name"), str):
        _fail(f"{where}: controller 'other' needs a 'name' string")
    if "g_sky" in ctrl and ctrl["g_sky"] < 0:
        _fail(f"{where}: controller field 'g_sky' must be >= 0 V s/m, got {_show(ctrl['g_sky'])}")
    _check_excitation(meta.get("excitation"), where)
    if "notes" in meta and not isinstance(meta["notes"], str):
        _fail(f"{where}: field 'notes' must be a string, got {_show(meta['notes'])}")


_show = show


def _require_columns(path: Path):
    """The header check of a run's CSV: every required column is there (all are read)."""
    def select(names: list[str], line_no: int) -> None:
        missing = [n for n in REQUIRED if n not in names]
        if missing:
            _fail(f"{path}: line {line_no}: missing required column {missing[0]!r} (need {', '.join(REQUIRED)})")
        return None

    return select


def _read_csv(path: Path) -> Table:
    """A run's samples (:func:`seat_env.csvtable.read_table`), every column."""
    memory = MemoryCheck(READ_MEMORY_FACTOR, lambda size: f"{path}: reading this {size} run",
                         "split the run into shorter files")
    return read_table(path, memory, select=_require_columns(path), error=RunFormatError)


def _check_signals(run: MeasuredRun, where: str, locate: Callable[[int], str]) -> None:
    """The contract's checks on the samples, then the physical sanity checks;
    ``locate(row)`` names a data row (``line 12`` in a file)."""
    t = run.t
    n = t.size
    if n < 3:
        _fail(f"{where}: only {n} samples")
    dt = np.diff(t)
    if np.any(dt <= 0):
        k = int(np.argmax(dt <= 0))
        _fail(f"{where}: {locate(k + 1)}: column 't': time does not increase ({_show(t[k])} s then "
              f"{_show(t[k + 1])} s)")
    step = (t[-1] - t[0]) / (n - 1)
    dev = np.abs(dt - step)
    if np.max(dev) > 1e-3 * step + 1e-9:
        k = int(np.argmax(dev))
        _fail(f"{where}: {locate(k + 1)}: column 't': non-uniform sampling (step {dt[k]:.6g} s, "
              f"expected {step:.6g} s)")
    fs = 1.0 / step
    if not FS_RANGE_HZ[0] <= fs <= FS_RANGE_HZ[1]:
        _fail(f"{where}: column 't': sample rate {fs:.6g} Hz is outside {FS_RANGE_HZ[0]:g}-"
              f"{FS_RANGE_HZ[1]:g} Hz (is t in seconds?)")
    duration = n * step
    if duration < MIN_DURATION_S * (1.0 - 1e-9):
        _fail(f"{where}: only {duration:.6g} s of data ({n} samples at {fs:.6g} Hz), at least "
              f"{MIN_DURATION_S:g} s needed")
    for name, limit in SI_LIMITS.items():
        if name in run.columns():
            col = run.column(name)
            k = int(np.argmax(np.abs(col)))
            if abs(col[k]) > limit:
                _fail(f"{where}: {locate(k)}: column {name!r}: {col[k]:.6g} {UNITS[name]} is beyond "
                      f"+-{limit:g} {UNITS[name]}; values must be SI")
    for problem in sanity.check_run(run, fs, locate):
        if problem.error:
            _fail(f"{where}: {problem.text}")
        warnings.warn(f"{where}: {problem.text}", RunWarning, stacklevel=3)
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


_BAD_NAME = re.compile(r"[/\\\x00-\x1f\x7f]")


def check_run_name(out_dir: str | os.PathLike, name: str, overwrite: bool = False) -> None:
    """Refuse a run name that is not a plain file stem inside ``out_dir`` (no folders,
    no ``..``), or that names an existing run there unless ``overwrite``."""
    out = Path(out_dir)
    if not isinstance(name, str) or not name.strip() or name in (".", "..") or _BAD_NAME.search(name) \
            or name.startswith(".") or len(name.encode()) > 200:
        _fail(f"{out}: run name {_show(name)} must be a plain file name (no '/', '\\', '..', leading '.' "
              "or control characters, at most 200 bytes)")
    if not overwrite:
        for ext in (".csv", ".json"):
            p = out / f"{name}{ext}"
            if os.path.lexists(p):
                _fail(f"{p}: a run named {name!r} already exists in {out} (--overwrite replaces it)")


@contextlib.contextmanager
def _folder_lock(folder: Path, shared: bool = False) -> Iterator[None]:
    """A lock on ``folder`` (flock on its descriptor): writers of runs into one folder
    take turns (exclusive) and readers read while no writer renames (shared), so a
    run's two halves always come from one writer."""
    fd = os.open(folder if str(folder) else ".", os.O_RDONLY)
    try:
        fcntl.flock(fd, fcntl.LOCK_SH if shared else fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)


def _write_csv(fh, names: list[str], data: np.ndarray) -> None:
    fh.write(",".join(names) + "\n")
    fmt = ",".join(["%.10g"] + ["%.9g"] * (len(names) - 1))
    for k in range(0, data.shape[0], 20_000):
        np.savetxt(fh, data[k:k + 20_000], fmt=fmt)


def _sync_folder(folder: Path) -> None:
    """Make the folder's entries (renames, removals) durable in the order made."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def write_run(run: MeasuredRun, out_dir: str | os.PathLike, name: str | None = None,
              overwrite: bool = False) -> Path:
    """Validate ``run`` and write ``NAME.csv`` + ``NAME.json`` into ``out_dir``.

    Both files appear together or not at all: each is written to a temporary file
    first, and the two are renamed into place while this writer holds the folder's
    lock, the sidecar last (after a crash between the renames the run reads as
    incomplete, never as a mismatched pair). An existing run of that name is refused unless ``overwrite``. Returns the
    stem path."""
    stem_name = run.name if name is None else name
    out = Path(out_dir)
    check_run_name(out, stem_name, overwrite)
    where = str(out / f"{stem_name}.csv")
    check_meta(run.meta, str(out / f"{stem_name}.json"))
    names, data = _format_columns(run)
    if data.shape[0] != run.t.size or not np.all(np.isfinite(data)):
        bad = np.argwhere(~np.isfinite(data))
        col = names[bad[0][1]] if bad.size else "?"
        _fail(f"{where}: column {col!r} holds non-finite values; nothing written")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RunWarning)
        _check_signals(run, where, lambda row: f"sample {row}")
    out.mkdir(parents=True, exist_ok=True)
    finals = (out / f"{stem_name}.csv", out / f"{stem_name}.json")
    writers = (lambda fh: _write_csv(fh, names, data),
               lambda fh: fh.write(json.dumps(run.meta, indent=2) + "\n"))
    tmps: list[str] = []
    try:
        for final, write in zip(finals, writers):
            fd, tmp = temp_beside(final)
            tmps.append(tmp)
            with os.fdopen(fd, "w") as fh:
                write(fh)
                fh.flush()
                os.fsync(fh.fileno())
        with _folder_lock(out):
            check_run_name(out, stem_name, overwrite)
            # the old sidecar goes first and the new one comes last: a crash in between
            # leaves a CSV without its sidecar (refused when read), never a new CSV
            # beside an old sidecar (a wrong pair read silently)
            if finals[1].exists():
                os.unlink(finals[1])
                _sync_folder(out)
            os.replace(tmps[0], finals[0])
            _sync_folder(out)
            os.replace(tmps[1], finals[1])
            _sync_folder(out)
    finally:
        for tmp in tmps:
            if os.path.exists(tmp):
                os.unlink(tmp)
    return out / stem_name


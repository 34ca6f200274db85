"""One reader of numeric CSV tables: measured runs (:mod:`seat_env.runs`) and damper
force records (:mod:`seat_env.damper.data`).

A table is UTF-8 text (a byte-order mark allowed; a ``.gz`` file where the caller
allows it): a header row of column names (quotes around a name allowed), then one
row of numbers per line, separated by ``,`` with ``.`` as the decimal point. Blank
lines and ``#`` comments are skipped. Every refusal is one line naming the file,
the line and the column; it is raised as the caller's error class. The table is
parsed streamed (never the whole text and its numbers in memory at once), after a
memory check of its size.
"""

from __future__ import annotations

import contextlib
import gzip
import io
import re
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Iterator, Sequence

import numpy as np

from .errors import InputError
from .memory import budget_bytes, check_memory, format_size

#: Bytes of the file read before parsing, to refuse binary files at once.
HEAD_BYTES = 1 << 16
_GZIP_MAGIC = b"\x1f\x8b"


@dataclass(frozen=True)
class MemoryCheck:
    """Peak bytes of reading (and what the caller does next) per byte of text,
    the words naming the job for a size (``what(size_text)``) and the hint of a refusal."""

    bytes_per_byte: float
    what: Callable[[str], str]
    hint: str


@dataclass
class Table:
    """The numbers of a CSV file: ``data[:, j]`` is column ``columns[j]``."""

    path: Path
    header: list[str]
    columns: list[str]
    data: np.ndarray
    header_line: int
    compressed: bool

    def rows(self) -> Iterator[tuple[int, str]]:
        """(line number, text) of each data row, streamed: blank lines and comments skipped."""
        with _open_text(self.path, self.compressed) as fh:
            for no, line in enumerate(fh, start=1):
                if no <= self.header_line:
                    continue
                body = strip_comment(line)
                if body.strip():
                    yield no, body

    def line_of_row(self, row: int) -> int:
        for k, (no, _) in enumerate(self.rows()):
            if k == row:
                return no
        return row + self.header_line + 1

    def cell(self, row: int, column: str) -> str:
        j = self.header.index(column)
        for k, (_, body) in enumerate(self.rows()):
            if k == row:
                cells = body.split(",")
                return cells[j].strip() if j < len(cells) else ""
        return "?"


def unquote(name: str) -> str:
    name = name.strip()
    if len(name) >= 2 and name[0] == name[-1] and name[0] in "\"'":
        name = name[1:-1].strip()
    return name


def strip_comment(line: str) -> str:
    return line.split("#", 1)[0]


def show(val, limit: int = 60) -> str:
    """A value for a one-line message: short, numbers as plain numbers."""
    if isinstance(val, (float, np.floating)):
        text = f"{float(val):.6g}"
    elif isinstance(val, np.integer):
        text = str(int(val))
    else:
        text = repr(val)
    text = text.replace("\n", " ").replace("\r", " ")
    return text if len(text) <= limit else text[: limit - 3] + "..."


def is_gzip(path: Path) -> bool:
    with open(path, "rb") as fh:
        return fh.read(2) == _GZIP_MAGIC


@contextlib.contextmanager
def _open_text(path: Path, compressed: bool):
    raw = gzip.open(path, "rb") if compressed else open(path, "rb")
    with raw, io.TextIOWrapper(raw, encoding="utf-8-sig", newline=None) as fh:
        yield fh


def _head(path: Path, compressed: bool) -> bytes:
    opener = gzip.open if compressed else open
    with opener(path, "rb") as fh:
        return fh.read(HEAD_BYTES)


def _text_size(path: Path, compressed: bool, limit: int) -> int:
    """Bytes of text (decompressed), counted up to ``limit + 1`` without holding them."""
    if not compressed:
        return path.stat().st_size
    n = 0
    with gzip.open(path, "rb") as fh:
        while n <= limit:
            chunk = fh.read(1 << 20)
            if not chunk:
                break
            n += len(chunk)
    return n


def check_table_memory(path: Path, compressed: bool, memory: MemoryCheck, fail) -> None:
    """Refuse a table whose reading would pass the memory budget (a compressed
    file counted decompressed, without decompressing it into memory)."""
    limit = int(budget_bytes()[0] / memory.bytes_per_byte)
    try:
        size = _text_size(path, compressed, limit)
    except (OSError, EOFError) as exc:
        fail(f"{path}: cannot be read ({exc})")
    if compressed and size > limit:
        check_memory((limit + 1) * memory.bytes_per_byte,
                     memory.what(f"more than {format_size(limit)} decompressed"), memory.hint)
    check_memory(memory.bytes_per_byte * size, memory.what(format_size(size)), memory.hint)


def _header_line(path: Path, head: bytes, leading_blank: bool, fail) -> tuple[int, str]:
    """The header's line number and text, from the file's first bytes."""
    if b"\x00" in head:
        fail(f"{path}: not a text file (it holds NUL bytes)")
    text = head.decode("utf-8", errors="replace").lstrip("\ufeff")
    if not text.strip():
        fail(f"{path}: line 1: empty file, expected a header of column names")
    lines = re.split(r"\r\n|\r|\n", text)
    k = next((j for j, ln in enumerate(lines) if ln.strip()), 0) if leading_blank else 0
    first = lines[k]
    if len(lines) == k + 1 and len(head) >= HEAD_BYTES - 4:
        fail(f"{path}: line {k + 1}: no end of line in the first {HEAD_BYTES // 1024} KiB; not a CSV of samples")
    if "\ufffd" in first:
        fail(f"{path}: line {k + 1}: not UTF-8 text")
    if not first.strip():
        fail(f"{path}: line {k + 1}: empty line, expected a header of column names")
    return k + 1, first


def parse_header(path: Path, line_no: int, first: str, strict: bool, fail) -> list[str]:
    """The column names; refuses a header that is not comma separated and, when
    ``strict``, an empty name or a name given twice."""
    if "," not in first:
        for sep, what in ((";", "';'"), ("\t", "tabs")):
            if sep in first:
                fail(f"{path}: line {line_no}: columns are separated by {what}; the contract wants ',' between "
                     "values and '.' as the decimal point (a spreadsheet's regional export?)")
    names = [unquote(c) for c in first.split(",")]
    if strict and any(not n for n in names):
        fail(f"{path}: line {line_no}: empty column name in the header")
    if strict:
        check_unique(path, line_no, names, names, fail)
    return names


def check_unique(path: Path, line_no: int, names: Sequence[str], wanted: Sequence[str], fail) -> None:
    """Refuse a column of ``wanted`` that the header ``names`` holds twice."""
    for n in dict.fromkeys(wanted):
        if names.count(n) > 1:
            fail(f"{path}: line {line_no}: column {n!r} appears more than once")


def _load(path: Path, compressed: bool, skip: int, usecols: list[int] | None) -> np.ndarray:
    with warnings.catch_warnings(), _open_text(path, compressed) as fh:
        warnings.simplefilter("ignore", UserWarning)  # numpy's "input contained no data"
        return np.loadtxt(fh, delimiter=",", skiprows=skip, ndmin=2, comments="#", usecols=usecols,
                          quotechar='"', dtype=float)


def _check_length(table: Table, no: int, body: str, cells: list, fail) -> None:
    header = table.header
    if "\x00" in body:  # past the first block, which the header's reading checks
        fail(f"{table.path}: line {no}: not a text file (it holds NUL bytes)")
    if len(cells) != len(header):
        # a decimal comma splits one value in two: more values than columns, digits either side
        hint = " (a decimal comma?)" if len(cells) > len(header) and re.search(r"\d,\d", body) else ""
        fail(f"{table.path}: line {no}: {len(cells)} values for {len(header)} columns{hint}")


def check_row_lengths(table: Table, fail) -> None:
    """Refuse the first row whose number of values is not the header's (NumPy reading a
    subset of the columns does not see it, and the row's values would shift)."""
    for no, body in table.rows():
        _check_length(table, no, body, body.split(","), fail)


def locate_bad_cell(table: Table, columns: Sequence[str], fail) -> None:
    """Refuse the first row with a wrong number of values, an empty cell or a cell
    that is not a number (among ``columns``)."""
    header = table.header
    idx = [header.index(c) for c in columns]
    for no, body in table.rows():
        cells = body.split(",")
        _check_length(table, no, body, cells, fail)
        for name, j in zip(columns, idx):
            cell = unquote(cells[j])
            if not cell:
                fail(f"{table.path}: line {no}: column {name!r} is empty")
            try:
                float(cell)
            except ValueError:
                fail(f"{table.path}: line {no}: column {name!r}: value {show(cells[j].strip())} is not a number")
    fail(f"{table.path}: could not be read as numbers")


def check_finite(table: Table, fail) -> None:
    bad = ~np.isfinite(table.data)
    if bad.any():
        r, c = (int(v) for v in np.argwhere(bad)[0])
        name = table.columns[c]
        fail(f"{table.path}: line {table.line_of_row(r)}: column {name!r}: value "
             f"{show(table.cell(r, name))} is not finite")


def _start(p: Path, memory: MemoryCheck, allow_gzip: bool, leading_blank: bool, fail) -> tuple[bool, int, str]:
    """Whether ``p`` is compressed, and its header's line number and text (after the memory check)."""
    if not p.exists():
        fail(f"{p}: no such file")
    if p.is_dir():
        fail(f"{p}: is a folder, not a CSV file")
    try:
        compressed = allow_gzip and is_gzip(p)
        check_table_memory(p, compressed, memory, fail)
        return (compressed, *_header_line(p, _head(p, compressed), leading_blank, fail))
    except (OSError, EOFError) as exc:
        fail(f"{p}: cannot be read ({exc})")
    raise AssertionError  # pragma: no cover - fail raises


def read_table(path: str | Path, memory: MemoryCheck,
               select: Callable[[list[str], int], Sequence[str] | None] | None = None,
               strict_header: bool = True, allow_gzip: bool = False, leading_blank: bool = False,
               error: type[InputError] = InputError) -> Table:
    """Read the CSV ``path``: the columns ``select(header, line_no)`` names (it may
    refuse the header; None: every column), or every column without ``select``.

    ``strict_header``: refuse an empty or repeated column name anywhere in the
    header (otherwise only a repeated selected one). ``allow_gzip``: a
    gzip-compressed file is read decompressed. ``leading_blank``: blank lines may
    precede the header."""
    def fail(msg: str):
        raise error(msg)

    p = Path(path)
    compressed, header_line, first = _start(p, memory, allow_gzip, leading_blank, fail)
    header = parse_header(p, header_line, first, strict_header, fail)
    columns = select(header, header_line) if select is not None else None
    wanted = list(header if columns is None else columns)
    check_unique(p, header_line, header, wanted, fail)
    # every column in order: NumPy then checks each row's length itself
    usecols = None if wanted == header else [header.index(c) for c in wanted]
    table = Table(p, header, wanted, np.empty((0, len(wanted))), header_line, compressed)
    try:
        table.data = _load(p, compressed, header_line, usecols)
    except UnicodeDecodeError:
        fail(f"{p}: not UTF-8 text")
    except (OSError, EOFError) as exc:
        fail(f"{p}: cannot be read ({exc})")
    except ValueError:
        locate_bad_cell(table, wanted, fail)
    if table.data.shape[0] == 0:
        fail(f"{p}: no data rows below the header")
    if table.data.shape[1] != len(wanted):
        locate_bad_cell(table, wanted, fail)
    if usecols is not None:
        check_row_lengths(table, fail)
    check_finite(table, fail)
    return table

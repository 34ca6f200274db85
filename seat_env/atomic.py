"""Writing output files whole or not at all.

A regular file (new, or the target a symlink points at) is written to a
temporary file beside it and renamed into place, with the mode the umask gives
a new file (an existing file keeps its own mode). A character device or a FIFO
(``/dev/null``, a terminal, a named pipe) and a process's own descriptors
(``/dev/stdout``, ``/dev/fd/N``, whatever they point at) are written directly,
appending: renaming over them would replace the device with a regular file, or
detach the file a shell redirected stdout to.
"""

from __future__ import annotations

import json
import os
import re
import stat
import sys
import tempfile
import threading
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

from .errors import InputError

_UMASK_LOCK = threading.Lock()


def current_umask() -> int:
    """The process umask (read without leaving it changed)."""
    with _UMASK_LOCK:
        mask = os.umask(0o022)
        os.umask(mask)
    return mask


def is_stream(path: str | os.PathLike) -> bool:
    """True for a path that names (through links) a character device, a FIFO or a socket."""
    try:
        mode = os.stat(path).st_mode
    except OSError:
        return False
    return stat.S_ISCHR(mode) or stat.S_ISFIFO(mode) or stat.S_ISSOCK(mode)


_OWN_FD = re.compile(r"^/(dev/(stdout|stderr|fd/\d+)|proc/(self|\d+)/fd/\d+)$")


def is_direct(path: str | os.PathLike) -> bool:
    """True for a target written in place: a device, FIFO or socket, or one of this
    process's descriptors (``/dev/stdout``...)."""
    return is_stream(path) or bool(_OWN_FD.match(os.path.abspath(os.fspath(path))))


def resolve_target(path: str | os.PathLike) -> Path:
    """The file a write to ``path`` replaces: ``path`` itself, or the end of its symlink chain."""
    p = Path(path)
    return Path(os.path.realpath(p)) if p.is_symlink() else p


def check_target(path: str | os.PathLike | None, option: str, folder: bool = False) -> Path | None:
    """Refuse an output target before any work: ``path`` (a file, or with ``folder``
    a folder) must be creatable in its nearest existing folder, or be a writable
    device or FIFO. Returns the path."""
    if path is None:
        return None
    p = Path(path)
    if folder and p.exists() and not p.is_dir():
        raise InputError(f"{path}: {option} exists and is not a folder")
    if not folder and p.is_dir():
        raise InputError(f"{path}: {option} names a folder, not a file")
    if not folder and is_direct(p):
        if not os.access(p, os.W_OK):
            raise InputError(f"{path}: {option}: not writable")
        return p
    target = p if folder else resolve_target(p)
    anc = target if folder else (target.parent if str(target.parent) else Path("."))
    while not anc.exists() and anc != anc.parent:
        anc = anc.parent
    if not anc.is_dir():
        raise InputError(f"{path}: {option}: {anc} is not a folder")
    try:  # a real probe: permissions alone do not tell (root, read-only mounts, /proc)
        fd, probe = tempfile.mkstemp(dir=anc, prefix=".seat-env-probe.")
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise InputError(f"{path}: {option}: cannot write in {anc} ({exc.strerror})") from None
    return p


def check_apart(outputs: Mapping[str, str | os.PathLike | None], inputs: Sequence[str | os.PathLike | None]) -> None:
    """Refuse, before any work, an output (``{option: path}``) that is one of the ``inputs``
    (files or folders), lies inside an input folder, or is another output: a write must
    never replace or add to what the command reads."""
    ins = [Path(os.path.realpath(p)) for p in inputs if p is not None and Path(p).exists()]
    seen: dict[Path, str] = {}
    for option, path in outputs.items():
        if path is None or is_direct(path):
            continue
        target = Path(os.path.realpath(path))
        for i in ins:
            if target == i:
                raise InputError(f"{path}: {option} would replace the input {i}")
            if i.is_dir() and i in target.parents:
                raise InputError(f"{path}: {option} would write into the input folder {i}")
        if target in seen:
            raise InputError(f"{path}: {option} and {seen[target]} name the same file")
        seen[target] = option


def temp_beside(final: Path, mode: int | None = None) -> tuple[int, str]:
    """A new temporary file in ``final``'s folder, with ``mode`` (default: what the
    umask gives a new file; an existing ``final`` lends its own mode)."""
    fd, tmp = tempfile.mkstemp(dir=final.parent, prefix=f".{final.name}.", suffix=".tmp")
    if mode is None:
        try:
            mode = stat.S_IMODE(os.stat(final).st_mode)
        except OSError:
            mode = 0o666 & ~current_umask()
    os.fchmod(fd, mode)
    return fd, tmp


def atomic_write(path: str | os.PathLike, write: Callable[[Any], Any], binary: bool = False) -> None:
    """Call ``write(fh)`` on a temporary file beside ``path``'s target, then rename it
    into place; a device or FIFO is written directly."""
    path = Path(path)
    if is_direct(path):
        for std in (sys.stdout, sys.stderr):  # what this process printed comes first
            std.flush()
        with open(path, "ab" if binary else "a") as fh:
            write(fh)
        return
    final = resolve_target(path)
    if not str(final.parent):
        final = Path(".") / final
    final.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = temp_beside(final)
    try:
        with os.fdopen(fd, "wb" if binary else "w") as fh:
            write(fh)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, final)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def write_json(path: str | os.PathLike, data: Any) -> None:
    atomic_write(path, lambda fh: (json.dump(data, fh, indent=2), fh.write("\n")))


def write_text(path: str | os.PathLike, text: str) -> None:
    atomic_write(path, lambda fh: fh.write(text))

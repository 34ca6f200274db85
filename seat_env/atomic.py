"""Writing output files whole or not at all (a temporary file renamed into place)."""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Any, Callable

from .errors import InputError


def check_target(path: str | os.PathLike | None, option: str, folder: bool = False) -> Path | None:
    """Refuse an output target before any work: ``path`` (a file, or with ``folder``
    a folder) must be creatable in its nearest existing folder. Returns the path."""
    if path is None:
        return None
    p = Path(path)
    if folder and p.exists() and not p.is_dir():
        raise InputError(f"{path}: {option} exists and is not a folder")
    if not folder and p.is_dir():
        raise InputError(f"{path}: {option} names a folder, not a file")
    anc = p if folder else (p.parent if str(p.parent) else Path("."))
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


def atomic_write(path: str | os.PathLike, write: Callable[[Any], Any], binary: bool = False) -> None:
    """Call ``write(fh)`` on a temporary file beside ``path``, then rename it to ``path``."""
    path = Path(path)
    parent = path.parent if str(path.parent) else Path(".")
    parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb" if binary else "w") as fh:
            write(fh)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def write_json(path: str | os.PathLike, data: Any) -> None:
    atomic_write(path, lambda fh: (json.dump(data, fh, indent=2), fh.write("\n")))

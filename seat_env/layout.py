"""Declared memory layouts: the named slots of the kernel's flat float64 vectors.

The jitted code keeps each per-plant quantity in a flat float64 vector: a
plant's parameters (:data:`seat_env.plant.kernel.PARAM`), its state
(:data:`~seat_env.plant.kernel.STATE`), the columns of a recorded trajectory,
the observation (:data:`seat_env.sensors.OBS`), the env's workspace
(:data:`seat_env.simulate.workspace.WORKSPACE`)... Each vector is declared once,
as a :class:`Layout`, and its slots are read by name::

    STATE = Layout("plant state", ("x", "relative displacement q_1 - q_s, m"), ...)
    S[STATE.x]

To numba a layout is a module: jitted code reads ``STATE.x`` as a compile-time
integer, exactly as it reads a module-level constant (it indexes a tuple
statically and compiles to the same machine code as a literal offset).
"""

from __future__ import annotations

import keyword
import types
from typing import Sequence, Union

#: A slot: ``(name, meaning)`` for one float, ``(name, size, meaning)`` for a block.
SlotSpec = Union[tuple[str, str], tuple[str, int, str]]


class Layout(types.ModuleType):
    """The slots of one flat vector, in declaration order.

    Attributes: each slot's name is its offset; a block of ``size > 1`` also has
    ``<name>_end`` (one past its last slot); ``size`` is the number of declared
    slots; ``tail`` (when declared) names a variable-length run that starts at
    ``size`` and fills the rest of the vector."""

    def __init__(self, title: str, *slots: SlotSpec, tail: tuple[str, str] | None = None):
        super().__init__(f"layout:{title}")
        self.title = title
        names: list[str] = []
        meanings: dict[str, str] = {}
        widths: dict[str, int] = {}
        offset = 0
        for spec in slots:
            name, size, meaning = _parse(spec)
            self._define(name, offset, names)
            if size > 1:
                self._define(f"{name}_end", offset + size, [])
            names.append(name)
            meanings[name] = meaning
            widths[name] = size
            offset += size
        self.size = offset
        self.tail_name = None
        if tail is not None:
            name, meaning = tail
            self._define(name, offset, names)
            self.tail_name = name
            meanings[name] = meaning
        self.names: tuple[str, ...] = tuple(names)
        self.meanings = meanings
        self.widths = widths
        self.__doc__ = self.describe()

    def _define(self, name: str, offset: int, taken: Sequence[str]) -> None:
        if not (name.isidentifier() and not keyword.iskeyword(name) and not name.startswith("_")):
            raise ValueError(f"layout {self.title!r}: slot name {name!r} is not a public identifier")
        if name in taken or name in _RESERVED or hasattr(self, name):
            raise ValueError(f"layout {self.title!r}: slot name {name!r} is taken")
        setattr(self, name, offset)

    def slice(self, name: str) -> slice:
        """The slots of ``name`` (a block, a single slot or the tail) as a slice."""
        start = getattr(self, name)
        if name == self.tail_name:
            return slice(start, None)
        return slice(start, start + self.widths[name])

    def extended(self, title: str, *slots: SlotSpec) -> "Layout":
        """A new layout: this one's slots, then ``slots`` (this one's tail is dropped)."""
        mine = tuple((n, self.widths[n], self.meanings[n]) for n in self.names)
        return Layout(title, *mine, *slots)

    def describe(self) -> str:
        """A table of the slots: offset, size and meaning."""
        rows = [f"{self.title}: {self.size} slots" + (f" and a tail ({self.tail_name})" if self.tail_name else "")]
        for name in self.names:
            width = self.widths[name]
            first = getattr(self, name)
            where = f"{first}" if width == 1 else f"{first}-{first + width - 1}"
            rows.append(f"  {where:>7}  {name:<22} {self.meanings[name]}")
        if self.tail_name:
            rows.append(f"  {str(self.size) + '-':>7}  {self.tail_name:<22} {self.meanings[self.tail_name]}")
        return "\n".join(rows)

    def __repr__(self) -> str:
        return f"<Layout {self.title!r}: {self.size} slots>"


_RESERVED = frozenset(dir(Layout)) | {"title", "size", "tail_name", "names", "meanings", "widths"}


def _parse(spec: SlotSpec) -> tuple[str, int, str]:
    if len(spec) == 2:
        name, meaning = spec
        size = 1
    elif len(spec) == 3:
        name, size, meaning = spec
    else:
        raise ValueError(f"a slot is (name, meaning) or (name, size, meaning), got {spec!r}")
    if not (isinstance(size, int) and size >= 1):
        raise ValueError(f"slot {name!r}: size must be a positive integer, got {size!r}")
    return name, size, meaning

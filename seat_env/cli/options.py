"""Argument types and the option groups several commands share.

Types refuse a bad value in argparse's one-line usage error. The groups:
``--plant`` with ``--effect`` / ``--allow-out-of-range``, ``--seeds``,
``--duration``, the ``--json`` / ``--plot`` outputs and ``--quiet``; and the
helpers that turn them into library objects (an augmented plant, a memory
check of a command's runs).
"""

from __future__ import annotations

import argparse
from typing import Callable, Sequence

from ..errors import InputError

# ----------------------------------------------------------------------------- types


def floats(text: str) -> list[float]:
    try:
        vals = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers, got {text!r}") from None
    if not vals:
        raise argparse.ArgumentTypeError("expected at least one number")
    return vals


def _number(text: str, ok: Callable[[float], bool], what: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not (ok(v) and v not in (float("inf"), float("-inf"))):
        raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}")
    return v


def positive(text: str) -> float:
    return _number(text, lambda v: v > 0, "a positive number")


def non_negative(text: str) -> float:
    return _number(text, lambda v: v >= 0, "a number >= 0")


def check_u_in_range(u: float | None, params) -> None:
    """``--u`` (a constant voltage) inside the plant's driver range, or a one-line refusal."""
    if u is not None and not params.u_min <= u <= params.u_max:
        raise InputError(f"--u {u:g} V is outside the plant's driver range {params.u_min:g}-{params.u_max:g} V")


def finite(text: str) -> float:
    return _number(text, lambda v: v == v, "a finite number")


def seed(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 0, got {text!r}") from None
    if not 0 <= v < 2 ** 63:
        raise argparse.ArgumentTypeError(f"expected a seed between 0 and 2**63 - 1, got {text!r}")
    return v


def seeds(text: str) -> list[int]:
    out: list[int] = []
    try:
        for part in text.split(","):
            part = part.strip()
            if "-" in part[1:]:
                a, b = part.split("-", 1)
                out.extend(range(int(a), int(b) + 1))
            elif part:
                out.append(int(part))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected seeds like 1,2,5-9, got {text!r}") from None
    if not out:
        raise argparse.ArgumentTypeError("expected at least one seed")
    if any(not 0 <= s < 2 ** 63 for s in out):
        raise argparse.ArgumentTypeError(f"seeds must be between 0 and 2**63 - 1, got {text!r}")
    return out


def whole(minimum: int, maximum: int = 2 ** 63) -> Callable[[str], int]:
    """A type: a whole number in [``minimum``, ``maximum``)."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
        if not minimum <= value < maximum:
            raise argparse.ArgumentTypeError(f"expected a whole number from {minimum} to {maximum - 1}, got {text!r}")
        return value

    return parse


def split_list(text: str | None, sep: str) -> list[str]:
    """``"a, b,,c"`` -> ``["a", "b", "c"]``."""
    return [t.strip() for t in (text or "").split(sep) if t.strip()]


# ----------------------------------------------------------------------------- groups

EFFECT_METAVAR = "NAME:key=value,..."
OUT_OF_RANGE_HELP = "accept effect values outside the catalogue's documented ranges"


def add_plant(p: argparse.ArgumentParser, help: str | None = "plant preset or YAML (default: paper)",
              effect_help: str | None = None, effects: bool = True) -> None:
    """``--plant`` (default ``paper``) and, with ``effects``, ``--effect`` (repeatable)
    and ``--allow-out-of-range``."""
    p.add_argument("--plant", default="paper", help=help)
    if effects:
        p.add_argument("--effect", action="append", metavar=EFFECT_METAVAR, help=effect_help)
        p.add_argument("--allow-out-of-range", action="store_true", help=OUT_OF_RANGE_HELP)


def add_seeds(p: argparse.ArgumentParser, help: str = "excitation seeds, e.g. 101-105") -> None:
    p.add_argument("--seeds", type=seeds, help=help)


def add_duration(p: argparse.ArgumentParser, help: str, default: float | None = None,
                 required: bool = False, metavar: str | None = None) -> None:
    p.add_argument("--duration", type=positive, default=default, required=required, metavar=metavar, help=help)


def add_json(p: argparse.ArgumentParser, help: str | None = None) -> None:
    p.add_argument("--json", metavar="OUT", help=help)


def add_plot(p: argparse.ArgumentParser, help: str) -> None:
    p.add_argument("--plot", metavar="OUT.png", help=help)


def add_quiet(p: argparse.ArgumentParser, help: str = "no progress lines") -> None:
    p.add_argument("--quiet", action="store_true", help=help)


# ----------------------------------------------------------------------------- from options to objects


def effects_from(items: Sequence[str] | None) -> dict[str, dict[str, float]]:
    """The ``--effect`` specs as ``{name: {key: value}}``; an effect given twice is refused."""
    from ..plant.effects import parse_effect_spec

    effects: dict[str, dict[str, float]] = {}
    for item in items or []:
        name, values = parse_effect_spec(item)
        if name in effects:
            raise InputError(f"--effect {name!r} given twice")
        effects[name] = values
    return effects


def plant_from(name: str, effects: dict | None = None, allow_out_of_range: bool = False):
    """The plant ``name`` (preset or file) with ``effects`` switched on, ranges checked."""
    from ..plant.effects import apply_effects
    from ..presets import check_effect_ranges, load_params

    params = apply_effects(load_params(name, allow_out_of_range=allow_out_of_range), effects)
    check_effect_ranges(params, "--effect", allow_out_of_range)
    return params


def check_samples(n_samples: float, what: str, hint: str) -> None:
    """Refuse a command whose runs hold more samples than the memory budget allows."""
    from ..memory import RUN_BYTES_PER_SAMPLE, check_memory

    check_memory(n_samples * RUN_BYTES_PER_SAMPLE, what, hint)

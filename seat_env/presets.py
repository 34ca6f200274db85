"""Plant files: presets by name (``paper``, ``passive``), YAML files, saving.

A plant file is a flat YAML mapping of every nominal key of
:class:`~seat_env.params.PlantParams` (spec ``plant-model.md``), plus any effect
field that is on; it is never filled with defaults. Effect values must lie within
the catalogue's documented ranges (:data:`seat_env.plant.effects.EFFECTS`) unless
``allow_out_of_range``.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Mapping

from .atomic import write_text
from .config import config_path, read_yaml
from .errors import InputError
from .params import FIELD_NAMES, NOMINAL_KEYS, PlantParams
from .plant.effects import EFFECTS


def preset_path(name: str) -> Path:
    """Path of a named plant preset (``paper``, ``passive``) or of a YAML file."""
    return config_path("plant", str(name))


def params_from_mapping(data: Mapping[str, Any], source: str = "<mapping>", complete: bool = True,
                        allow_out_of_range: bool = False) -> PlantParams:
    """Plant parameters from a flat mapping of spec keys (a plant file's content).

    With ``complete`` every nominal key (:data:`NOMINAL_KEYS`) must be there: a plant
    file is never filled with defaults. Effect fields are optional; an effect's
    value must lie within the catalogue's documented range
    (:data:`seat_env.plant.effects.EFFECTS`) unless ``allow_out_of_range``."""
    if not isinstance(data, Mapping):
        raise InputError(f"{source}: expected a flat mapping of plant parameters, got {type(data).__name__}")
    unknown = sorted(set(map(str, data)) - FIELD_NAMES)
    if unknown:
        shown = ", ".join(k if k.isidentifier() else repr(k) for k in unknown[:5])
        raise InputError(f"{source}: unknown plant parameter(s): {shown[:300]}")
    if complete:
        missing = [k for k in NOMINAL_KEYS if k not in data]
        if missing:
            raise InputError(f"{source}: missing plant parameter(s) {', '.join(missing)} (a plant file holds "
                             f"all {len(NOMINAL_KEYS)} spec keys, as configs/plant/paper.yaml does)")
    try:
        params = PlantParams(**{str(k): v for k, v in data.items()})
    except InputError as exc:
        raise InputError(f"{source}: {exc}") from None
    check_effect_ranges(params, source, allow_out_of_range)
    return params


def check_effect_ranges(params: PlantParams, source: str = "plant", allow_out_of_range: bool = False) -> None:
    """Refuse an effect value (one that differs from the off default) outside the
    catalogue's documented range, unless ``allow_out_of_range``."""
    if allow_out_of_range:
        return
    off = PlantParams()
    for effect in EFFECTS.values():
        for p in effect.params:
            value = getattr(params, p.key)
            if value != getattr(off, p.key) and not p.low <= value <= p.high:
                raise InputError(f"{source}: effect {effect.name!r}: {p.key} = {value:.6g} {p.unit} is outside "
                                 f"its documented range {p.low:g}-{p.high:g} {p.unit} "
                                 "(allow_out_of_range / --allow-out-of-range accepts it)")


def load_params(name_or_path: str | Path = "paper", allow_out_of_range: bool = False) -> PlantParams:
    """Load a preset by name (``paper``, ``passive``) or a YAML file holding every spec key."""
    path = preset_path(str(name_or_path))
    data = read_yaml(path)
    if data is None:
        raise InputError(f"{path}: empty plant file (a plant file holds all {len(NOMINAL_KEYS)} spec keys, "
                         "as configs/plant/paper.yaml does)")
    return params_from_mapping(data, str(path), allow_out_of_range=allow_out_of_range)


def save_params(params: PlantParams, path: str | Path, header: str = "") -> None:
    """Write the nominal keys (and any effect that is on) as a flat YAML mapping."""
    default = PlantParams()
    lines = [f"# {line}" for line in header.splitlines()] if header else []
    for key, value in params.to_dict().items():
        if key in NOMINAL_KEYS or value != getattr(default, key):
            lines.append(f"{key}: {yaml_float(value)}")
    write_text(path, "\n".join(lines) + "\n")


def yaml_float(value: float) -> str:
    """A float as YAML reads it back bit for bit (``repr``; infinities as ``.inf``)."""
    if math.isinf(value):
        return ".inf" if value > 0 else "-.inf"
    return repr(float(value))

"""Finding and reading the project's YAML configs (``configs/<kind>/<name>.yaml``).

They ship inside the package (``seat_env/configs``) and are read from the
checkout's ``configs/`` when running from source.
"""

from __future__ import annotations

import math
import re

from pathlib import Path
from typing import Any

from .errors import InputError

_ROOTS = (Path(__file__).resolve().parent / "configs", Path(__file__).resolve().parent.parent / "configs")


def is_number(value: Any) -> bool:
    """A real, finite number (not a bool, not an integer beyond any float): what every numeric
    setting of a config, a sidecar or a policy's metadata must be."""
    try:
        return not isinstance(value, bool) and isinstance(value, (int, float)) and math.isfinite(value)
    except OverflowError:
        return False


def is_whole(value: Any, low: int = 0) -> bool:
    """A whole number (an ``int``, not a bool) of at least ``low``."""
    return not isinstance(value, bool) and isinstance(value, int) and value >= low


def config_dirs(kind: str) -> list[Path]:
    return [r / kind for r in _ROOTS if (r / kind).is_dir()]


def config_path(kind: str, name: str) -> Path:
    """A named config of ``kind`` (``plant``, ``env``, ``train``, ``paper``...) or a YAML path."""
    candidate = Path(name)
    if candidate.suffix in (".yaml", ".yml"):
        if not candidate.is_file():
            raise InputError(f"{name}: config file not found")
        return candidate
    for d in config_dirs(kind):
        p = d / f"{name}.yaml"
        if p.is_file():
            return p
    known = sorted({p.stem for d in config_dirs(kind) for p in d.glob("*.yaml")})
    raise InputError(f"{name}: no such {kind} config (known: {', '.join(known) or 'none'})")


#: YAML 1.2's numbers (core schema), in place of PyYAML's YAML 1.1 rules: ``2.682e5`` and ``5e4``
#: are floats (YAML 1.1: strings); ``1:30``, ``449_9`` and ``0x1C2`` are strings, refused where a
#: number is wanted (YAML 1.1: 90, 4499 and 450); ``012`` is twelve (YAML 1.1: ten).
_INT_12 = r"^[-+]?[0-9]+$"
_FLOAT_12 = r"^(?:[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$"
_INT_TAG, _FLOAT_TAG = "tag:yaml.org,2002:int", "tag:yaml.org,2002:float"


def _unique_key_loader():
    """PyYAML's SafeLoader, refusing a mapping that holds a key twice (the plain
    loader keeps the last one silently), with YAML 1.2's numbers (:data:`_INT_12`)."""
    import re

    import yaml

    class UniqueKeyLoader(yaml.SafeLoader):
        def construct_mapping(self, node, deep=False):
            seen: dict[Any, Any] = {}
            for key_node, _ in node.value:
                key = self.construct_object(key_node, deep=deep)
                try:
                    first = seen.setdefault(key, key_node)
                except TypeError:
                    continue  # an unhashable key: the base class reports it
                if first is not key_node:
                    raise yaml.constructor.ConstructorError(
                        None, None, f"line {key_node.start_mark.line + 1}: key {key!r} appears twice "
                                    f"(first at line {first.start_mark.line + 1})", key_node.start_mark)
            return super().construct_mapping(node, deep=deep)

        def construct_yaml_int(self, node):
            return int(self.construct_scalar(node))      # decimal: no octal, no separators

    UniqueKeyLoader.yaml_implicit_resolvers = {
        first: [(tag, rx) for tag, rx in rules if tag not in (_INT_TAG, _FLOAT_TAG)]
        for first, rules in yaml.SafeLoader.yaml_implicit_resolvers.items()}
    UniqueKeyLoader.add_constructor(_INT_TAG, UniqueKeyLoader.construct_yaml_int)
    UniqueKeyLoader.add_implicit_resolver(_INT_TAG, re.compile(_INT_12), list("-+0123456789"))
    UniqueKeyLoader.add_implicit_resolver(_FLOAT_TAG, re.compile(_FLOAT_12), list("-+0123456789."))
    return UniqueKeyLoader


def read_yaml(path: Path) -> Any:
    """A YAML file's content (safe loading: data, never code); a key given twice,
    invalid YAML or an unreadable file is one line naming the file."""
    import yaml

    try:
        text = Path(path).read_text(encoding="utf-8-sig")
    except UnicodeDecodeError:
        raise InputError(f"{path}: not a UTF-8 text file") from None
    except OSError as exc:
        raise InputError(f"{path}: cannot be read ({exc.strerror})") from None
    try:
        return yaml.load(text, Loader=_unique_key_loader())
    except yaml.MarkedYAMLError as exc:
        where = f"line {exc.problem_mark.line + 1}: " if exc.problem_mark is not None else ""
        problem = exc.problem or str(exc).splitlines()[0]
        if problem.startswith("line "):
            raise InputError(f"{path}: {problem}") from None
        raise InputError(f"{path}: {where}not valid YAML ({problem})") from None
    except (yaml.YAMLError, RecursionError, ValueError, OverflowError) as exc:
        raise InputError(f"{path}: not valid YAML ({str(exc).splitlines()[0] if str(exc) else type(exc).__name__})") from None


def load_config(kind: str, name: str) -> Any:
    return read_yaml(config_path(kind, name))


_EXPONENT_NUMBER = re.compile(r"[+-]?(\d+\.?\d*|\.\d+)[eE][+-]?\d+")


def parse_overrides(items: list[str] | None) -> dict[str, Any]:
    """``key=value`` command-line overrides; values parsed as YAML scalars (``a.b=1`` nests)."""
    import yaml

    out: dict[str, Any] = {}
    for item in items or []:
        key, eq, raw = item.partition("=")
        if not eq or not key.strip():
            raise InputError(f"override {item!r}: expected key=value")
        try:
            value = yaml.safe_load(raw)
        except yaml.YAMLError:
            raise InputError(f"override {item!r}: value is not a YAML scalar") from None
        if isinstance(value, str) and _EXPONENT_NUMBER.fullmatch(value.strip()):
            value = float(value)  # YAML 1.1 reads 1e-4 (no dot) as a string
        node = out
        parts = key.strip().split(".")
        for part in parts[:-1]:
            node = node.setdefault(part, {})
        node[parts[-1]] = value
    return out


def merge(base: dict[str, Any], over: dict[str, Any]) -> dict[str, Any]:
    out = dict(base)
    for k, v in over.items():
        out[k] = merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out

"""JSON Schemas (draft 2020-12) of the files seat-env reads and writes.

One schema per format, shipped with the package (``seat_env/schemas/NAME.schema.json``)
and explained, for users, on its page of the docs (``docs/formats/``):

- ``run-sidecar``: a measured run's ``NAME.json``;
- ``plant-file``: a plant file's mapping, once its YAML is read;
- ``sensors-file``: a sensors file's mapping (``seat-env/sensors/1``), once its YAML is read;
- ``diagnosis``: ``seat-env diagnose --json`` (``seat-env/diagnosis/2``);
- ``policy-contract``: ``policy.json`` of ``seat-env export-policy``;
- ``sweep-results``: ``results.json`` of ``seat-env sweep``;
- ``benchmark-paper``, ``benchmark-controllers``, ``benchmark-robustness``,
  ``benchmark-diagnosis``: the ``--json`` of ``seat-env benchmark paper``,
  ``controllers``, ``robustness`` and ``diagnosis`` (``seat-env/benchmark-diagnosis/1``);
- ``bench-speed``, ``bench-accuracy``: the ``--json`` of ``seat-env benchmark speed``
  and ``benchmark accuracy``;
- ``evaluate``: ``seat-env evaluate --json``.

Reading a schema needs nothing beyond the standard library; :func:`validate`
needs the ``jsonschema`` package (``pip install jsonschema``).
"""

from __future__ import annotations

import json
from importlib import resources
from typing import Any

from ..errors import InputError

SUFFIX = ".schema.json"


def names() -> list[str]:
    """The names of the shipped schemas, sorted."""
    return sorted(p.name[: -len(SUFFIX)] for p in resources.files(__name__).iterdir()
                  if p.name.endswith(SUFFIX))


def load(name: str) -> dict[str, Any]:
    """The schema ``name`` (see :func:`names`) as a dict."""
    known = names()
    if name not in known:
        raise InputError(f"no schema named {name!r} (known: {', '.join(known)})")
    return json.loads(resources.files(__name__).joinpath(name + SUFFIX).read_text(encoding="utf-8"))


def validate(document: Any, name: str) -> None:
    """Raise :class:`~seat_env.errors.InputError` naming the first place where
    ``document`` breaks the schema ``name``; needs ``jsonschema``."""
    try:
        import jsonschema
    except ImportError:
        raise InputError("seat_env.schemas.validate needs the jsonschema package (pip install jsonschema)") from None
    validator = jsonschema.Draft202012Validator(load(name))
    error = jsonschema.exceptions.best_match(validator.iter_errors(document))
    if error is not None:
        where = "/".join(str(p) for p in error.absolute_path) or "(top level)"
        raise InputError(f"{name}: at {where}: {error.message[:300]}")

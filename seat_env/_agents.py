"""Where the agents live. The repository's ``agents/`` folder is the package
``agents`` in a source checkout (and an editable install); a wheel installs the
same folder as ``seat_env.agents``, so that seat-env never claims the generic
top-level name ``agents`` in a user's environment. Code outside ``agents/``
imports its modules through :func:`agents_module`.
"""

from __future__ import annotations

import importlib
from pathlib import Path
from types import ModuleType

#: The import name of the agents package in this installation.
AGENTS_PACKAGE = "seat_env.agents" if (Path(__file__).resolve().parent / "agents" / "__init__.py").is_file() \
    else "agents"


def agents_module(name: str = "") -> ModuleType:
    """The agents package (``name`` empty) or one of its modules, e.g. ``"train"``."""
    return importlib.import_module(f"{AGENTS_PACKAGE}.{name}" if name else AGENTS_PACKAGE)

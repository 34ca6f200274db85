"""Memory budget: every command estimates what it will allocate before it
allocates, and refuses past the budget in one line naming what would help.

The budget is half the memory the system reports available
(``MemAvailable``), or ``SEAT_ENV_MEMORY_BUDGET`` (bytes, or a size such as
``800M`` or ``4G``) when that is set.
"""

from __future__ import annotations

import os

from .errors import InputError

BUDGET_ENV = "SEAT_ENV_MEMORY_BUDGET"
BUDGET_FRACTION = 0.5
_UNITS = {"": 1, "K": 1 << 10, "M": 1 << 20, "G": 1 << 30, "T": 1 << 40}


def available_bytes() -> int:
    """Memory the system can hand out now, bytes (``MemAvailable``, else free pages)."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return 1 << 62


def parse_size(text: str) -> int:
    """``123``, ``800M``, ``4G``, ``1.5GB`` -> bytes."""
    t = text.strip().upper().removesuffix("B").removesuffix("I")
    unit = t[-1:] if t[-1:] in _UNITS and t[-1:] else ""
    try:
        value = float(t[: len(t) - len(unit)])
    except ValueError:
        raise InputError(f"{BUDGET_ENV}={text!r}: expected a size such as 800M or 4G") from None
    if not value > 0:
        raise InputError(f"{BUDGET_ENV}={text!r}: the budget must be positive")
    return int(value * _UNITS[unit])


def budget_bytes() -> tuple[int, str]:
    """The budget in bytes and where it comes from (for messages)."""
    env = os.environ.get(BUDGET_ENV)
    if env:
        return parse_size(env), f"{BUDGET_ENV}={env}"
    return int(BUDGET_FRACTION * available_bytes()), (
        f"half the available memory; set {BUDGET_ENV} to change it")


def format_size(n: float) -> str:
    for unit, scale in (("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if n >= scale:
            return f"{n / scale:.3g} {unit}"
    return f"{n:.0f} B"


def check_memory(need_bytes: float, what: str, hint: str) -> None:
    """Refuse ``what`` if it needs more than the budget; ``hint`` names the option that helps."""
    budget, source = budget_bytes()
    if need_bytes > budget:
        raise InputError(f"{what} needs about {format_size(need_bytes)} of memory, more than the budget "
                         f"of {format_size(budget)} ({source}): {hint}")

#: Peak bytes per sample of simulating, replaying and writing one run (measured 150-270).
RUN_BYTES_PER_SAMPLE = 400

#: Peak bytes per sub-env and sample of the native vector env (its excitations and
#: a reset of every sub-env at once; measured 66).
VECTOR_BYTES_PER_SAMPLE = 100
#: Peak bytes per measured sample of ``seat-env diagnose``, per process (the
#: worked example: 390 MB for 360,000 samples with 2 fit workers, ~360 per sample
#: and process).
DIAGNOSE_BYTES_PER_SAMPLE = 500

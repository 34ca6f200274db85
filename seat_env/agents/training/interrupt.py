"""Stopping a training run cleanly on Ctrl-C or SIGTERM.

While a :class:`StopOnSignal` is active, the first SIGINT or SIGTERM only asks
the run to stop at its next step (the trainer then saves ``interrupted.zip``);
a second one interrupts at once.
"""

from __future__ import annotations

import signal
import threading
from typing import Any

#: Exit codes of an interrupted run (128 + signal number, as a shell reports them).
SIGNAL_EXIT = {"SIGINT": 130, "SIGTERM": 143}


class StopOnSignal:
    """While active (a ``with`` block in the main thread), SIGINT and SIGTERM ask the
    training to stop at its next step (``signal`` holds the name); a second signal
    interrupts at once."""

    def __init__(self):
        self.signal: str | None = None
        self._old: dict[int, Any] = {}

    def __enter__(self):
        if threading.current_thread() is threading.main_thread():
            for sig in (signal.SIGINT, signal.SIGTERM):
                self._old[sig] = signal.signal(sig, self._handle)
        return self

    def _handle(self, signum, frame):
        if self.signal is not None:
            self.__exit__()
            raise KeyboardInterrupt
        self.signal = signal.Signals(signum).name

    def __exit__(self, *exc):
        for sig, old in self._old.items():
            signal.signal(sig, old)
        self._old = {}


def exit_code(signal_name: str) -> int:
    """The exit code of a run stopped by ``signal_name``."""
    return SIGNAL_EXIT.get(signal_name, 130)

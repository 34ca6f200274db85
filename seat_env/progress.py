"""Progress of a long job, for people and for logs.

On a terminal, a tqdm bar. Anywhere else (a redirect, a pipe, CI, ``nohup``) a
few plain lines at coarse steps: one at the start, one each time another tenth
of the work is done, one at the end; never a carriage return. With
``enabled=False`` (a command's ``--quiet``) nothing at all. This is what pip and
Stable-Baselines3 do: a bar only where a bar can be drawn.

    with Progress(total=600, desc="calibrate", unit="eval") as bar:
        for ...:
            bar.update(1)
            bar.note(f"best cost {best:.3f}")

:class:`Progress` has tqdm's ``n``, ``update`` and ``close``, so it stands
wherever a tqdm bar did (``update`` is a plain callable for workers' ticks).
"""

from __future__ import annotations

import os
import sys
import time
from typing import Any, TextIO

#: Plain lines (not a terminal): one each time another this much of the total is done.
LINE_STEP = 0.1


def is_terminal(stream: TextIO) -> bool:
    """Whether ``stream`` is an interactive terminal where a bar can be drawn (a terminal
    that reports no width, as some CI runners' do, gets plain lines)."""
    try:
        if not stream.isatty():
            return False
    except (AttributeError, ValueError):  # no isatty, or a closed stream
        return False
    try:
        return os.get_terminal_size(stream.fileno()).columns > 0
    except (AttributeError, ValueError, OSError):  # a terminal-like stream without a file descriptor
        return True


class Progress:
    """``total`` units of work called ``unit``, reported on ``stream`` (default stderr).

    ``mode`` is ``"bar"`` (a terminal), ``"lines"`` (anything else) or ``"off"``
    (``enabled=False``). ``lazy``: show nothing before the first :meth:`update`
    (for a job that may still refuse its input). ``bar_options`` go to tqdm
    (``mininterval``, ``leave``, ``smoothing``...) and matter only for the bar."""

    def __init__(self, total: float, desc: str, unit: str = "it", *, enabled: bool = True,
                 stream: TextIO | None = None, lazy: bool = False, **bar_options: Any):
        self.total = max(total, 0)
        self.desc, self.unit = desc, unit
        self.stream = sys.stderr if stream is None else stream
        self.mode = "off" if not enabled else ("bar" if is_terminal(self.stream) else "lines")
        self.n = 0
        self._note = ""
        self._bar = None
        self._bar_options = bar_options
        self._started = self._closed = False
        self._t0 = time.monotonic()
        self._next_step = 1
        if not lazy:
            self._start()

    def _start(self) -> None:
        self._started = True
        self._t0 = time.monotonic()
        if self.mode == "bar":
            from tqdm import tqdm

            self._bar = tqdm(total=self.total, desc=self.desc, unit=self.unit, file=self.stream,
                             **self._bar_options)
        elif self.mode == "lines":
            self._line(f"start, {_count(self.total)} {self.unit}")

    def update(self, k: float = 1) -> None:
        """``k`` more units done."""
        if not k:
            return
        if not self._started:
            self._start()
        self.n += k
        if self._bar is not None:
            self._bar.update(k)
        elif self.mode == "lines" and self.total > 0:
            step = int(min(self.n / self.total, 1.0) / LINE_STEP + 1e-9)
            if step >= self._next_step and self.n < self.total:
                self._next_step = step + 1
                self._line(f"{100 * step * LINE_STEP:.0f}% ({_count(self.n)} of {_count(self.total)} {self.unit}, "
                           f"{_clock(time.monotonic() - self._t0)})")

    def note(self, text: str) -> None:
        """A short status (shown after the bar, or at the end of the next plain line)."""
        self._note = text
        if self._bar is not None:
            self._bar.set_postfix_str(text, refresh=False)

    def close(self) -> None:
        if self._closed or not self._started:
            self._closed = True
            return
        self._closed = True
        if self._bar is not None:
            self._bar.close()
        elif self.mode == "lines":
            self._line(f"done, {_count(self.n)} {self.unit} in {_clock(time.monotonic() - self._t0)}")

    def __enter__(self) -> "Progress":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _line(self, text: str) -> None:
        note = f"; {self._note}" if self._note else ""
        print(f"{self.desc}: {text}{note}", file=self.stream, flush=True)


def _count(x: float) -> str:
    return f"{x:.0f}" if float(x).is_integer() else f"{x:.3g}"


def _clock(seconds: float) -> str:
    s = int(seconds)
    return f"{s // 3600}:{s // 60 % 60:02d}:{s % 60:02d}" if s >= 3600 else f"{s // 60}:{s % 60:02d}"

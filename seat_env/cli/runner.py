"""Running a parsed command with the project's error convention: bad input, an
unwritable path or too little memory is one line on stderr and exit code 2;
Ctrl-C is exit code 130; a closed pipe ends quietly."""

from __future__ import annotations

import argparse
import sys
import warnings

from ..errors import SeatEnvError

PROG = "seat-env"


def one_line(text: str, limit: int = 600) -> str:
    """A message on one line, at most ``limit`` characters."""
    text = " ".join(text.split())
    return text if len(text) <= limit else text[:limit - 3] + "..."


def error(message: str) -> int:
    print(f"{PROG}: error: {one_line(message)}", file=sys.stderr)
    return 2


def interrupted() -> int:
    print(f"{PROG}: interrupted", file=sys.stderr)
    return 130


def _print_warnings(caught) -> None:
    from ..runs import RunWarning

    for w in caught:
        if issubclass(w.category, RunWarning):
            print(f"{PROG}: warning: {one_line(str(w.message))}", file=sys.stderr)


def _os_error(exc: OSError) -> int:
    if isinstance(exc, BrokenPipeError):  # e.g. `seat-env benchmark paper | head`
        sys.stderr.close()
        return 0
    where = f"{exc.filename}: " if exc.filename else ""
    return error(f"{where}{exc.strerror or exc}")


def run_command(args: argparse.Namespace) -> int:
    """``args.func(args)`` with the error convention. A command's ``memory_hint``
    (set by its parser) names what helps when memory runs out all the same."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            code = args.func(args)
        except SeatEnvError as exc:
            _print_warnings(caught)
            return error(str(exc))
        except MemoryError:
            _print_warnings(caught)
            return error(f"not enough memory for this job ({getattr(args, 'memory_hint', 'a smaller job')})")
        except OSError as exc:
            if not isinstance(exc, BrokenPipeError):
                _print_warnings(caught)
            return _os_error(exc)
        except KeyboardInterrupt:
            return interrupted()
    _print_warnings(caught)
    return code

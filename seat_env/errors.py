"""Errors the command line turns into one line on stderr and a non-zero exit."""


class SeatEnvError(Exception):
    """Base of every error the user can cause by what they pass in."""


class InputError(SeatEnvError, ValueError):
    """Bad input: a file, an option or a parameter that cannot be used as given."""


class RunFormatError(InputError):
    """A measured run that breaks the data contract (spec ``measured-runs.md``)."""


class UnstablePlantError(SeatEnvError, RuntimeError):
    """The plant's state became non-finite: its parameters, effects or excitation make it
    unstable (a ``RuntimeError`` too, for callers that catch the env's runtime errors)."""

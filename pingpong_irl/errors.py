"""The exception types of each layer; the command line maps them to exit code 1.

Every message is one sentence that names the input, the field and what was expected.
"""

from __future__ import annotations


class PingPongIRLError(Exception):
    """Base class of every error this package raises on purpose.

    ``cli`` is the same sentence for the command line, naming its flags where the message
    names API arguments (``--force`` for ``force=True``); without it the message serves both.
    """

    exit_code = 1
    """The command line's exit code for this error: 1, bad data (usage errors say 2)."""

    def __init__(self, message: str = "", *, cli: str | None = None) -> None:
        super().__init__(message)
        self.cli_message = cli if cli is not None else message


class StrokeTableError(PingPongIRLError, ValueError):
    """A stroke table (in memory or on disk) does not meet the schema."""


class FeatureError(PingPongIRLError, ValueError):
    """A feature was asked for that does not exist or cannot be computed."""


class ScenarioError(PingPongIRLError, ValueError):
    """A simulator scenario or player profile is invalid."""


class LoaderError(PingPongIRLError, ValueError):
    """A recorded-data file cannot be read as the format it was given as."""


class FitError(PingPongIRLError, RuntimeError):
    """An estimator cannot be fitted on the data it was given."""


class ReportError(PingPongIRLError, ValueError):
    """A result handed to the report lacks a field the report needs, or has it in the wrong shape."""


class OutputError(PingPongIRLError, OSError):
    """An output path cannot be written (exists without --force, is an input, or its folder is missing)."""


class OutputExistsError(OutputError):
    """An output exists and replacing it was not asked for: a usage error (exit 2 on the command line)."""

    exit_code = 2


class ResultFormatError(PingPongIRLError, ValueError):
    """A results file was written by another version of the package, in a format this one does not read."""


class ParameterError(PingPongIRLError, ValueError):
    """An estimator or study was given a parameter value outside what it accepts."""


class FitWarning(UserWarning):
    """A fit went through, but its result needs care (the message says why)."""


def first_line(exc: BaseException) -> str:
    """Give the first line of an exception's message, for one-sentence errors about a library's failure."""
    text = str(exc).strip().splitlines()
    return text[0].rstrip(".") if text else type(exc).__name__

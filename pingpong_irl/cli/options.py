"""What the subcommands share: exit codes, option types, ``--force/--quiet/--debug``, output helpers."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

EXIT_OK, EXIT_DATA, EXIT_USAGE = 0, 1, 2


def common(sub: argparse.ArgumentParser, *, output: bool = True, scheduler: bool = False) -> None:
    """Add the options every subcommand shares (``scheduler``: ``--scheduler``, for commands that fan out work)."""
    if scheduler:
        sub.add_argument("--scheduler", metavar="ADDRESS", default=None,
                         help="run the parallel work on the Dask cluster of this scheduler (default: "
                              "$PINGPONG_IRL_SCHEDULER, else local processes); needs the 'dask' extra")
    if output:
        sub.add_argument("--force", action="store_true", help="replace outputs that exist")
    sub.add_argument("--quiet", action="store_true", help="no progress bars or summary")
    sub.add_argument("--debug", action="store_true", help="show a traceback on errors")


def positive_float(text: str) -> float:
    """Parse a positive finite number (argparse turns the ValueError into exit 2)."""
    value = float(text)
    if not (value > 0 and value < float("inf")):
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
    return value


def non_negative_float(text: str) -> float:
    """Parse a non-negative finite number."""
    value = float(text)
    if not (value >= 0 and value < float("inf")):
        raise argparse.ArgumentTypeError(f"expected a non-negative number, got {text!r}")
    return value


def positive_int(text: str) -> int:
    """Parse a whole number ≥ 1."""
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a whole number ≥ 1, got {text!r}")
    return value


def non_negative_int(text: str) -> int:
    """Parse a whole number ≥ 0."""
    value = int(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected a whole number ≥ 0, got {text!r}")
    return value


def say(args: argparse.Namespace, text: str) -> None:
    """Print a summary line to stdout unless ``--quiet``."""
    if not args.quiet:
        print(text)


def json_output(args: argparse.Namespace, payload: dict, inputs: Sequence[str | Path] = ()) -> None:
    """Write ``payload`` to ``--json PATH`` when given."""
    if getattr(args, "json", None):
        from ..fileio import stamped, write_json

        write_json(stamped(payload), args.json, force=args.force, inputs=inputs)


def progress(unit: str):
    """Give a wrapper that shows a progress bar over a list when stderr is a terminal."""
    def wrap(items):
        if not sys.stderr.isatty() or len(items) < 2:
            return items
        from tqdm import tqdm

        return tqdm(items, unit=unit, file=sys.stderr)
    return wrap


def show_progress(args: argparse.Namespace) -> bool:
    """Tell whether long work shows a progress bar: not with ``--quiet`` or when stderr is not a terminal."""
    return not args.quiet and sys.stderr.isatty()

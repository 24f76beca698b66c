"""The ``pingpong-irl`` command: parses arguments, calls the library, formats results.

One module per subcommand, each with ``add(commands)`` (its parser) and ``run(args)``;
:data:`COMMANDS` lists them in the order ``--help`` shows. Exit codes: 0 success, 1 bad
data or a failed fit (one sentence on stderr, no traceback unless ``--debug``), 2 usage
error. Outputs are written atomically, never over an input, and an existing output is
only replaced with ``--force``.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from importlib import import_module

from .._version import __version__
from ..errors import PingPongIRLError
from ..parallel import SCHEDULER_ENV, on_cluster, scheduler_address
from .options import EXIT_DATA, EXIT_OK, EXIT_USAGE

COMMANDS = (
    "features",
    "load",
    "simulate",
    "infer",
    "horizons",
    "classify",
    "cluster",
    "players",
    "report",
    "demo",
)
"""The subcommands' modules in this package, in the order ``--help`` lists them (a new command is one entry)."""


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line with ``argv`` (default: ``sys.argv[1:]``) and give the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if not hasattr(args, "run"):
        parser.print_help(sys.stderr)
        return EXIT_USAGE
    try:
        with on_cluster(*_scheduler(args)):
            return int(args.run(args) or EXIT_OK)
    except PingPongIRLError as exc:
        if args.debug:
            raise
        print(f"pingpong-irl: error: {exc.cli_message}", file=sys.stderr)
        return EXIT_USAGE if exc.exit_code == EXIT_USAGE else EXIT_DATA
    except OSError as exc:
        if args.debug:
            raise
        name = f"{exc.filename}: " if exc.filename else ""
        print(f"pingpong-irl: error: {name}{exc.strerror or exc}.", file=sys.stderr)
        return EXIT_DATA
    except KeyboardInterrupt:
        print("pingpong-irl: interrupted; no output was written.", file=sys.stderr)
        return 130


def _scheduler(args: argparse.Namespace) -> tuple[str | None, str]:
    """Give the scheduler a command that fans out work runs on (None: local) and where it was named."""
    if not hasattr(args, "scheduler"):
        return None, "--scheduler"
    return scheduler_address(args.scheduler), "--scheduler" if args.scheduler else SCHEDULER_ENV


def build_parser() -> argparse.ArgumentParser:
    """Give the argument parser with every subcommand."""
    parser = argparse.ArgumentParser(
        prog="pingpong-irl",
        description="Table-tennis strategy analysis with model-free inverse reinforcement learning.",
    )
    parser.add_argument("--version", action="version", version=f"pingpong-irl {__version__}")
    parser.set_defaults(debug=False)
    commands = parser.add_subparsers(title="commands", metavar="COMMAND")
    for name in COMMANDS:
        import_module(f".{name}", __name__).add(commands)
    return parser


__all__ = ["COMMANDS", "EXIT_DATA", "EXIT_OK", "EXIT_USAGE", "build_parser", "main"]

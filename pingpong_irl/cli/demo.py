"""``pingpong-irl demo``: the main job on the built-in paper-like scenario."""

from __future__ import annotations

import argparse

from .options import EXIT_OK, common, say, show_progress


def add(commands) -> None:
    """Add the ``demo`` subcommand."""
    sub = commands.add_parser(
        "demo", help="run the main job on the built-in scenario and print a summary",
        description="The main job on the built-in scenario; writes its outputs to --out.")
    sub.add_argument("--out", default="demo-output", metavar="DIR", help="output directory (default demo-output)")
    sub.add_argument("--seed", type=int, default=None, help="override the scenario's seed")
    sub.add_argument("--scenario", default=None, metavar="SCENARIO",
                     help="scenario file or built-in scenario name (default: the built-in paper-like study, paper)")
    common(sub)
    sub.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    """Run the demo into ``--out`` and print its summary."""
    from ..studies.demo import run_demo

    chosen = {} if args.scenario is None else {"scenario": args.scenario}
    summary = run_demo(args.out, seed=args.seed, force=args.force, progress=show_progress(args), **chosen)
    say(args, summary)
    return EXIT_OK

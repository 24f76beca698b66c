"""``pingpong-irl demo``: the main job on the built-in paper-like scenario, with its report."""

from __future__ import annotations

import argparse
import sys

from .options import EXIT_OK, common, non_negative_int, say, show_progress


def add(commands) -> None:
    """Add the ``demo`` subcommand."""
    sub = commands.add_parser(
        "demo", help="simulate the built-in study, run every study on it and write the report",
        description="The main job: simulate the built-in paper-like scenario (kept in the disk cache), infer the "
                    "rewards with every method at H = 1-3, compare horizons, classify experts and novices, "
                    "cluster styles, and write the report into --out. The demo owns that folder: a rerun "
                    "replaces what it wrote there before. Results are kept in the disk cache "
                    "($PINGPONG_IRL_CACHE, default ~/.cache/pingpong-irl): a rerun with the same scenario, seed "
                    "and package version reuses them (--fresh computes them again).")
    sub.add_argument("--out", default="demo-output", metavar="DIR", help="output folder (default demo-output)")
    sub.add_argument("--seed", type=non_negative_int, default=None, help="override the scenario's seed")
    sub.add_argument("--scenario", default="paper", metavar="SCENARIO",
                     help="scenario file or built-in scenario name (default: the built-in paper-like study, paper)")
    sub.add_argument("--quick", action="store_true", help="a smaller run (H = 1-2, RE only, fewer resamples)")
    sub.add_argument("--n-jobs", type=int, default=2, metavar="N", help="parallel fits (default 2)")
    sub.add_argument("--fresh", action="store_true",
                     help="compute every study again instead of reusing the cached result of the same scenario, "
                          "seed and package version")
    common(sub, scheduler=True)
    sub.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    """Run the demo into ``--out`` and print the coach's summary."""
    from ..report.demo import write_demo

    bars = show_progress(args)

    def progress(items, desc=None):
        items = list(items)
        if not bars or len(items) < 2:
            return items
        from tqdm import tqdm

        return tqdm(items, desc=desc, file=sys.stderr, leave=False)

    text = write_demo(args.out, seed=args.seed, scenario=args.scenario, force=args.force, n_jobs=args.n_jobs,
                      progress=progress, quick=args.quick, fresh=args.fresh)
    say(args, text)
    return EXIT_OK

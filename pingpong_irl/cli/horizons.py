"""``pingpong-irl horizons``: how far ahead the experts plan, by held-out likelihood per horizon."""

from __future__ import annotations

import argparse
import warnings

from .options import EXIT_OK, common, json_output, non_negative_int, positive_int, progress, say


def add(commands) -> None:
    """Add the ``horizons`` subcommand."""
    sub = commands.add_parser(
        "horizons", help="compare planning horizons 1..N for the experts (held-out likelihood, reward difference, AUC)",
        description="For each horizon, fit the experts' reward on part of their rallies and score the others "
                    "(RE's held-out log-likelihood, rally folds), and give the source study's reward difference "
                    "and the held-out AUC with the chosen method; with every feature and without proxies of "
                    "future value. The horizon is picked only when its lead is clear; otherwise the answer is "
                    "'not distinguishable'.")
    sub.add_argument("strokes", metavar="STROKES", help="stroke table (.parquet or .csv)")
    sub.add_argument("--experts", required=True, metavar="IDS", help="comma-separated expert player ids")
    sub.add_argument("--baseline", metavar="IDS", help="comma-separated players to compare with (default: every "
                                                       "other player)")
    sub.add_argument("--method", choices=("re", "mms", "mmg"), default="re",
                     help="method of the reward difference and AUC (the likelihood is RE's; default re)")
    sub.add_argument("--max-horizon", type=positive_int, default=3, metavar="N", help="largest horizon (default 3)")
    sub.add_argument("--features", metavar="NAMES", help="comma-separated features (default: all available)")
    sub.add_argument("--seed", type=non_negative_int, default=0, help="random seed (default 0)")
    sub.add_argument("--n-jobs", type=int, default=None, metavar="N", help="parallel fits")
    sub.add_argument("--json", required=True, metavar="OUT", help="output JSON file")
    common(sub, scheduler=True)
    sub.set_defaults(run=run, parser=sub)


def run(args: argparse.Namespace) -> int:
    """Run the horizon study and write it as JSON; print the verdict in plain words."""
    from ..fileio import check_output_path
    from ..strokes import read_strokes
    from ..studies.horizons import compare_horizons

    if args.max_horizon < 2:
        args.parser.error("--max-horizon: expected at least 2 (horizons are compared)")
    inputs = [args.strokes]
    check_output_path(args.json, force=args.force, inputs=inputs)
    strokes = read_strokes(args.strokes)
    features = [f.strip() for f in args.features.split(",") if f.strip()] if args.features else None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the fits' warnings are in their diagnostics
        study = compare_horizons(strokes, args.experts, args.baseline, method=args.method,
                                 max_horizon=args.max_horizon, features=features, random_state=args.seed,
                                 n_jobs=args.n_jobs, progress=None if args.quiet else progress("fits"))
    json_output(args, study.to_dict(), inputs)
    say(args, study.summary())
    say(args, f"-> {args.json}")
    return EXIT_OK

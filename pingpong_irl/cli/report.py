"""``pingpong-irl report``: the feature preference report of a stroke table, as a self-contained HTML page."""

from __future__ import annotations

import argparse

from .options import EXIT_OK, common, non_negative_int, positive_int, progress, say


def add(commands) -> None:
    """Add the ``report`` subcommand."""
    sub = commands.add_parser(
        "report", help="write the feature preference report (HTML page with its figures) into a folder",
        description="Fit each player's reward (RE, sampled alternatives, with rally-bootstrap intervals), and with "
                    "--experts the experts against the novices with every method; draw the weights, the table-cell "
                    "preferences, what the data can and cannot supply and example rallies, plus the horizon, skill "
                    "and cluster studies whose JSON is given. Writes DIR/index.html (self-contained), "
                    "DIR/report.json and DIR/figures/*.png; DIR is created, and files a previous report wrote "
                    "there are replaced.")
    sub.add_argument("strokes", metavar="STROKES", help="stroke table (.parquet or .csv)")
    sub.add_argument("--out", required=True, metavar="DIR", help="output folder")
    sub.add_argument("--experts", metavar="IDS", help="comma-separated expert player ids")
    sub.add_argument("--novices", metavar="IDS", help="comma-separated novice player ids (default with --experts: "
                                                      "every other player)")
    sub.add_argument("--players", metavar="IDS", help="comma-separated players to fit (default: every player with "
                                                      "enough strokes)")
    sub.add_argument("--tracks", metavar="TRACKS", help="ball tracks in the TT3D layout (.parquet or .csv), "
                                                        "as simulate --tracks writes, to draw the rallies")
    sub.add_argument("--horizons", metavar="JSON", help="the horizons command's JSON, for its section")
    sub.add_argument("--classify", metavar="JSON", help="the classify command's JSON, for its section")
    sub.add_argument("--cluster", metavar="JSON", help="the cluster command's JSON, for its section")
    sub.add_argument("--horizon", type=positive_int, default=1, metavar="H",
                     help="horizon of the report's own fits (default 1)")
    sub.add_argument("--bootstrap", type=non_negative_int, default=50, metavar="N",
                     help="rally resamples for the weights' intervals (default 50; 0: no intervals)")
    sub.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    sub.add_argument("--n-jobs", type=int, default=None, metavar="N",
                     help="parallel workers (per-player fits, bootstraps)")
    common(sub, scheduler=True)
    sub.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    """Build the report of ``args.strokes`` into ``--out``."""
    from ..report import write_report

    report = write_report(
        args.strokes, args.out, force=args.force, tracks_path=args.tracks, horizons=args.horizons,
        classify=args.classify, cluster=args.cluster, experts=_ids(args.experts), novices=_ids(args.novices),
        players=_ids(args.players), horizon=args.horizon, bootstrap=args.bootstrap, random_state=args.seed,
        n_jobs=args.n_jobs, progress=None if args.quiet else progress("fits"))
    data = report.data
    say(args, f"report of {data['players']['strokes']} strokes, {len(data['fits'])} players fitted, "
              f"{len(report.figures)} figures -> {args.out}/index.html")
    for sentence in data["statements"].values():
        say(args, f"  {sentence}")
    for player, why in data["not_fitted"].items():
        say(args, f"  not fitted: {player} ({why})")
    return EXIT_OK


def _ids(text: str | None) -> list[str] | None:
    """Give comma-separated ids as a list (None when the option was not given)."""
    return None if text is None else [p.strip() for p in text.split(",") if p.strip()]

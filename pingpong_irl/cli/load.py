"""``pingpong-irl load``: read recorded rallies into a stroke table."""

from __future__ import annotations

import argparse
from pathlib import Path

from .options import EXIT_OK, common, positive_float, say

FRAME_RATE_FORMATS = ("lyon", "openttgames")
"""Formats whose loader takes ``--frame-rate``."""


def add(commands) -> None:
    """Add the ``load`` subcommand."""
    from ..loaders import FORMATS

    sub = commands.add_parser(
        "load", help="read recorded rallies (Sony Ace, Lyon, TT3D, PaLSim, OpenTTGames) into a stroke table",
        description="Read recorded data into a validated stroke table, with a report of the records read, "
                    "dropped (by reason) and flagged, and of the features the source cannot supply.")
    sub.add_argument("format", metavar="FORMAT", choices=FORMATS, help=f"one of {', '.join(FORMATS)}")
    sub.add_argument("paths", metavar="PATH", nargs="+", help="input files or folders")
    sub.add_argument("--out", required=True, metavar="STROKES.parquet", help="output stroke table (.parquet or .csv)")
    sub.add_argument("--report", "--json", dest="report", metavar="REPORT.json", help="write the load report as JSON")
    sub.add_argument("--frame-rate", type=positive_float, default=None, metavar="FPS",
                     help="lyon and openttgames: video frames per second (default 25 for lyon, 120 for openttgames)")
    sub.add_argument("--gap", type=positive_float, default=None, metavar="S",
                     help="tt3d: longest pause between flights of one rally (default 0.6 s)")
    sub.add_argument("--player-alias", action="append", default=[], metavar="OLD=NEW",
                     help="rename player OLD to NEW (one person under two names); repeat for several")
    common(sub)
    sub.set_defaults(run=run, parser=sub)


def run(args: argparse.Namespace) -> int:
    """Load ``args.paths`` as ``args.format`` and write the strokes (and, with ``--report``, the load report)."""
    from ..errors import LoaderError
    from ..fileio import check_output_path, write_json
    from ..loaders import load
    from ..loaders.identity import parse_aliases
    from ..loaders.report import with_aliases
    from ..strokes import write_strokes

    if args.frame_rate is not None and args.format not in FRAME_RATE_FORMATS:
        args.parser.error(f"--frame-rate applies to {' and '.join(FRAME_RATE_FORMATS)}, not {args.format}")
    if args.gap is not None and args.format != "tt3d":
        args.parser.error(f"--gap applies to tt3d, not {args.format}")
    if Path(args.out).suffix.lower() not in (".parquet", ".pq", ".csv"):
        args.parser.error(f"--out {args.out}: expected a .parquet or .csv file name")
    try:
        aliases = parse_aliases(args.player_alias, "--player-alias")
    except LoaderError as exc:
        args.parser.error(str(exc).rstrip("."))
    inputs = list(args.paths)
    check_output_path(args.out, force=args.force, inputs=inputs)
    if args.report:
        check_output_path(args.report, force=args.force, inputs=[*inputs, args.out])
    options = {"frame_rate": args.frame_rate} if args.frame_rate is not None else {}
    if args.gap is not None:
        options["gap_s"] = args.gap
    strokes, report = load(args.format, inputs, **options)
    if aliases:
        strokes, report = with_aliases((strokes, report), aliases, "--player-alias")
    write_strokes(strokes, args.out, force=args.force, metadata={"load_report": report.to_dict()}, inputs=inputs)
    if args.report:
        write_json(report.to_dict(), args.report, force=args.force, inputs=inputs)
    say(args, f"{report.summary()}\n-> {args.out}")
    return EXIT_OK

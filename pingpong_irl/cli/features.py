"""``pingpong-irl features``: the documented reward features of a stroke table."""

from __future__ import annotations

import argparse

from .options import EXIT_OK, common, json_output, non_negative_float, positive_float, say


def add(commands) -> None:
    """Add the ``features`` subcommand."""
    from ..features import DEFAULT_ELBOW_OFFSET, DEFAULT_SMASH_THRESHOLD

    sub = commands.add_parser(
        "features", help="compute the documented reward features of a stroke table",
        description="Write one row per stroke: its identifying columns and one column per "
                    "available feature. Features the table cannot supply are reported, not filled.")
    sub.add_argument("strokes", metavar="STROKES", help="stroke table (.parquet or .csv)")
    sub.add_argument("--out", required=True, metavar="FEATURES.parquet", help="output Parquet file")
    sub.add_argument("--json", metavar="PATH", help="write the availability report as JSON")
    sub.add_argument("--smash-threshold", type=positive_float, default=None, metavar="M/S",
                     help=f"ball speed from which a stroke is a smash (default {DEFAULT_SMASH_THRESHOLD:g})")
    sub.add_argument("--elbow-offset", type=non_negative_float, default=None, metavar="M",
                     help=f"elbow offset toward the forehand when not measured (default {DEFAULT_ELBOW_OFFSET:g})")
    common(sub)
    sub.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    """Compute the features of ``args.strokes`` and write them to ``--out``."""
    from ..features import DEFAULT_ELBOW_OFFSET, DEFAULT_SMASH_THRESHOLD, compute_features
    from ..fileio import atomic_output, check_output_path
    from ..strokes import read_strokes, write_parquet

    inputs = [args.strokes]
    check_output_path(args.out, force=args.force, inputs=inputs)
    if args.json:
        check_output_path(args.json, force=args.force, inputs=inputs)
    strokes = read_strokes(args.strokes)
    features = compute_features(
        strokes, validate=False,
        smash_threshold=DEFAULT_SMASH_THRESHOLD if args.smash_threshold is None else args.smash_threshold,
        elbow_offset=DEFAULT_ELBOW_OFFSET if args.elbow_offset is None else args.elbow_offset)
    report = features.report()
    with atomic_output(args.out, force=args.force, inputs=inputs) as tmp:
        write_parquet(features.with_ids(strokes), tmp, metadata={"features": report})
    json_output(args, {"strokes": len(strokes), **report}, inputs)
    say(args, f"{len(strokes)} strokes, {len(features.available)} features -> {args.out}")
    for name, reason in features.unavailable.items():
        say(args, f"  unavailable: {name} ({reason})")
    for note in features.notes:
        say(args, f"  note: {note}")
    return EXIT_OK

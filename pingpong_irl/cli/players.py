"""``pingpong-irl players``: who plays in a stroke table, with stroke, rally and match counts and handedness."""

from __future__ import annotations

import argparse

from .options import EXIT_OK, common, json_output, say


def add(commands) -> None:
    """Add the ``players`` subcommand."""
    sub = commands.add_parser(
        "players", help="list the players of a stroke table: strokes, rallies, matches, handedness",
        description="One line per player: strokes hit, rallies and matches played, rallies won and handedness "
                    "as recorded (unknown when the table does not show it, counted; mixed when recorded both ways).")
    sub.add_argument("strokes", metavar="STROKES", help="stroke table (.parquet or .csv)")
    sub.add_argument("--json", metavar="OUT", help="write the table as JSON")
    common(sub)
    sub.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    """Print the player table of ``args.strokes`` (and write ``--json``)."""
    from ..fileio import check_output_path
    from ..players import format_player_table, player_table, players_summary
    from ..strokes import read_strokes

    inputs = [args.strokes]
    if args.json:
        check_output_path(args.json, force=args.force, inputs=inputs)
    strokes = read_strokes(args.strokes)
    summary = players_summary(strokes)
    json_output(args, summary, inputs)
    say(args, format_player_table(player_table(strokes)))
    say(args, f"{len(summary['players'])} players, {summary['strokes']} strokes in {summary['rallies']} rallies, "
              f"{summary['matches']} matches; handedness unknown for {summary['handedness_unknown']} players, "
              f"mixed for {summary['handedness_mixed']}")
    return EXIT_OK

"""``pingpong-irl simulate``: play a scenario's rallies with the physics simulator."""

from __future__ import annotations

import argparse
from pathlib import Path

from .options import EXIT_OK, common, json_output, non_negative_int, positive_int, say, show_progress


def add(commands) -> None:
    """Add the ``simulate`` subcommand."""
    from ..scenarios import names

    sub = commands.add_parser(
        "simulate", help="play a scenario's rallies with the physics simulator",
        description="Simulate every match of a scenario (TOML). Writes the stroke table, the ground-truth "
                    "profiles beside it (OUT with .truth.json) and, with --tracks, the ball at every physics "
                    "step in the TT3D layout (X across the table, Y along it, Z up). SCENARIO is a file or, "
                    "when no such file exists, the name of a built-in scenario (installed with the package: "
                    + ", ".join(names()) + ").")
    sub.add_argument("scenario", metavar="SCENARIO", help="scenario file (.toml) or built-in scenario name")
    sub.add_argument("--out", required=True, metavar="STROKES.parquet", help="output stroke table (.parquet or .csv)")
    sub.add_argument("--tracks", metavar="TRACKS.parquet", help="also write ball tracks")
    sub.add_argument("--seed", type=non_negative_int, default=None, help="override the scenario's seed")
    sub.add_argument("--jobs", type=positive_int, default=1, metavar="N", help="parallel processes (default 1)")
    sub.add_argument("--json", metavar="PATH", help="write a run summary as JSON")
    common(sub, scheduler=True)
    sub.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    """Simulate the scenario and write the strokes, the truth and (with ``--tracks``) the ball tracks."""
    from ..fileio import atomic_output, check_output_path, write_json
    from ..sim import find_scenario, simulate, truth_path
    from ..strokes import write_parquet, write_strokes

    inputs = [args.scenario] if Path(args.scenario).exists() else []  # else a built-in scenario's name
    outputs = [args.out, truth_path(args.out)] + ([args.tracks] if args.tracks else []) + (
        [args.json] if args.json else [])
    for path in outputs:
        check_output_path(path, force=args.force, inputs=inputs)
    scenario = find_scenario(args.scenario)
    result = simulate(scenario, seed=args.seed, n_jobs=args.jobs, tracks=bool(args.tracks),
                      progress=show_progress(args))
    write_strokes(result.strokes, args.out, force=args.force, inputs=inputs, metadata={"truth": result.truth})
    write_json(result.truth, truth_path(args.out), force=args.force, inputs=inputs)
    if args.tracks:
        with atomic_output(args.tracks, force=args.force, inputs=inputs) as tmp:
            write_parquet(result.tracks, tmp)
    summary = result.summary()
    json_output(args, summary, inputs)
    say(args, f"{summary['strokes']} strokes in {summary['rallies']} rallies "
              f"(mean length {summary['mean_rally_length']:.1f}) -> {args.out}")
    return EXIT_OK

"""The ``pingpong-irl`` command: parses arguments, calls the library, formats results.

Exit codes: 0 success, 1 bad data or a failed fit (one sentence on stderr, no traceback
unless ``--debug``), 2 usage error. Outputs are written atomically, never over an input,
and an existing output is only replaced with ``--force``.
"""

from __future__ import annotations

import argparse
import sys
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path

from . import __version__
from .errors import PingPongIRLError

EXIT_OK, EXIT_DATA, EXIT_USAGE = 0, 1, 2


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line with ``argv`` (default: ``sys.argv[1:]``) and give the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if not hasattr(args, "run"):
        parser.print_help(sys.stderr)
        return EXIT_USAGE
    try:
        return int(args.run(args) or EXIT_OK)
    except PingPongIRLError as exc:
        if args.debug:
            raise
        print(f"pingpong-irl: error: {exc}", file=sys.stderr)
        return EXIT_DATA
    except OSError as exc:
        if args.debug:
            raise
        name = f"{exc.filename}: " if exc.filename else ""
        print(f"pingpong-irl: error: {name}{exc.strerror or exc}.", file=sys.stderr)
        return EXIT_DATA
    except KeyboardInterrupt:
        print("pingpong-irl: interrupted; no output was written.", file=sys.stderr)
        return 130


def build_parser() -> argparse.ArgumentParser:
    """Give the argument parser with every subcommand."""
    parser = argparse.ArgumentParser(
        prog="pingpong-irl",
        description="Table-tennis strategy analysis with model-free inverse reinforcement learning.",
    )
    parser.add_argument("--version", action="version", version=f"pingpong-irl {__version__}")
    parser.set_defaults(debug=False)
    commands = parser.add_subparsers(title="commands", metavar="COMMAND")
    for add in _COMMANDS:
        add(commands)
    return parser


# --- shared options ------------------------------------------------------------------

def _common(sub: argparse.ArgumentParser, *, output: bool = True) -> None:
    """Add the options every subcommand shares."""
    if output:
        sub.add_argument("--force", action="store_true", help="replace outputs that exist")
    sub.add_argument("--quiet", action="store_true", help="no progress bars or summary")
    sub.add_argument("--debug", action="store_true", help="show a traceback on errors")


def _positive_float(text: str) -> float:
    """Parse a positive finite number (argparse turns the ValueError into exit 2)."""
    value = float(text)
    if not (value > 0 and value < float("inf")):
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
    return value


def _non_negative_float(text: str) -> float:
    """Parse a non-negative finite number."""
    value = float(text)
    if not (value >= 0 and value < float("inf")):
        raise argparse.ArgumentTypeError(f"expected a non-negative number, got {text!r}")
    return value


def _positive_int(text: str) -> int:
    """Parse a whole number ≥ 1."""
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a whole number ≥ 1, got {text!r}")
    return value


def _non_negative_int(text: str) -> int:
    """Parse a whole number ≥ 0."""
    value = int(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected a whole number ≥ 0, got {text!r}")
    return value


def _builtin_scenarios() -> tuple[str, ...]:
    """Give the built-in scenario names for help texts."""
    from .sim.scenario import builtin_scenarios

    return builtin_scenarios()


def _say(args: argparse.Namespace, text: str) -> None:
    """Print a summary line to stdout unless ``--quiet``."""
    if not args.quiet:
        print(text)


def _json_output(args: argparse.Namespace, payload: dict, inputs: Sequence[str | Path] = ()) -> None:
    """Write ``payload`` to ``--json PATH`` when given."""
    if getattr(args, "json", None):
        from .fileio import write_json

        write_json(payload, args.json, force=args.force, inputs=inputs)


# --- features ------------------------------------------------------------------------

def _add_features(commands) -> None:
    sub = commands.add_parser(
        "features", help="compute the documented reward features of a stroke table",
        description="Write one row per stroke: its identifying columns and one column per "
                    "available feature. Features the table cannot supply are reported, not filled.")
    sub.add_argument("strokes", metavar="STROKES", help="stroke table (.parquet or .csv)")
    sub.add_argument("--out", required=True, metavar="FEATURES.parquet", help="output Parquet file")
    sub.add_argument("--json", metavar="PATH", help="write the availability report as JSON")
    sub.add_argument("--smash-threshold", type=_positive_float, default=None, metavar="M/S",
                     help="ball speed from which a stroke is a smash (default 15)")
    sub.add_argument("--elbow-offset", type=_non_negative_float, default=None, metavar="M",
                     help="elbow offset toward the forehand when not measured (default 0.2)")
    _common(sub)
    sub.set_defaults(run=_run_features)


def _run_features(args: argparse.Namespace) -> int:
    from .features import DEFAULT_ELBOW_OFFSET, DEFAULT_SMASH_THRESHOLD, compute_features
    from .fileio import atomic_output, check_output_path
    from .strokes import read_strokes, write_parquet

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
    _json_output(args, {"strokes": len(strokes), **report}, inputs)
    _say(args, f"{len(strokes)} strokes, {len(features.available)} features -> {args.out}")
    for name, reason in features.unavailable.items():
        _say(args, f"  unavailable: {name} ({reason})")
    for note in features.notes:
        _say(args, f"  note: {note}")
    return EXIT_OK


# --- simulate ------------------------------------------------------------------------

def _add_simulate(commands) -> None:
    sub = commands.add_parser(
        "simulate", help="play a scenario's rallies with the physics simulator",
        description="Simulate every match of a scenario (TOML). Writes the stroke table, the ground-truth "
                    "profiles beside it (OUT with .truth.json) and, with --tracks, the ball at every physics "
                    "step in the TT3D layout (X across the table, Y along it, Z up). SCENARIO is a file or, "
                    "when no such file exists, the name of a built-in scenario (installed with the package: "
                    + ", ".join(_builtin_scenarios()) + ").")
    sub.add_argument("scenario", metavar="SCENARIO", help="scenario file (.toml) or built-in scenario name")
    sub.add_argument("--out", required=True, metavar="STROKES.parquet", help="output stroke table (.parquet or .csv)")
    sub.add_argument("--tracks", metavar="TRACKS.parquet", help="also write ball tracks")
    sub.add_argument("--seed", type=_non_negative_int, default=None, help="override the scenario's seed")
    sub.add_argument("--jobs", type=_positive_int, default=1, metavar="N", help="parallel processes (default 1)")
    sub.add_argument("--json", metavar="PATH", help="write a run summary as JSON")
    _common(sub)
    sub.set_defaults(run=_run_simulate)


def _run_simulate(args: argparse.Namespace) -> int:
    from .fileio import atomic_output, check_output_path, write_json
    from .sim import find_scenario, simulate, truth_path
    from .strokes import write_parquet, write_strokes

    inputs = [args.scenario] if Path(args.scenario).exists() else []  # else a built-in scenario's name
    outputs = [args.out, truth_path(args.out)] + ([args.tracks] if args.tracks else []) + (
        [args.json] if args.json else [])
    for path in outputs:
        check_output_path(path, force=args.force, inputs=inputs)
    scenario = find_scenario(args.scenario)
    result = simulate(scenario, seed=args.seed, n_jobs=args.jobs, tracks=bool(args.tracks),
                      progress=not args.quiet and sys.stderr.isatty())
    write_strokes(result.strokes, args.out, force=args.force, inputs=inputs, metadata={"truth": result.truth})
    write_json(result.truth, truth_path(args.out), force=args.force, inputs=inputs)
    if args.tracks:
        with atomic_output(args.tracks, force=args.force, inputs=inputs) as tmp:
            write_parquet(result.tracks, tmp)
    summary = result.summary()
    _json_output(args, summary, inputs)
    _say(args, f"{summary['strokes']} strokes in {summary['rallies']} rallies "
               f"(mean length {summary['mean_rally_length']:.1f}) -> {args.out}")

# --- load ----------------------------------------------------------------------------

LOAD_FORMATS = ("sony-ace", "lyon", "tt3d", "palsim", "openttgames")
_FRAME_RATE_FORMATS = ("lyon", "openttgames")


def _add_load(commands) -> None:
    sub = commands.add_parser(
        "load", help="read recorded rallies (Sony Ace, Lyon, TT3D, PaLSim, OpenTTGames) into a stroke table",
        description="Read recorded data into a validated stroke table, with a report of the records read, "
                    "dropped (by reason) and flagged, and of the features the source cannot supply.")
    sub.add_argument("format", metavar="FORMAT", choices=LOAD_FORMATS, help=f"one of {', '.join(LOAD_FORMATS)}")
    sub.add_argument("paths", metavar="PATH", nargs="+", help="input files or folders")
    sub.add_argument("--out", required=True, metavar="STROKES.parquet", help="output stroke table (.parquet or .csv)")
    sub.add_argument("--report", "--json", dest="report", metavar="REPORT.json", help="write the load report as JSON")
    sub.add_argument("--frame-rate", type=_positive_float, default=None, metavar="FPS",
                     help="lyon and openttgames: video frames per second (default 25 for lyon, 120 for openttgames)")
    sub.add_argument("--gap", type=_positive_float, default=None, metavar="S",
                     help="tt3d: longest pause between flights of one rally (default 0.6 s)")
    _common(sub)
    sub.set_defaults(run=_run_load, parser=sub)


def _run_load(args: argparse.Namespace) -> int:
    from .fileio import check_output_path, write_json
    from .loaders import load
    from .strokes import write_strokes

    if args.frame_rate is not None and args.format not in _FRAME_RATE_FORMATS:
        args.parser.error(f"--frame-rate applies to {' and '.join(_FRAME_RATE_FORMATS)}, not {args.format}")
    if args.gap is not None and args.format != "tt3d":
        args.parser.error(f"--gap applies to tt3d, not {args.format}")
    if Path(args.out).suffix.lower() not in (".parquet", ".pq", ".csv"):
        args.parser.error(f"--out {args.out}: expected a .parquet or .csv file name")
    inputs = list(args.paths)
    check_output_path(args.out, force=args.force, inputs=inputs)
    if args.report:
        check_output_path(args.report, force=args.force, inputs=[*inputs, args.out])
    options = {"frame_rate": args.frame_rate} if args.frame_rate is not None else {}
    if args.gap is not None:
        options["gap_s"] = args.gap
    strokes, report = load(args.format, inputs, **options)
    write_strokes(strokes, args.out, force=args.force, metadata={"load_report": report.to_dict()}, inputs=inputs)
    if args.report:
        write_json(report.to_dict(), args.report, force=args.force, inputs=inputs)
    _say(args, f"{report.summary()}\n-> {args.out}")
    return EXIT_OK


# --- infer ---------------------------------------------------------------------------

def _add_infer(commands) -> None:
    sub = commands.add_parser(
        "infer", help="learn the experts' reward weights from a stroke table (MMG, MMS or RE)",
        description="Fit a model-free IRL method on the experts' strokes against the baseline players' "
                    "and write the weights (per std and raw, with bootstrap intervals), the feature scale "
                    "and the solver's diagnostics as JSON.")
    sub.add_argument("strokes", metavar="STROKES", help="stroke table (.parquet or .csv)")
    sub.add_argument("--method", required=True, choices=("mmg", "mms", "re"),
                     help="mmg: max-margin on game values; mms: on state values; re: relative entropy")
    sub.add_argument("--horizon", required=True, type=_positive_int, metavar="H",
                     help="window length: the player's own shots t, t+2, ... (1 = greedy)")
    sub.add_argument("--experts", required=True, metavar="IDS", help="comma-separated expert player ids")
    sub.add_argument("--baseline", metavar="IDS",
                     help="comma-separated baseline player ids (default: every other player)")
    sub.add_argument("--alternatives", choices=("sampled", "players"), default="sampled",
                     help="re only: shots sampled at the experts' states (default) or baseline players' windows")
    sub.add_argument("--elevation", choices=("uniform", "ballistic"), default="uniform",
                     help="re sampled only: elevation of sampled shots, uniform (default) or from the flight model")
    sub.add_argument("--outcome-model", choices=("knn", "boosting"), default="knn",
                     help="re sampled only: how an alternative's won/lost are estimated, k-NN regression (default) "
                          "or gradient-boosted trees (better rewards at a known horizon)")
    sub.add_argument("--include-serves", action="store_true",
                     help="re sampled only: fit serves too (default: left out, a serve is none of the sampled "
                          "direct shots)")
    sub.add_argument("--features", metavar="NAMES", help="comma-separated features to fit (default: all available)")
    sub.add_argument("--per-player", action="store_true", help="also fit each expert alone (JSON 'players')")
    sub.add_argument("--bootstrap", type=_non_negative_int, default=0, metavar="N",
                     help="rally resamples for confidence intervals (default 0: none)")
    sub.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    sub.add_argument("--n-jobs", type=int, default=None, metavar="N", help="parallel bootstrap workers")
    sub.add_argument("--json", required=True, metavar="OUT", help="output JSON file")
    _common(sub)
    sub.set_defaults(run=_run_infer)


def _run_infer(args: argparse.Namespace) -> int:
    from .fileio import check_output_path
    from .irl.infer import infer
    from .strokes import read_strokes

    inputs = [args.strokes]
    check_output_path(args.json, force=args.force, inputs=inputs)
    strokes = read_strokes(args.strokes)
    params = {"horizon": args.horizon, "bootstrap": args.bootstrap, "random_state": args.seed,
              "n_jobs": args.n_jobs}
    if args.features:
        params["features"] = [f.strip() for f in args.features.split(",") if f.strip()]
    if args.method == "re":
        params.update(alternatives=args.alternatives, elevation=args.elevation, include_serves=args.include_serves,
                      outcome_model=args.outcome_model)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the fit's warnings are in its diagnostics, printed below
        payload = infer(strokes, args.method, args.experts, args.baseline, per_player=args.per_player,
                        progress=None if args.quiet else _progress("fits"), **params)
    _json_output(args, payload, inputs)
    weights = payload["weights"]
    top = sorted(weights, key=lambda name: -abs(weights[name]["per_std"]))[:5]
    _say(args, f"{args.method.upper()} horizon {args.horizon}: {payload['diagnostics']['n_windows']} expert "
               f"windows -> {args.json}")
    _say(args, "  largest weights per std: " + ", ".join(f"{n} {weights[n]['per_std']:+.3f}" for n in top))
    for warning in payload["diagnostics"]["warnings"]:
        _say(args, f"  warning: {warning}")
    return EXIT_OK


def _progress(unit: str):
    """Give a wrapper that shows a progress bar over a list when stderr is a terminal."""
    def wrap(items):
        if not sys.stderr.isatty() or len(items) < 2:
            return items
        from tqdm import tqdm

        return tqdm(items, unit=unit, file=sys.stderr)
    return wrap


# --- demo ----------------------------------------------------------------------------

def _add_demo(commands) -> None:
    sub = commands.add_parser(
        "demo", help="run the main job on the built-in scenario and print a summary",
        description="The main job on the built-in scenario; writes its outputs to --out.")
    sub.add_argument("--out", default="demo-output", metavar="DIR", help="output directory (default demo-output)")
    sub.add_argument("--seed", type=int, default=None, help="override the scenario's seed")
    sub.add_argument("--scenario", default=None, metavar="SCENARIO",
                     help="scenario file or built-in scenario name (default: the built-in paper-like study, paper)")
    _common(sub)
    sub.set_defaults(run=_run_demo)


def _run_demo(args: argparse.Namespace) -> int:
    from .studies.demo import run_demo

    chosen = {} if args.scenario is None else {"scenario": args.scenario}
    summary = run_demo(args.out, seed=args.seed, force=args.force, progress=not args.quiet and sys.stderr.isatty(),
                       **chosen)
    _say(args, summary)
    return EXIT_OK


_COMMANDS: list[Callable] = [_add_features, _add_load, _add_simulate, _add_infer, _add_demo]


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

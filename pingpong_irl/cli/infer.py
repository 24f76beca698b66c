"""``pingpong-irl infer``: learn the experts' reward weights with MMG, MMS or RE."""

from __future__ import annotations

import argparse
import warnings

from .options import EXIT_OK, common, json_output, non_negative_int, positive_int, progress, say


def add(commands) -> None:
    """Add the ``infer`` subcommand."""
    sub = commands.add_parser(
        "infer", help="learn the experts' reward weights from a stroke table (MMG, MMS or RE)",
        description="Fit a model-free IRL method on the experts' strokes against the baseline players' "
                    "and write the weights (per std and raw, with bootstrap intervals), the feature scale "
                    "and the solver's diagnostics as JSON.")
    sub.add_argument("strokes", metavar="STROKES", help="stroke table (.parquet or .csv)")
    sub.add_argument("--method", required=True, choices=("mmg", "mms", "re"),
                     help="mmg: max-margin on game values; mms: on state values; re: relative entropy")
    sub.add_argument("--horizon", required=True, type=positive_int, metavar="H",
                     help="window length: the player's own shots t, t+2, ... (1 = greedy)")
    sub.add_argument("--experts", required=True, metavar="IDS", help="comma-separated expert player ids")
    sub.add_argument("--baseline", metavar="IDS",
                     help="comma-separated baseline player ids (default: every other player)")
    sub.add_argument("--alternatives", choices=("sampled", "players"), default="sampled",
                     help="re only: shots sampled at the experts' states (default) or baseline players' windows")
    sub.add_argument("--elevation", choices=("auto", "ballistic", "uniform"), default="auto",
                     help="re sampled only: elevation of sampled shots: from the flight model where it explains the "
                          "recorded launches (auto, default), always from it (ballistic), or drawn within the "
                          "recorded range (uniform)")
    sub.add_argument("--n-alternatives", type=positive_int, default=32, metavar="K",
                     help="re sampled only: alternative shots drawn at each expert stroke (default 32)")
    sub.add_argument("--latent-aims", type=non_negative_int, default=16, metavar="M",
                     help="re sampled only: aims the recorded shot may have come from, given its execution error "
                          "(default 16; 0 scores the recorded shot where it came down)")
    sub.add_argument("--include-serves", action="store_true",
                     help="re sampled only: fit serves too (default: left out, a serve is none of the sampled "
                          "direct shots)")
    sub.add_argument("--features", metavar="NAMES", help="comma-separated features to fit (default: all available)")
    sub.add_argument("--per-player", action="store_true", help="also fit each expert alone (JSON 'players')")
    sub.add_argument("--bootstrap", type=non_negative_int, default=0, metavar="N",
                     help="rally resamples for confidence intervals (default 0: none)")
    sub.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    sub.add_argument("--n-jobs", type=int, default=None, metavar="N", help="parallel bootstrap workers")
    sub.add_argument("--json", required=True, metavar="OUT", help="output JSON file")
    common(sub, scheduler=True)
    sub.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    """Fit the chosen method and write its result as JSON; print the largest weights and any warnings."""
    from ..fileio import check_output_path
    from ..irl.infer import infer
    from ..strokes import read_strokes

    inputs = [args.strokes]
    check_output_path(args.json, force=args.force, inputs=inputs)
    strokes = read_strokes(args.strokes)
    params = {"horizon": args.horizon, "bootstrap": args.bootstrap, "random_state": args.seed,
              "n_jobs": args.n_jobs}
    if args.features:
        params["features"] = [f.strip() for f in args.features.split(",") if f.strip()]
    if args.method == "re":
        from ..irl import ShotSampler

        params["alternatives"] = args.alternatives if args.alternatives == "players" else ShotSampler(
            n_alternatives=args.n_alternatives, n_aims=args.latent_aims, elevation=args.elevation,
            include_serves=args.include_serves)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the fit's warnings are in its diagnostics, printed below
        payload = infer(strokes, args.method, args.experts, args.baseline, per_player=args.per_player,
                        progress=None if args.quiet else progress("fits"), **params)
    json_output(args, payload, inputs)
    weights = payload["weights"]
    top = sorted(weights, key=lambda name: -abs(weights[name]["per_std"]))[:5]
    say(args, f"{args.method.upper()} horizon {args.horizon}: {payload['diagnostics']['n_windows']} expert "
              f"windows -> {args.json}")
    say(args, "  largest weights per std: " + ", ".join(
        f"{n} {weights[n]['per_std']:+.3f}{' (uncertain: its interval covers 0)' if weights[n]['uncertain'] else ''}"
        for n in top))
    for kind, meaning in payload["reference"].items():
        say(args, f"  {kind}: {meaning}")
    if args.bootstrap == 0:
        say(args, "  no intervals: --bootstrap N gives them and marks the weights whose sign the data cannot tell")
    for warning in payload["diagnostics"]["warnings"]:
        say(args, f"  warning: {warning}")
    return EXIT_OK

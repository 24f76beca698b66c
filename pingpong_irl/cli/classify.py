"""``pingpong-irl classify``: expert or novice, leave one player out, with two baselines."""

from __future__ import annotations

import argparse

from .options import EXIT_OK, common, json_output, non_negative_int, positive_int, progress, say


def add(commands) -> None:
    """Add the ``classify`` subcommand."""
    sub = commands.add_parser(
        "classify", help="classify players as expert or novice (leave one player out; IRL and two baselines)",
        description="For each labelled player, learn the expert-versus-novice reward without it, score its strokes "
                    "and call it an expert when the score is above a threshold chosen from the other players; "
                    "beside it, logistic regression on mean shot statistics and the source study's reward-difference "
                    "rule in the same folds. --unknown players are scored by a model of every labelled player.")
    sub.add_argument("strokes", metavar="STROKES", help="stroke table (.parquet or .csv)")
    sub.add_argument("--experts", required=True, metavar="IDS", help="comma-separated expert player ids")
    sub.add_argument("--novices", required=True, metavar="IDS", help="comma-separated novice player ids")
    sub.add_argument("--unknown", metavar="IDS", help="comma-separated players to classify (never fitted on)")
    sub.add_argument("--method", choices=("re", "mms", "mmg", "mms+mmg"), default="mms+mmg",
                     help="IRL method; mms+mmg scores with the mean of both rewards, each on its training groups' "
                          "scale (default mms+mmg)")
    sub.add_argument("--horizon", type=positive_int, default=1, metavar="H", help="planning horizon (default 1)")
    sub.add_argument("--score", choices=("value", "ratio"), default="value",
                     help="held-out score: mean window value under the learned reward, or the log-likelihood ratio "
                          "of the experts' and novices' RE rewards (needs --alternatives sampled; default value)")
    sub.add_argument("--alternatives", choices=("sampled", "players"), default="players",
                     help="what the experts' shots are compared with: the novices' shots (the source study's "
                          "setting; default), or sampled alternatives at their states (about 20 times slower)")
    sub.add_argument("--threshold", choices=("midpoint", "cut"), default="midpoint",
                     help="IRL threshold from the training players' inner held-out scores: the midpoint of the two "
                          "groups' means, or the cut with the best balanced accuracy (default midpoint)")
    sub.add_argument("--features", metavar="NAMES", help="comma-separated features (default: all available)")
    sub.add_argument("--bootstrap", type=non_negative_int, default=100, metavar="N",
                     help="rally resamples of the reward fitted on every labelled player, for the intervals of what "
                          "sets the experts apart (default 100; 0: none)")
    sub.add_argument("--seed", type=non_negative_int, default=0, help="random seed (default 0)")
    sub.add_argument("--n-jobs", type=int, default=None, metavar="N", help="parallel folds")
    sub.add_argument("--json", required=True, metavar="OUT", help="output JSON file")
    common(sub, scheduler=True)
    sub.set_defaults(run=run, parser=sub)


def run(args: argparse.Namespace) -> int:
    """Run the skill study and write it as JSON; print the table of the three classifiers."""
    from ..fileio import check_output_path
    from ..strokes import read_strokes
    from ..studies.skill import classify_skill

    if args.score == "ratio" and (args.method != "re" or args.alternatives != "sampled"):
        args.parser.error("--score ratio: expected --method re with --alternatives sampled (a choice likelihood)")
    inputs = [args.strokes]
    check_output_path(args.json, force=args.force, inputs=inputs)
    strokes = read_strokes(args.strokes)
    features = [f.strip() for f in args.features.split(",") if f.strip()] if args.features else None
    study = classify_skill(strokes, args.experts, args.novices, args.unknown, method=args.method,
                           horizon=args.horizon, score=args.score, alternatives=args.alternatives,
                           threshold=args.threshold, features=features,
                           random_state=args.seed, reason_bootstrap=args.bootstrap, n_jobs=args.n_jobs,
                           progress=None if args.quiet else progress("players"))
    json_output(args, study.to_dict(), inputs)
    say(args, study.summary())
    say(args, f"-> {args.json}")
    return EXIT_OK

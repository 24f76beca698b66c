"""``pingpong-irl cluster``: group players by playing style (DP-GMM, DPM-IRL or EM)."""

from __future__ import annotations

import argparse
import warnings

from .options import EXIT_OK, common, json_output, non_negative_int, positive_float, positive_int, say, show_progress


def add(commands) -> None:
    """Add the ``cluster`` subcommand."""
    sub = commands.add_parser(
        "cluster", help="group players by playing style, the number of styles unknown (DP-GMM, DPM-IRL, EM)",
        description="Build every clustered player's candidate sets (each non-serve shot against alternatives drawn "
                    "at its state, one shared feature scale) and group the players by reward. Writes the "
                    "partition, the posterior co-assignment, the posterior over the number of clusters, each "
                    "cluster's weights with intervals and the diagnostics as JSON.")
    sub.add_argument("strokes", metavar="STROKES", help="stroke table (.parquet or .csv)")
    sub.add_argument("--method", required=True, choices=("dpgmm", "dpm-irl", "em"),
                     help="dpgmm: DP Gaussian mixture over per-player weights; dpm-irl: Dirichlet-process mixture "
                          "of RE rewards (Gibbs and MALA); em: EM mixture with K fixed or chosen by BIC")
    sub.add_argument("--players", metavar="IDS", help="comma-separated players to cluster (default: every hitter "
                                                      "not in --baseline)")
    sub.add_argument("--baseline", metavar="IDS", help="comma-separated players whose strokes only feed the "
                                                       "outcome regression (default: none)")
    sub.add_argument("--horizon", type=positive_int, default=1, metavar="H", help="window length (default 1)")
    sub.add_argument("--features", metavar="NAMES", help="comma-separated features (default: all available)")
    sub.add_argument("--sweeps", type=positive_int, default=1000, metavar="N", help="dpm-irl: sweeps per chain "
                                                                                   "(default 1000, half burn-in)")
    sub.add_argument("--chains", type=positive_int, default=2, metavar="N", help="dpm-irl: chains (default 2)")
    sub.add_argument("--alpha", type=positive_float, default=1.0, help="dpm-irl: CRP concentration (default 1)")
    sub.add_argument("--alpha-prior", type=positive_float, nargs=2, metavar=("SHAPE", "RATE"),
                     help="dpm-irl: sample alpha under a Gamma(SHAPE, RATE) prior instead of fixing it")
    sub.add_argument("--coarsening", type=positive_float, default=100.0, metavar="A",
                     help="likelihood of a player with n shots raised to A/(A+n) (default 100)")
    sub.add_argument("--exact", action="store_true", help="no coarsening: the exact posterior")
    sub.add_argument("--n-clusters", type=positive_int, default=None, metavar="K",
                     help="em: the number of clusters (default: chosen by BIC up to 6)")
    sub.add_argument("--seed", type=non_negative_int, default=0, help="random seed (default 0)")
    sub.add_argument("--json", required=True, metavar="OUT", help="output JSON file")
    common(sub, scheduler=True)
    sub.set_defaults(run=run, parser=sub)


def run(args: argparse.Namespace) -> int:
    """Cluster the players and write the result as JSON; print the clusters."""
    from ..cluster import cluster_styles
    from ..fileio import check_output_path
    from ..strokes import read_strokes

    if args.method != "dpm-irl" and (args.alpha_prior or args.sweeps != 1000 or args.chains != 2 or args.alpha != 1.0):
        args.parser.error("--sweeps, --chains, --alpha and --alpha-prior apply to --method dpm-irl")
    if args.method != "em" and args.n_clusters is not None:
        args.parser.error("--n-clusters applies to --method em")
    inputs = [args.strokes]
    check_output_path(args.json, force=args.force, inputs=inputs)
    strokes = read_strokes(args.strokes)
    params = {"coarsening": None if args.exact else args.coarsening}
    if args.method == "dpm-irl":
        params.update(n_sweeps=args.sweeps, n_chains=args.chains, alpha=args.alpha,
                      alpha_prior=tuple(args.alpha_prior) if args.alpha_prior else None, progress=show_progress(args))
    if args.method == "em" and args.n_clusters is not None:
        params["n_clusters"] = args.n_clusters
    features = [f.strip() for f in args.features.split(",") if f.strip()] if args.features else None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the fit's warnings are in its diagnostics, printed below
        result = cluster_styles(strokes, args.method, args.players, args.baseline, args.horizon, features=features,
                                random_state=args.seed, **params)
    payload = result.to_dict()
    json_output(args, payload, inputs)
    say(args, f"{args.method}: {len(result.labels)} players in {result.n_clusters} clusters -> {args.json}")
    for label, members in result.clusters().items():
        say(args, f"  cluster {label}: {', '.join(members)}")
    for warning in payload["diagnostics"].get("warnings", []):
        say(args, f"  warning: {warning}")
    return EXIT_OK

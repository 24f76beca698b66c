"""Regenerate docs/clustering.md: style clustering on simulated style groups and on Sony Ace.

Simulates three style scenarios once (kept in the simulation cache, $PINGPONG_IRL_CACHE), builds
their candidate sets and measures, per method, the number of clusters found, the
adjusted Rand index and the aNID against the true styles:

* the DP-GMM variants (raw vectors against reduced ones, mean features against weights);
* DPM-IRL with and without the coarsened likelihood, and the EM baseline;
* all three as the strokes per player shrink (400, 200, 100, 50), rallies subsampled;
* the Sony Ace humans and robot (``../shared/data`` or $PINGPONG_IRL_DATA), as they come out.

With --bench, the speed figures of a ``benchmarks/cluster.py`` run (its JSON) are added.

    python analysis/cluster_study.py [--sweeps N] [--bench cluster.json] [--figures rows.json] [--out FILE]
"""

from __future__ import annotations

import argparse
import json
import os
import time
import tomllib
import warnings
from pathlib import Path

import numpy as np
import pandas as pd

from pingpong_irl.cluster import DPMIRL, EMIRL, DPGMMClustering, adjusted_rand_index, anid
from pingpong_irl.cluster.dpgmm import player_vectors
from pingpong_irl.irl import candidate_sets
from pingpong_irl.sim import load_scenario, parse_scenario
from pingpong_irl.studies.simulation_cache import cached_simulation
from pingpong_irl.testing.styles import style_scenario

REPO = Path(__file__).resolve().parents[1]
SIZES = (400, 200, 100, 50)


def scenarios() -> dict:
    """Give {name: (strokes, groups, baseline)} for the three style scenarios, simulating what is not cached."""
    styles_toml = REPO / "simulator" / "styles.toml"
    made = {"styles.toml": (load_scenario(styles_toml),
                            tomllib.loads(styles_toml.read_text())["meta"]["style_groups"], ["opponent", "random"])}
    for name, (per, rallies, seed) in {"18 players, ~100 strokes": (6, 45, 3),
                                       "12 players, ~400 strokes": (4, 180, 5)}.items():
        data = style_scenario(per, rallies, seed=seed)
        made[name] = (parse_scenario(data, name=name), data["meta"]["style_groups"], ["opponent", "random"])
    out = {}
    for name, (scenario, groups, baseline) in made.items():
        result = cached_simulation(scenario, n_jobs=2)[0]
        out[name] = (result.strokes, groups, baseline, result.truth["players"])
    return out


def scores(result, groups) -> dict:
    players = list(groups)
    truth = [groups[p] for p in players]
    labels = result.labels[players]
    return {"K": result.n_clusters, "ARI": adjusted_rand_index(truth, labels), "aNID": anid(truth, labels)}


def dpgmm_variants(sets, groups) -> list[dict]:
    from sklearn.cluster import KMeans

    players = list(groups)
    means = np.stack([sets.candidates[sets.player == p, 0].mean(axis=0) for p in players])
    km = KMeans(3, n_init=10, random_state=0).fit_predict(means)
    rows = [{"variant": "k-means, K = 3 given, mean features (reference)", "K": 3,
             "ARI": adjusted_rand_index([groups[p] for p in players], km),
             "aNID": anid([groups[p] for p in players], km)}]
    variants = {
        "mean features, raw 20 dims, full covariance": dict(reduce=None, covariance_type="full"),
        "weights, raw 20 dims, full covariance": dict(representation="weights", reduce=None, covariance_type="full"),
        "weights, raw 20 dims, spherical, noise prior": dict(representation="weights", reduce=None,
                                                             noise_prior=True),
        "weights, PCA 3, spherical": dict(representation="weights", reduce="pca"),
        "RE (Hoeffding ε) weights, noise-adjusted 3, spherical": dict(representation="re"),
        "weights, noise-adjusted 3, spherical": dict(representation="weights"),
        "weights, noise-adjusted (auto), spherical": dict(representation="weights", n_components="auto"),
        "mean features, PCA 3, spherical": dict(reduce="pca"),
        "mean features, noise-adjusted (auto), spherical": dict(n_components="auto"),
        "mean features, noise-adjusted 3, spherical (default)": dict(),
    }
    for name, params in variants.items():
        model = DPGMMClustering(random_state=0, **params).fit(sets, players)
        rows.append({"variant": name, **scores(model.result_, groups),
                     "dims": model.result_.diagnostics["dimensions"]})
    return rows


def dpm(sets, groups, sweeps, **params):
    started = time.perf_counter()
    result = DPMIRL(n_sweeps=sweeps, progress=False, random_state=0, **params).fit(sets, list(groups)).result_
    d = result.diagnostics
    return {**scores(result, groups), "P(K)": _k(result), "R̂ log post": d["rhat_log_posterior"],
            "R̂ K": d["rhat_n_clusters"], "minutes": (time.perf_counter() - started) / 60}


def subsample(strokes, fraction: float, seed: int):
    """Give the strokes of a random share ``fraction`` of every match's rallies."""
    rng = np.random.default_rng(seed)
    keys = strokes[["match_id", "rally_id"]].drop_duplicates().reset_index(drop=True)
    keys["u"] = rng.random(len(keys))
    by_match = keys.groupby("match_id", observed=True)["u"]
    keep = keys[by_match.rank(method="first") <= np.maximum(1, np.round(fraction * by_match.transform("size")))]
    marked = strokes.merge(keep[["match_id", "rally_id"]].assign(_keep=True), on=["match_id", "rally_id"],
                           how="left")
    return strokes[marked["_keep"].eq(True).to_numpy()].reset_index(drop=True)


def _k(result) -> str:
    p = result.k_posterior[result.k_posterior > 0.005]
    return ", ".join(f"{int(k)}: {v:.2f}" for k, v in p.items())


def table(rows: list[dict]) -> str:
    frame = pd.DataFrame(rows)

    def cell(v, whole: bool) -> str:
        if v is None or (isinstance(v, float) and np.isnan(v)):
            return "-"
        if isinstance(v, float):
            return str(int(v)) if whole else (f"{v:.2f}" if abs(v) >= 0.1 or v == 0 else f"{v:.2g}")
        return str(v)

    def integral(column) -> bool:
        """Counts print as whole numbers (a column of counts turns float where a row has none)."""
        return column in ("K", "dims") or all(isinstance(v, int) for v in frame[column])

    whole = {c: integral(c) for c in frame.columns}
    head = "| " + " | ".join(frame.columns) + " |\n|" + "---|" * len(frame.columns) + "\n"
    return head + "\n".join("| " + " | ".join(cell(row[c], whole[c]) for c in frame.columns) + " |"
                            for _, row in frame.iterrows()) + "\n"


def sony(data: Path, sweeps: int) -> str:
    from pingpong_irl.loaders import load_sony_ace

    path = data / "sony_ace" / "match_data.csv"
    if not path.exists():
        return f"The Sony Ace data were not found (looked for {path.name} under the data folder): not measured.\n"
    strokes, _ = load_sony_ace(path)
    players = sorted(set(strokes["hitter"].astype(str)))
    sets = candidate_sets(strokes, players, 1, random_state=0)
    counts = pd.Series(sets.player).value_counts()
    text = [f"{len(players)} players ({', '.join(f'{p} {counts.get(p, 0)}' for p in players)} non-serve shots), "
            f"{len(sets.names)} features available ({', '.join(sets.names)}).\n"]
    fits = {"dpgmm": DPGMMClustering(random_state=0).fit(sets, players).result_,
            "dpm-irl": DPMIRL(n_sweeps=sweeps, progress=False, random_state=0).fit(sets, players).result_,
            "dpm-irl without split-merge": DPMIRL(n_sweeps=sweeps, split_merge=0, progress=False,
                                                  random_state=0).fit(sets, players).result_,
            "em": EMIRL(random_state=0).fit(sets, players).result_}
    rows = []
    for name, result in fits.items():
        robot = [p for p in players if "robot" in p.lower()]
        alone = (None if not robot else
                 bool((result.labels == result.labels[robot[0]]).sum() == 1))
        rows.append({"method": name, "K": result.n_clusters, "P(K)": _k(result),
                     "clusters": "; ".join(", ".join(m) for m in result.clusters().values()),
                     "robot alone": "-" if alone is None else ("yes" if alone else "no")})
    text.append(table(rows))
    co = fits["dpm-irl"].coassignment
    text.append("\nDPM-IRL posterior co-assignment:\n\n" + table(
        [{"": p, **{q: float(v) for q, v in co.loc[p].items()}} for p in co.index]))
    weights = fits["dpm-irl"].weights
    top = []
    for label, members in fits["dpm-irl"].clusters().items():
        w = weights.xs(label, level="cluster")
        for name in w["per_std"].abs().sort_values(ascending=False).index[:4]:
            top.append({"cluster": f"{label} ({', '.join(members)})", "feature": name,
                        "per std": float(w.at[name, "per_std"]),
                        "95 % interval": f"[{w.at[name, 'per_std_low']:+.2f}, {w.at[name, 'per_std_high']:+.2f}]"})
    text.append("\nDPM-IRL cluster rewards, the four largest weights per std:\n\n" + table(top))
    return "\n".join(text)


def speed(bench: dict) -> str:
    machine = bench["machine"]
    rows = [{"players": r["players"], "windows each": r["windows_per_player"], "dpgmm s": r["dpgmm_s"],
             f"dpm-irl s ({r['dpm_irl_sweeps']} sweeps, 1 chain)": r["dpm_irl_s"],
             "dpm-irl ms per sweep": r["dpm_irl_per_sweep_ms"], "em s": r["em_s"]} for r in bench["methods"]]
    lik = [{"players": r["players"], "windows each": r["windows_per_player"], "rewards": r["rewards"],
            "loop s": r["reference_loop_s"], "vectorised float64 s": r["vectorised_float64_s"],
            "vectorised float32 s": r["vectorised_float32_s"], "ratio float64": r["ratio_float64"],
            "ratio float32": r["ratio_float32"]} for r in bench["likelihood"]]
    t = bench["target"]
    cpu = f", {t['fit_cpu_s']:.1f} s of CPU" if "fit_cpu_s" in t else ""
    during = (f", load average {t['load_average_during'][0]:.1f} at its end" if "load_average_during" in t else "")
    prof = bench.get("profile")
    profile_text = "" if prof is None else (
        f"\nWhere a chain's time goes at the target size ({prof['sweeps']} sweeps under cProfile, "
        f"{prof['ms_per_sweep']:.0f} ms per sweep with the profiler's overhead; shares of the chain's time, "
        "the candidate products being part of the moves above them):\n\n"
        + table([{"part": k, "share": v} for k, v in prof.items() if k not in ("sweeps", "chain_s", "ms_per_sweep")]))
    return (f"Load average {machine['load_average_before'][0]:.1f} before and {machine['load_average_after'][0]:.1f} "
            f"after the run on {machine['cpus']} cores (figures above 2 mean other work shared the cores, so "
            f"times are slower than on a quiet machine).\n\n" + table(rows) +
            "\nThe (players × rewards) log-likelihood matrix, vectorised against the plain loop over players and "
            "rewards (same run):\n\n" + table(lik) +
            f"\nTarget: {t['players']} players × {t['windows_per_player']} windows, {t['sweeps']} sweeps of one "
            f"chain: {t['chain_s']:.1f} s in the chain ({t['fit_s']:.1f} s for the whole fit{cpu}{during}; target "
            f"{t['target_s']:.0f} s).\n" + profile_text)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--shared", type=Path, default=Path(os.environ.get("PINGPONG_IRL_DATA",
                                                                             REPO.parent / "shared" / "data")))
    parser.add_argument("--bench", type=Path, help="JSON printed by benchmarks/cluster.py")
    parser.add_argument("--sweeps", type=int, default=400, help="DPM-IRL sweeps per chain (default 400)")
    parser.add_argument("--out", type=Path, default=REPO / "docs" / "clustering.md")
    parser.add_argument("--figures", type=Path, help="JSON of the measured rows, written part by part; the parts it "
                                                    "holds already are not measured again")
    parser.add_argument("--render-only", action="store_true", help="write the page from --figures as they are")
    args = parser.parse_args(argv)
    warnings.simplefilter("ignore")
    figures = json.loads(args.figures.read_text()) if args.figures and args.figures.exists() else {}

    def save():
        if args.figures:
            args.figures.write_text(json.dumps(figures, indent=2, default=float), encoding="utf-8")

    if not args.render_only:
        measure(args, figures, save)
    missing = "Not measured in this run.\n"
    sections = {"dpgmm": "\n".join(f"**{name}**\n\n" + table(rows) for name, rows in figures["dpgmm"].items())
                if "dpgmm" in figures else missing,
                **{key: table(figures[key]) if key in figures else missing for key in ("dpm", "moves", "shrink")},
                "shrink_summary": shrink_summary(figures["shrink"]) if "shrink" in figures else "",
                "sony": figures.get("sony", missing),
                "speed": (speed(json.loads(args.bench.read_text())) if args.bench else
                          "Not measured in this run (pass --bench with the JSON of benchmarks/cluster.py).\n")}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(render(sections, args.sweeps), encoding="utf-8")
    print(f"wrote {args.out}")
    return 0


def measure(args, figures: dict, save) -> dict:
    """Fill ``figures`` with what is not there yet (DP-GMM variants, DPM-IRL and EM, moves, shrinking strokes,
    Sony Ace), calling ``save`` after each part."""
    data = scenarios()
    sets = {name: candidate_sets(s, list(g), 1, baseline=b, random_state=0) for name, (s, g, b, _) in data.items()}
    if "dpgmm" not in figures:
        figures["dpgmm"] = {name: dpgmm_variants(sets[name], g) for name, (_, g, _, _) in data.items()}
        save()
    if "dpm" not in figures:
        figures["dpm"] = _dpm_rows(data, sets, args.sweeps)
        save()
    if "moves" not in figures:
        figures["moves"] = _move_rows(data, sets, args.sweeps)
        save()
    if "shrink" not in figures:
        figures["shrink"] = _shrink_rows(data, args.sweeps)
        save()
    if "sony" not in figures:
        figures["sony"] = sony(args.shared, args.sweeps)
        save()
    return figures


def _dpm_rows(data, sets, sweeps) -> list[dict]:
    rows = []
    for name, (_, groups, _, _) in data.items():
        for label, params in (("exact posterior", {"coarsening": None}), ("coarsening a = 30", {"coarsening": 30.0}),
                              ("coarsening a = 100 (default)", {})):
            rows.append({"scenario": name, "method": f"DPM-IRL, {label}",
                         **dpm(sets[name], groups, sweeps, **params)})
        for criterion in ("bic", "heldout"):
            result = EMIRL(criterion=criterion, random_state=0).fit(sets[name], list(groups)).result_
            rows.append({"scenario": name, "method": f"EM, K by {criterion} (a = 100)", **scores(result, groups),
                         "P(K)": _k(result)})
    return rows


def _move_rows(data, sets, sweeps) -> list[dict]:
    moves = []
    for name in ("styles.toml", "18 players, ~100 strokes"):
        groups = data[name][1]
        for label, params in (("split-merge and birth-death", {}),
                              ("birth-death only", {"split_merge": 0}),
                              ("neither (algorithm 8 alone)", {"split_merge": 0, "birth_death": False})):
            model = DPMIRL(n_sweeps=sweeps, progress=False, random_state=0, **params)
            result = model.fit(sets[name], list(groups)).result_
            row = {"scenario": name, "moves": label}
            for sweep in (10, 40, 100, 200):
                row[f"K after {sweep} sweeps"] = " / ".join(str(int(t.n_clusters[sweep - 1])) for t in model.traces_)
            moves.append({**row, **scores(result, groups)})
    return moves


STYLE_FEATURES = ("edge_side", "edge_end", "opp_distance", "opp_motion", "ball_speed", "angle_lateral",
                  "angle_elevation", "elbow_distance", "smash")
"""The features the styles differ in (cells and outcomes left out of the weight comparison)."""


def _cosine(estimate: np.ndarray, truth: np.ndarray) -> float:
    norm = np.linalg.norm(estimate) * np.linalg.norm(truth)
    return float(estimate @ truth / norm) if norm > 0 else 0.0


def weight_agreement(sets, players, truth: dict, result=None) -> float:
    """Give the mean over players of the cosine between the estimated and the true weights per std, style features.

    ``result`` None: each player's own fit (its posterior mode alone); else the reward of its cluster.
    """
    names = [n for n in sets.names if n in STYLE_FEATURES]
    std = sets.scale.loc[names, "std"].to_numpy()
    where = [list(sets.names).index(n) for n in names]
    own = None if result is not None else player_vectors(sets, players, "weights", bootstrap=0)[0]
    values = []
    for n, player in enumerate(players):
        true = np.array([truth[player]["weights"].get(f, 0.0) for f in names]) * std
        if result is None:
            estimate = own[n, where]
        else:
            table = result.weights.xs(result.labels[player], level="cluster")
            estimate = table.loc[names, "per_std"].to_numpy()
        values.append(_cosine(estimate, true))
    return float(np.mean(values))


def _shrink_rows(data, sweeps) -> list[dict]:
    strokes, groups, baseline, truth = data["12 players, ~400 strokes"]
    shrink = []
    for size in SIZES:
        part = subsample(strokes, size / SIZES[0], seed=size)
        shots = part[part["hitter"].isin(list(groups)) & (part["stroke_index"] > 0)]["hitter"].value_counts()
        part_sets = candidate_sets(part, list(groups), 1, baseline=baseline, random_state=0)
        row = {"target strokes": size, "median shots per player": int(shots.median()),
               "own-fit cos": weight_agreement(part_sets, list(groups), truth)}
        for method, model in (("dpgmm", DPGMMClustering(random_state=0)),
                              ("dpm-irl", DPMIRL(n_sweeps=sweeps, progress=False, random_state=0)),
                              ("em", EMIRL(random_state=0))):
            result = model.fit(part_sets, list(groups)).result_
            s = scores(result, groups)
            row.update({f"{method} K": s["K"], f"{method} ARI": s["ARI"], f"{method} aNID": s["aNID"]})
            if method != "em":
                row[f"{method} cos"] = weight_agreement(part_sets, list(groups), truth, result)
        shrink.append(row)
    return shrink


def shrink_summary(rows: list[dict]) -> str:
    """Say, from the shrinking-strokes rows, down to which size each method keeps the styles (ARI ≥ 0.9)."""
    parts = []
    for method in ("dpgmm", "dpm-irl", "em"):
        kept = [r["target strokes"] for r in rows if r[f"{method} ARI"] >= 0.9 and r[f"{method} K"] == 3]
        worst = min(rows, key=lambda r: r[f"{method} ARI"])
        parts.append(f"{method} finds K = 3 with ARI ≥ 0.9 at {', '.join(map(str, kept)) or 'no size'} target strokes "
                     f"(lowest ARI {worst[f'{method} ARI']:.2f}, at {worst['target strokes']})")
    return "Measured: " + "; ".join(parts) + ".\n"


def render(s: dict, sweeps: int) -> str:
    return f"""# Style clustering: measured figures

Generated by `analysis/cluster_study.py` (speed by `benchmarks/cluster.py`); do not edit by hand.
Simulated scenarios: `simulator/styles.toml` (nine players, three styles, H = 2) and two made by
`pingpong_irl.testing.style_scenario` (the same three styles, each player's weights scaled by its own
factors 1 + 0.25 z, H = 1). Candidate sets at H = 1, 32 alternatives per shot, every documented
feature; DPM-IRL with two chains of {sweeps} sweeps (half burn-in), α = 1, σ = 1. K is the number of
clusters of the partition each method reports, ARI the adjusted Rand index and aNID the adjusted
normalised information distance (0 is perfect) against the true styles.

## DP-GMM: what makes the fast path work

Over the raw 20-dimensional vectors the Dirichlet-process mixture places components on noise
(too many clusters). Per-player weights at these sizes are too noisy for it in every projection
tried; the players' mean features, projected onto the 3 directions in which players differ most
relative to their own estimation noise (noise-adjusted components; plain principal components
do as well here), recover the styles. The default (the last row) was chosen on these scenarios.
k-means given K = 3 is the reference.

{s["dpgmm"]}
## DPM-IRL: the exact posterior against the coarsened one, and the EM baseline

Players of one style here share a style but not identical weights, so with enough shots the exact
posterior can tell them apart and split a style. The coarsened likelihood (each player's likelihood
to the power a/(a + n), Miller & Dunson 2019) bounds how much one player's shots can weigh. On the
simulator before set-ups paid, the exact posterior split styles (K = 4 to 6); on the current one it
keeps the three styles in all three scenarios (rows below), while a = 30 merges two styles of
`styles.toml`: the default a = 100 is kept, the coarsening now matters less than it did.

Since the simulator makes set-ups pay (a stretched stroke loses its topspin, the receiver is off
balance), the attackers and placers of `styles.toml` (about 110–130 non-serve shots each) are
harder to tell apart from their shots at H = 1. Laplace approximations of the marginal likelihood,
coarsened at a = 100, put the true three styles only 4.2 nats above attackers and placers merged
(29 nats without coarsening); the CRP prior (α = 1) favours the merged 6 + 3 partition by 3.4 nats,
so the coarsened posterior itself is nearly balanced between K = 2 and K = 3. Before the split-merge
moves, the two chains then settled one at K = 2 and one at K = 3 (split-R̂ infinite) and the MAP
sample was the merged one (K = 2, ARI 0.50): once two styles share a cluster reward between them,
no single player gains by leaving it, so one-player moves cannot undo the merge. The fault was the
sampler's mixing, not the scenario (k-means and DP-GMM still separate the styles perfectly), so the
fix is in the method: split-merge moves of whole groups (`split_merge` proposals per sweep).

{s["dpm"]}
Starting from every player alone, how fast the two chains reach the partition, with and
without the split-merge and birth–death moves (K of each chain):

{s["moves"]}
## As the strokes per player shrink

The 12-player scenario with each match's rallies subsampled (the shares 1, 1/2, 1/4, 1/8). The
"cos" columns compare weights: the mean over players of the cosine between the estimated and the
true weights per std over the style features ({", ".join(STYLE_FEATURES)}; cells and outcomes left
out), for each player's own fit ("own-fit", what DP-GMM's weight representation clusters) and for
the reward of the player's cluster (pooled over its members) under DP-GMM's and DPM-IRL's partitions.

{s["shrink"]}
{s["shrink_summary"]}
## Sony Ace: seven humans and the robot

As it comes out, not tuned. Fitted alone, every Sony player's RE reward has `won` above `lost`
(`docs/rewards.md`), but with 73 to 166 shots per human most style weights' intervals cover 0, so the
styles below rest on weak evidence.

{s["sony"]}
## Speed

{s["speed"]}"""


if __name__ == "__main__":
    raise SystemExit(main())

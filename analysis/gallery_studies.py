"""Straightforward versions of the horizon, skill and style studies, for the figure gallery.

They produce the result shapes the ``horizons``, ``classify`` and ``cluster`` commands
write, from simulated strokes, with the simplest procedure docs/design.md §6 describes for each.
They exist so that the gallery draws computed numbers; the studies of
``pingpong_irl.studies`` are the reference implementations.
"""

from __future__ import annotations

import warnings

import numpy as np
import pandas as pd
from sklearn.metrics import roc_auc_score

import pingpong_irl as pp
from pingpong_irl.irl import make_estimator
from pingpong_irl.irl.bootstrap import group_mean_interval

HORIZONS = (1, 2, 3)
PROXIES = ("opp_distance", "edge_side")
"""Features that stand in for future value (docs/design.md §5): left out of the second horizon feature set."""
RESAMPLES = 500


def rally_key(strokes: pd.DataFrame) -> np.ndarray:
    return (strokes["match_id"].astype(str) + "/" + strokes["rally_id"].astype(str)).to_numpy()


def horizon_study(strokes: pd.DataFrame, experts: list[str], novices: list[str], seed: int = 0) -> dict:
    """Held-out log-likelihood of the experts' shots (RE sampled, half the rallies held out), reward difference
    and AUC of experts' against novices' held-out strokes under the learned reward, per H and feature set."""
    key = rally_key(strokes)
    rallies = np.unique(key)
    rng = np.random.default_rng(seed)
    held = np.isin(key, rng.choice(rallies, size=len(rallies) // 2, replace=False))
    train, test = strokes[~held], strokes[held]
    test_key = pd.Series(key[held], index=test.index)
    all_features = [n for n in pp.FEATURE_NAMES if n in pp.compute_features(strokes).values.columns]
    sets = {"all features": all_features, "without proxies": [n for n in all_features if n not in PROXIES]}
    out = {}
    for name, features in sets.items():
        rows, per_shot = [], {}
        for h in HORIZONS:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                est = pp.RelativeEntropyIRL(horizon=h, features=features, random_state=0).fit(train, experts)
                shots = est.log_likelihood(test, experts, per_stroke=True, random_state=1).dropna()
            per_shot[h] = shots
            mean, low, high = group_mean_interval(shots.to_numpy(), test_key[shots.index].to_numpy(), RESAMPLES,
                                                  np.random.default_rng(0))
            reward = est.reward(test)
            hitter = test.loc[reward.index, "hitter"].astype(str)
            pick = hitter.isin(experts + novices) & reward.notna()
            label = hitter[pick].isin(experts).to_numpy()
            rows.append({"horizon": h, "heldout_loglik": mean, "heldout_loglik_ci": [low, high],
                         "reward_difference": float(reward[pick][label].mean() - reward[pick][~label].mean()),
                         "auc": float(roc_auc_score(label, reward[pick].to_numpy()))})
        best = max(rows, key=lambda r: r["heldout_loglik"])["horizon"]
        clear = True
        for h in HORIZONS:
            if h == best:
                continue
            common = per_shot[best].index.intersection(per_shot[h].index)
            _, low, _ = group_mean_interval((per_shot[best][common] - per_shot[h][common]).to_numpy(),
                                            test_key[common].to_numpy(), RESAMPLES, np.random.default_rng(0))
            clear &= low > 0
        out[name] = {"best_horizon": best if clear else None, "by_horizon": rows,
                     "feature_sets": {name: features},
                     "diagnostics": {"held_out_rallies": int(len(rallies) // 2), "experts": experts}}
    return out


def skill_study(strokes: pd.DataFrame, experts: list[str], novices: list[str]) -> dict:
    """Leave one player out: MMS (H = 1) experts against novices without the player, the player's mean reward as
    its score, the midpoint of the training groups' mean scores as the threshold; ball speed as a baseline."""
    key = pd.Series(rally_key(strokes), index=strokes.index)
    players, thresholds = {}, []
    speed = np.sqrt(strokes["vx"] ** 2 + strokes["vy"] ** 2 + strokes["vz"] ** 2)
    for player in experts + novices:
        e = [p for p in experts if p != player]
        n = [p for p in novices if p != player]
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            est = make_estimator("mms", horizon=1, random_state=0).fit(strokes, e, n)
        reward = est.reward(strokes).dropna()
        hitter = strokes.loc[reward.index, "hitter"].astype(str)
        threshold = 0.5 * (reward[hitter.isin(e)].mean() + reward[hitter.isin(n)].mean())
        own = reward[hitter == player]
        score, low, high = group_mean_interval(own.to_numpy(), key[own.index].to_numpy(), RESAMPLES,
                                               np.random.default_rng(0))
        players[player] = {"label": "expert" if player in experts else "novice", "score": score,
                           "score_ci": [low, high], "predicted": "expert" if score > threshold else "novice",
                           "fold_threshold": float(threshold)}
        thresholds.append(threshold)
    baseline = {}
    for player in experts + novices:
        own = speed[strokes["hitter"].astype(str) == player]
        baseline[player] = {"label": players[player]["label"], "score": float(own.mean()), "score_ci": None}
    cut = 0.5 * (np.mean([baseline[p]["score"] for p in experts]) + np.mean([baseline[p]["score"] for p in novices]))
    for entry in baseline.values():
        entry["predicted"] = "expert" if entry["score"] > cut else "novice"
    return {**_scores(players), "threshold": float(np.mean(thresholds)), "players": players,
            "baselines": {"mean ball speed": {**_scores(baseline), "threshold": float(cut), "players": baseline}}}


def style_study(player_fits: dict[str, dict], seed: int = 0, draws: int = 4000, dims: int = 3) -> dict:
    """A Dirichlet-process Gaussian mixture over per-player weights; co-assignment Σₖ pᵢₖ pⱼₖ from its
    responsibilities, the number of clusters' distribution from assignments drawn from them.

    The weights (per std) are standardised across players and reduced to their first ``dims`` principal
    components (nine players cannot fill a 20-dimensional mixture); each cluster's spread is kept at least
    a tenth of the players' mean variance (``reg_covar``), so that one player alone is not a cluster for free.
    """
    from sklearn.decomposition import PCA
    from sklearn.mixture import BayesianGaussianMixture
    from sklearn.preprocessing import StandardScaler

    table = pd.DataFrame({p: {n: w["per_std"] for n, w in f["weights"].items()} for p, f in player_fits.items()}).T
    table = table.dropna(axis=1)
    table = table.loc[:, table.std() > 1e-9]
    points = PCA(n_components=min(dims, len(table) - 1)).fit_transform(StandardScaler().fit_transform(table))
    model = BayesianGaussianMixture(n_components=min(len(table), 6), covariance_type="spherical",
                                    weight_concentration_prior_type="dirichlet_process",
                                    weight_concentration_prior=1.0, max_iter=2000, random_state=seed,
                                    reg_covar=0.1 * float(points.var(axis=0).mean())).fit(points)
    resp = model.predict_proba(points)
    labels = resp.argmax(axis=1)
    used = {k: str(i) for i, k in enumerate(dict.fromkeys(labels))}
    rng = np.random.default_rng(seed)
    cumulative = resp.cumsum(axis=1)
    sampled = (rng.random((draws, len(table), 1)) > cumulative[None]).sum(axis=2)
    counts = pd.Series([len(set(row)) for row in sampled]).value_counts(normalize=True).sort_index()
    clusters = {}
    for k, name in used.items():
        members = table.index[labels == k]
        mean = table.loc[members].mean()
        clusters[name] = {f: {"per_std": float(v), "raw": None, "ci": None} for f, v in mean.items()}
    together = (resp @ resp.T).clip(0, 1)
    np.fill_diagonal(together, 1.0)  # a player always shares its own cluster
    return {"n_clusters": len(used), "assignments": {p: used[k] for p, k in zip(table.index, labels, strict=True)},
            "coassignment": {"players": list(table.index), "matrix": together.tolist()},
            "clusters": clusters, "k_posterior": {int(k): float(v) for k, v in counts.items()},
            "diagnostics": {"method": "dpgmm", "features": list(table.columns), "components": int(points.shape[1]),
                            "converged": bool(model.converged_)}}


def _scores(players: dict) -> dict:
    label = np.array([p["label"] == "expert" for p in players.values()])
    score = np.array([p["score"] for p in players.values()])
    predicted = np.array([p["predicted"] == "expert" for p in players.values()])
    return {"accuracy": float((predicted == label).mean()), "auc": float(roc_auc_score(label, score))}

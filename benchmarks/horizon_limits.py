"""Benchmark: what limits the horizon study: can a shot's payoff on the player's next shot be learned from the table?

A far-sighted player's set-up pays on its next shot (a winner far more often). The
horizon study sees that payoff only through its continuation: a regression of what the
player's next shots hold on the stroke's (state, shot) inputs (``pingpong_irl.irl.continuation``).
Per twin of ``twins.toml`` (seeds as given, the simulation cache shared with
``benchmarks/horizons.py``), this measures the out-of-fold R² (3 rally folds) of "the
player's next shot is a winner" (0 when the rally ends before it) among its returned
shots, predicted from:

* ``table_quadratic``: the estimator's own inputs (the stroke's state columns and its shot:
  bounce x, y, speed, elevation) in a quadratic ridge regression, as the continuation does;
* ``table_neighbours``: the same inputs, the mean over the player's own returned shots in the
  most similar (state, shot) (k-NN, k = √m, the continuation's reference model);
* ``table_boosted``: the same inputs, gradient-boosted trees (any smooth function of them);
* ``receiver_comfort``: the simulator's truth of how comfortable the receiver was on its
  return (the ``comfort`` column, which no recording holds), boosted;
* ``planner_next``: the planner's own winner chance of the next shot as it chose it
  (``planned_p_winner``), the ceiling.

    python benchmarks/horizon_limits.py [--seeds 1 2]
"""

from __future__ import annotations

import argparse
import json

import numpy as np
import pandas as pd
from sklearn.ensemble import HistGradientBoostingRegressor
from sklearn.linear_model import RidgeCV
from sklearn.model_selection import GroupKFold, cross_val_predict
from sklearn.neighbors import KNeighborsRegressor
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import PolynomialFeatures, StandardScaler

from pingpong_irl.irl.continuation import default_neighbors
from pingpong_irl.irl.states import stroke_states
from pingpong_irl.studies.simulation_cache import cached_simulation
from pingpong_irl.table import hitter_side_sign

TWINS = {1: "twin_h1", 2: "twin_h2", 3: "twin_h3"}


def payoff_table(strokes: pd.DataFrame, player: str) -> pd.DataFrame:
    """Give the player's returned non-serve shots with their inputs and whether its next shot was a winner."""
    frame = strokes.sort_values(["match_id", "rally_id", "stroke_index"]).reset_index(drop=True)
    states = stroke_states(frame).values.reset_index(drop=True)
    key = frame["match_id"].astype(str) + "/" + frame["rally_id"].astype(str)
    same = lambda k: np.r_[(key.to_numpy()[k:] == key.to_numpy()[:-k]), np.zeros(k, bool)]  # noqa: E731
    outcome = frame["outcome"].astype(str).to_numpy()
    nxt2 = np.r_[outcome[2:], ["", ""]]
    sign = hitter_side_sign(frame["hit_x"].to_numpy(float), frame["vx"].to_numpy(float))
    v = frame[["vx", "vy", "vz"]].to_numpy(float)
    shot = pd.DataFrame({"aim_x": sign * frame["bounce_x"], "aim_y": sign * frame["bounce_y"],
                         "speed": np.linalg.norm(v, axis=1),
                         "elevation": np.arctan2(v[:, 2], np.hypot(v[:, 0], v[:, 1]))})
    own = ((frame["hitter"].astype(str) == player) & (frame["stroke_index"] > 0) & (outcome == "in")
           & same(1)).to_numpy()
    out = pd.concat([states, shot], axis=1)[own].copy()
    out["next_winner"] = (same(2) & (nxt2 == "winner"))[own].astype(float)
    out["receiver_comfort"] = np.r_[frame["comfort"].to_numpy(float)[1:], np.nan][own]
    out["planner_next"] = np.where(same(2), np.r_[frame["planned_p_winner"].to_numpy(float)[2:], np.nan, np.nan],
                                   0.0)[own]
    out["rally"] = key[own].to_numpy()
    return out


def r2(y: np.ndarray, pred: np.ndarray) -> float:
    return float(1.0 - np.sum((y - pred) ** 2) / np.sum((y - y.mean()) ** 2))


def limits(table: pd.DataFrame) -> dict:
    """Give the out-of-fold R² of each predictor of the next-shot winner (see the module docstring)."""
    y = table["next_winner"].to_numpy()
    groups = table["rally"].to_numpy()
    folds = GroupKFold(n_splits=3)
    inputs = table.drop(columns=["next_winner", "receiver_comfort", "planner_next", "rally"])
    inputs = inputs.loc[:, inputs.std() > 0].fillna(inputs.mean())
    quadratic = make_pipeline(StandardScaler(), PolynomialFeatures(2), RidgeCV(alphas=np.geomspace(1e-3, 1e5, 17)))
    boosted = HistGradientBoostingRegressor(max_iter=200, learning_rate=0.05, random_state=0)
    out = {"shots": int(len(y)), "next_winner_rate": round(float(y.mean()), 3)}
    out["table_quadratic"] = round(r2(y, cross_val_predict(quadratic, inputs, y, groups=groups, cv=folds)), 3)
    neighbours = make_pipeline(StandardScaler(), KNeighborsRegressor(n_neighbors=default_neighbors(len(y))))
    out["table_neighbours"] = round(r2(y, cross_val_predict(neighbours, inputs, y, groups=groups, cv=folds)), 3)
    out["table_boosted"] = round(r2(y, cross_val_predict(boosted, inputs, y, groups=groups, cv=folds)), 3)
    comfort = table[["receiver_comfort"]].fillna(1.0)
    out["receiver_comfort"] = round(r2(y, cross_val_predict(boosted, comfort, y, groups=groups, cv=folds)), 3)
    out["planner_next"] = round(r2(y, table["planner_next"].fillna(0.0).to_numpy()), 3)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[1, 2])
    args = parser.parse_args()
    results = {}
    for seed in args.seeds:
        strokes = cached_simulation("twins", seed=seed)[0].strokes
        results[str(seed)] = {f"H{h}": limits(payoff_table(strokes, player)) for h, player in TWINS.items()}
    print(json.dumps({"benchmark": "horizon_limits", "scenario": "twins", "r2_of_next_shot_winner": results},
                     indent=2))


if __name__ == "__main__":
    main()

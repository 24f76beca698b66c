"""Benchmark: what planning pays in the simulator, with twins that differ only in their horizon.

For a scenario, a subject and its opponent, the subject's profile is played at H = 1, 2
and 3 (everything else the same) against the same opponent, rally for rally on the same
random streams (common random numbers). Prints JSON with, per scenario:

* ``points_per_100``: rallies won per 100 at each horizon;
* ``gain_per_100``: H = 2 and H = 3 over H = 1, with a 95 % interval (paired by rally);
* ``kl_nats``: the KL divergence of the H = 3 twin's shot distribution from the H = 1 twin's
  (placement cell × speed bin, failed balls a cell of their own, add-half smoothing);
* ``setup_share``: share of the subject's returned balls that leave the receiver
  uncomfortable (comfort < 0.6 on its return), and the subject's winner rate on its next
  shot after one and after any other returned ball; the winner and error rates of its fast
  shots from low balls (≥ 15 m/s from below 0.3 m, tries for a winner straight away) and of
  its other shots from low balls;
* ``mean_rally_length`` (strokes) and the planner's speed (strokes per CPU second);
* ``oracle_separation``: how well the simulator's own planner tells the twins apart, the
  ceiling of any horizon estimate: per twin, the mean per-shot log-likelihood lead of its
  true horizon over each other horizon on the very candidate sets it chose from (95 %
  interval by rally), and the shots a 95 % interval above 0 needs at that lead.

    python benchmarks/planning.py [--rallies 600] [--seed 3] [--scenarios twins paper]
"""

from __future__ import annotations

import argparse
import json
import os
import time
from dataclasses import replace

import numpy as np
import pandas as pd

from pingpong_irl.ballistics import launch_table
from pingpong_irl.features import CELL_FEATURES, compute_features
from pingpong_irl.sim import Match, builtin_scenario, deciding, planning, simulate

SUBJECTS = {"twins": ("twin_h1", "opponent"), "paper": ("expert_1", "opponent")}
"""Subject and opponent of each scenario; the subject's own horizon is replaced by 1, 2 and 3."""
SETUP_COMFORT = 0.6
"""A returned ball that leaves the receiver below this comfort counts as a set-up."""
FAST_SHOT = 15.0
"""A shot from a low ball at least this fast [m/s] counts as a try for a winner straight away."""
LOW_BALL = 0.3
"""Hit height [m] over the table below which a ball is low (no set-up made it sit up)."""
SPEED_BINS = (10.0, 15.0, 20.0)
"""Edges [m/s] of the speed bins of the shot distribution."""


def twin_run(name: str, horizon: int, rallies: int, seed: int) -> tuple[pd.DataFrame, float]:
    """Give (strokes, CPU seconds) of the subject at ``horizon`` against its opponent."""
    scenario = builtin_scenario(name)
    subject, opponent = SUBJECTS[name]
    players = dict(scenario.players)
    players[subject] = replace(players[subject], horizon=horizon)
    scenario = replace(scenario, players={subject: players[subject], opponent: players[opponent]},
                       matches=(Match((subject, opponent), rallies),))
    start = time.process_time()
    strokes = simulate(scenario, seed=seed).strokes
    return strokes, time.process_time() - start


class OracleLog:
    """Record, for the subject's shots, the log-probability of the chosen candidate under every horizon's planner.

    Wraps the planner's decisions (many rallies' shots at a time, serves left out); the wrapped
    choices are the original ones (same draws), the other horizons value the same candidates
    (their look-ahead draws nothing).
    """

    def __init__(self, subject: str):
        self.subject, self.rows, self.original = subject, [], deciding.decide

    def __enter__(self) -> OracleLog:
        def decide(decisions, n_lookahead):
            choices = self.original(decisions, n_lookahead)
            for decision, choice in zip(decisions, choices, strict=True):
                hitter, receiver = decision.hitter, decision.receiver
                if decision.shots is not None or hitter.id != self.subject or not np.isfinite(
                        choice.values[choice.index]):
                    continue
                usable = choice.shots.feasible & np.isfinite(choice.values)
                row = {}
                for h in (1, 2, 3):
                    values, _ = planning.window_values(choice.situation, choice.shots, replace(hitter, horizon=h),
                                                       receiver, decision.rng, n_lookahead)
                    logits = np.where(usable & np.isfinite(values), hitter.rationality * values, -np.inf)
                    top = logits.max()
                    row[h] = (float(logits[choice.index] - top - np.log(np.exp(logits - top).sum()))
                              if np.isfinite(top) else -np.inf)  # no candidate this horizon can value: dropped
                self.rows.append(row)
            return choices

        deciding.decide = decide
        return self

    def __exit__(self, *exc) -> None:
        deciding.decide = self.original


def oracle_separation(name: str, rallies: int, seed: int) -> dict:
    """Give, per true horizon of the subject, the planner's per-shot log-likelihood lead of the truth."""
    out = {}
    for truth in (1, 3):
        with OracleLog(SUBJECTS[name][0]) as log:
            twin_run(name, truth, rallies, seed)
        frame = pd.DataFrame(log.rows).replace(-np.inf, np.nan).dropna()
        leads = {}
        for other in (1, 2, 3):
            if other == truth:
                continue
            lead = (frame[truth] - frame[other]).to_numpy()
            half = 1.96 * lead.std(ddof=1) / np.sqrt(len(lead))
            needed = (1.96 * lead.std(ddof=1) / lead.mean()) ** 2 if lead.mean() > 0 else None
            mean = float(lead.mean())
            leads[f"over_H{other}"] = {"nats_per_shot": round(mean, 4),
                                       "ci95": [round(mean - half, 4), round(mean + half, 4)],
                                       "shots_needed": None if needed is None else int(np.ceil(needed))}
        out[f"true_H{truth}"] = {"shots": int(len(frame)), **leads}
    return out


def rally_wins(strokes: pd.DataFrame, subject: str) -> np.ndarray:
    """Give 1/0 per rally (in rally order): did the subject win it."""
    first = strokes.groupby("rally_id", observed=True, sort=True).head(1)
    return (first["rally_winner"].astype(str) == subject).to_numpy(dtype=float)


def shot_histogram(strokes: pd.DataFrame, subject: str) -> np.ndarray:
    """Give the subject's shots (not serves) counted by placement cell (failed: a 10th) × speed bin."""
    own = strokes[(strokes["hitter"].astype(str) == subject) & (strokes["stroke_index"] > 0)]
    cells = compute_features(own).values[list(CELL_FEATURES)].to_numpy()
    landed = np.nan_to_num(cells).sum(axis=1) > 0
    cell = np.where(landed, np.argmax(np.nan_to_num(cells), axis=1), len(CELL_FEATURES))
    speed = np.sqrt(own["vx"] ** 2 + own["vy"] ** 2 + own["vz"] ** 2).to_numpy()
    bins = np.searchsorted(SPEED_BINS, speed)
    return np.bincount(cell * (len(SPEED_BINS) + 1) + bins, minlength=(len(CELL_FEATURES) + 1)
                       * (len(SPEED_BINS) + 1)).astype(float)


def kl_divergence(p_counts: np.ndarray, q_counts: np.ndarray) -> float:
    """Give KL(p ‖ q) [nats] of two count vectors, with half a count added to every bin."""
    p = (p_counts + 0.5) / (p_counts + 0.5).sum()
    q = (q_counts + 0.5) / (q_counts + 0.5).sum()
    return float(np.sum(p * np.log(p / q)))


def setups(strokes: pd.DataFrame, subject: str) -> dict:
    """Give the share of set-up shots among the subject's returned balls and what follows them."""
    frame = strokes.sort_values(["rally_id", "stroke_index"])
    rally = frame["rally_id"].to_numpy()
    same1 = np.r_[rally[1:] == rally[:-1], False]
    same2 = np.r_[rally[2:] == rally[:-2], False, False]
    comfort_next = np.r_[frame["comfort"].to_numpy()[1:], np.nan]
    outcome2 = np.concatenate([frame["outcome"].astype(str).to_numpy()[2:], ["", ""]])
    own = (frame["hitter"].astype(str) == subject).to_numpy() & (frame["stroke_index"].to_numpy() > 0)
    returned = own & same1 & (frame["outcome"].astype(str).to_numpy() == "in")
    setup = returned & (comfort_next < SETUP_COMFORT)
    next_winner = same2 & (outcome2 == "winner")
    after = lambda mask: float(next_winner[mask].mean()) if mask.any() else None  # noqa: E731
    outcome = frame["outcome"].astype(str).to_numpy()
    speed = np.sqrt(frame["vx"] ** 2 + frame["vy"] ** 2 + frame["vz"] ** 2).to_numpy()
    low = frame["hit_z"].to_numpy() < LOW_BALL
    fast = own & low & (speed >= FAST_SHOT)
    rate = lambda mask, what: float(np.isin(outcome[mask], what).mean()) if mask.any() else None  # noqa: E731
    return {"share": float(setup.sum() / max(returned.sum(), 1)),
            "next_shot_winner_after_setup": after(setup), "next_shot_winner_otherwise": after(returned & ~setup),
            "subject_winner_rate": float((frame["outcome"].astype(str).to_numpy()[own] == "winner").mean()),
            "subject_error_rate": float(np.isin(frame["outcome"].astype(str).to_numpy()[own], ["net", "out"]).mean()),
            "fast_share": float(fast.sum() / max(own.sum(), 1)),
            "fast": {"winner_rate": rate(fast, ["winner"]), "error_rate": rate(fast, ["net", "out"])},
            "other_from_low": {"winner_rate": rate(own & low & ~fast, ["winner"]),
                               "error_rate": rate(own & low & ~fast, ["net", "out"])}}


def study(name: str, rallies: int, seed: int) -> dict:
    """Play the subject of scenario ``name`` at H = 1, 2, 3 and compare the twins."""
    subject, _ = SUBJECTS[name]
    runs = {h: twin_run(name, h, rallies, seed) for h in (1, 2, 3)}
    wins = {h: rally_wins(strokes, subject) for h, (strokes, _) in runs.items()}
    hist = {h: shot_histogram(strokes, subject) for h, (strokes, _) in runs.items()}
    gains = {}
    for h in (2, 3):
        diff = wins[h] - wins[1]
        half = 1.96 * diff.std(ddof=1) / np.sqrt(len(diff))
        gains[f"H{h}"] = {"gain": round(100 * diff.mean(), 2),
                          "ci95": [round(100 * (diff.mean() - half), 2), round(100 * (diff.mean() + half), 2)]}
    return {
        "subject": subject, "rallies_per_horizon": rallies, "seed": seed,
        "points_per_100": {f"H{h}": round(100 * w.mean(), 2) for h, w in wins.items()},
        "gain_per_100": gains,
        "kl_nats": {"H3_vs_H1": round(kl_divergence(hist[3], hist[1]), 4),
                    "H2_vs_H1": round(kl_divergence(hist[2], hist[1]), 4)},
        "setup_share": {f"H{h}": setups(strokes, subject) for h, (strokes, _) in runs.items()},
        "mean_rally_length": {f"H{h}": round(len(s) / s["rally_id"].nunique(), 2) for h, (s, _) in runs.items()},
        "strokes_per_cpu_s": {f"H{h}": round(len(s) / cpu) for h, (s, cpu) in runs.items()},
        "oracle_separation": oracle_separation(name, max(rallies // 3, 50), seed),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rallies", type=int, default=600)
    parser.add_argument("--seed", type=int, default=3)
    parser.add_argument("--scenarios", nargs="+", default=list(SUBJECTS), choices=list(SUBJECTS))
    args = parser.parse_args()
    launch_table()  # built once per process; not part of any rate
    results = {name: study(name, args.rallies, args.seed) for name in args.scenarios}
    print(json.dumps({"benchmark": "planning", "scenarios": results, "cpus": os.cpu_count(),
                      "load_average": [round(v, 2) for v in os.getloadavg()]}, indent=2))


if __name__ == "__main__":
    main()

"""Benchmark: does the horizon study find a simulated player's true horizon?

Per seed, the twins scenario (``twins.toml``: three players of the same reward and body
planning H = 1, 2 and 3 against one opponent) is simulated, and the horizon study
(:func:`pingpong_irl.studies.compare_horizons`, RE, H = 1 … 3) runs on each twin alone as
the expert. Prints JSON with, for both feature sets (every feature; without proxies of
future value), the rate at which the true horizon is picked, the rate of confident wrong
picks and the rate of "not distinguishable", overall and per true horizon, and every
player's verdict.

    python benchmarks/horizons.py [--seeds 5] [--rallies N] [--jobs 1]
"""

from __future__ import annotations

import argparse
import json
import os
import time
from dataclasses import replace

import numpy as np
from joblib import Parallel, delayed

from pingpong_irl.sim import builtin_scenario, simulate
from pingpong_irl.studies.horizons import compare_horizons
from pingpong_irl.studies.simulation_cache import cached_simulation

TWINS = {1: "twin_h1", 2: "twin_h2", 3: "twin_h3"}
"""The twin playing each true horizon."""


def one_seed(seed: int, rallies: int | None, max_horizon: int) -> list[dict]:
    """Simulate the twins at ``seed`` and run the horizon study on each; give one verdict per twin.

    With ``rallies`` None the scenario is played as written (and kept in the simulation cache).
    """
    if rallies is None:
        strokes = cached_simulation("twins", seed=seed)[0].strokes
    else:
        scenario = builtin_scenario("twins")
        scenario = replace(scenario, matches=tuple(replace(m, rallies=rallies) for m in scenario.matches))
        strokes = simulate(scenario, seed=seed).strokes
    verdicts = []
    for truth, player in TWINS.items():
        begin = time.process_time()
        study = compare_horizons(strokes, [player], ["opponent"], method="re", max_horizon=max_horizon,
                                 random_state=seed)
        picks = {name: c.best_horizon for name, c in study.feature_sets.items()}
        loglik = {name: [round(r["heldout_loglik"], 4) for r in c.by_horizon] for name, c in study.feature_sets.items()}
        leads = {name: [None if r["lead_of_best_ci"] is None else [round(v, 4) for v in r["lead_of_best_ci"]]
                        for r in c.by_horizon] for name, c in study.feature_sets.items()}
        verdicts.append({"seed": seed, "player": player, "true_horizon": truth, "picks": picks,
                         "heldout_loglik": loglik, "lead_of_best_ci": leads,
                         "strokes": int((strokes["hitter"].astype(str) == player).sum()),
                         "cpu_s": round(time.process_time() - begin, 1)})
    return verdicts


def rates(verdicts: list[dict], feature_set: str) -> dict:
    """Give the shares of true, confidently wrong and undecided picks of one feature set."""
    picks = np.array([-1 if v["picks"][feature_set] is None else v["picks"][feature_set] for v in verdicts])
    truth = np.array([v["true_horizon"] for v in verdicts])
    return {"players": int(len(picks)), "truth_picked": round(float(np.mean(picks == truth)), 3),
            "confident_wrong": round(float(np.mean((picks > 0) & (picks != truth))), 3),
            "not_distinguishable": round(float(np.mean(picks < 0)), 3)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--rallies", type=int, default=None, help="rallies per twin (default: as twins.toml)")
    parser.add_argument("--max-horizon", type=int, default=3)
    parser.add_argument("--jobs", type=int, default=1)
    args = parser.parse_args()
    begin = time.perf_counter()
    runs = Parallel(n_jobs=args.jobs)(delayed(one_seed)(seed, args.rallies, args.max_horizon)
                                      for seed in range(1, args.seeds + 1))
    verdicts = [v for run in runs for v in run]
    summary = {}
    for name in ("full", "horizon_test"):
        summary[name] = {"overall": rates(verdicts, name),
                         **{f"true_H{h}": rates([v for v in verdicts if v["true_horizon"] == h], name) for h in TWINS}}
    print(json.dumps({"benchmark": "horizons", "scenario": "twins", "seeds": args.seeds,
                      "rallies_per_twin": args.rallies, "max_horizon": args.max_horizon, "rates": summary,
                      "verdicts": verdicts, "wall_s": round(time.perf_counter() - begin, 1),
                      "cpus": os.cpu_count(), "load_average": [round(v, 2) for v in os.getloadavg()]}, indent=2))


if __name__ == "__main__":
    main()

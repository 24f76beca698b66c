"""Benchmark: how well each IRL method recovers a known reward as the number of expert strokes grows.

Prints JSON: the cosine similarity (standardised weights, cells centred:
:func:`pingpong_irl.reward_cosine`) between the true and the learned reward of a
Boltzmann-toy expert (β = 8, 32 candidates per stroke, horizon 1, the 17 features of
:data:`pingpong_irl.testing.toy.TOY_FEATURES`), per method and data size, over several
seeds; the RE fit on the expert's own candidates (the ceiling of the sampled variant);
the players variant against a random player whose states are shifted; and the two
elevation proposals of RE on toys with uniform and with physically consistent
(ballistic) candidate shots. Then the same on the rally simulator: the attacker of
``simulator/attacker.toml`` (greedy, β = 8, against a random feeder) from the first n
rallies, every method and both elevation proposals; and the two far-sighted experts of
``simulator/paper.toml`` (H = 3) fitted with H = 1 and H = 3.

    python benchmarks/irl_recovery.py [--sizes 250 500 1000 2000 4000] [--seeds 3] [--no-simulator]
"""

from __future__ import annotations

import argparse
import json
import time
import warnings
from pathlib import Path

import numpy as np

from pingpong_irl import FitWarning, MaxMarginGameIRL, MaxMarginStateIRL, RelativeEntropyIRL, reward_cosine
from pingpong_irl.testing.toy import TOY_FEATURES, boltzmann_toy

METHODS = {
    "re_sampled": lambda: RelativeEntropyIRL(horizon=1, features=TOY_FEATURES, random_state=0),
    "re_players": lambda: RelativeEntropyIRL(horizon=1, features=TOY_FEATURES, alternatives="players"),
    "mms_source": lambda: MaxMarginStateIRL(horizon=1, features=TOY_FEATURES),
    "mms_soft": lambda: MaxMarginStateIRL(horizon=1, features=TOY_FEATURES, variant="soft"),
    "mmg": lambda: MaxMarginGameIRL(horizon=1, features=TOY_FEATURES),
}


def cosine(toy, est) -> float:
    return reward_cosine(toy.weights, est.raw_weights_, est.feature_scale_["std"])


def summarise(values: list[float]) -> dict:
    return {"mean": round(float(np.mean(values)), 3), "min": round(float(np.min(values)), 3),
            "max": round(float(np.max(values)), 3)}


SCENARIOS = Path(__file__).resolve().parents[1] / "simulator"


def simulator_figures(rally_counts: list[int]) -> dict:
    """Give recovery on the simulator's attacker (first n rallies) and on the paper scenario's experts."""
    from pingpong_irl.sim import load_scenario, simulate

    result = simulate(load_scenario(SCENARIOS / "attacker.toml"), n_jobs=2)
    truth = result.truth["players"]["attacker"]["weights"]
    strokes = result.strokes
    rally_number = strokes["rally_id"].str[1:].astype(int)
    methods = {**METHODS, "re_sampled_ballistic": lambda: RelativeEntropyIRL(horizon=1, elevation="ballistic",
                                                                            random_state=0)}
    methods = {name: (lambda make=make: make().set_params(features=None)) for name, make in methods.items()}
    attacker = []
    for n in rally_counts:
        part = strokes[rally_number < n].reset_index(drop=True)
        row = {"rallies": n, "attacker_strokes": int((part["hitter"] == "attacker").sum())}
        for name, make in methods.items():
            est = make().fit(part, "attacker", ["feeder"])
            row[name] = round(reward_cosine(truth, est.raw_weights_, est.feature_scale_["std"]), 3)
        attacker.append(row)
    paper = simulate(load_scenario(SCENARIOS / "paper.toml"), n_jobs=2)
    experts = []
    for player in ("expert_1", "expert_2"):
        weights = paper.truth["players"][player]["weights"]
        for horizon in (1, 3):
            est = RelativeEntropyIRL(horizon=horizon, random_state=0).fit(paper.strokes, player)
            experts.append({"player": player, "true_horizon": 3, "fitted_horizon": horizon,
                            "strokes": int((paper.strokes["hitter"] == player).sum()),
                            "re_sampled": round(reward_cosine(weights, est.raw_weights_,
                                                              est.feature_scale_["std"]), 3)})
    return {"attacker": attacker, "paper_experts": experts}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[250, 500, 1000, 2000, 4000])
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--rallies", type=int, nargs="+", default=[150, 300, 600, 1200],
                        help="simulated attacker: rallies fitted on")
    parser.add_argument("--no-simulator", action="store_true", help="toys only")
    args = parser.parse_args()
    warnings.simplefilter("ignore", FitWarning)
    started = time.perf_counter()
    by_size = []
    for n in args.sizes:
        cosines: dict[str, list[float]] = {name: [] for name in [*METHODS, "re_own_candidates"]}
        for seed in range(args.seeds):
            toy = boltzmann_toy(n, random_state=seed)
            for name, make in METHODS.items():
                cosines[name].append(cosine(toy, make().fit(toy.strokes, "expert", ["novice"])))
            own = toy.expert_candidates
            ceiling = RelativeEntropyIRL(horizon=1).fit_windows(own[:, 0], own[:, 1:], feature_names=TOY_FEATURES)
            std = METHODS["re_players"]().fit(toy.strokes, "expert").feature_scale_["std"]
            cosines["re_own_candidates"].append(reward_cosine(toy.weights, ceiling.raw_weights_, std))
        by_size.append({"expert_strokes": n, **{name: summarise(v) for name, v in cosines.items()}})

    shifted = []
    for seed in range(args.seeds):
        toy = boltzmann_toy(2000, baseline_state_shift=0.3, random_state=seed)
        shifted.append({name: cosine(toy, METHODS[name]().fit(toy.strokes, "expert", ["novice"]))
                        for name in ("re_sampled", "re_players", "mms_source")})
    proposals = {}
    for flight in ("uniform", "ballistic"):
        values = {"uniform": [], "ballistic": []}
        for seed in range(args.seeds):
            toy = boltzmann_toy(2000, flight=flight, random_state=seed)
            for elevation in values:
                est = RelativeEntropyIRL(horizon=1, features=TOY_FEATURES, elevation=elevation, random_state=0)
                values[elevation].append(cosine(toy, est.fit(toy.strokes, "expert")))
        proposals[f"{flight}_candidates"] = {f"elevation_{k}": summarise(v) for k, v in values.items()}
    print(json.dumps({
        "benchmark": "irl_recovery", "beta": 8.0, "candidates_per_stroke": 32, "features": len(TOY_FEATURES),
        "seeds": args.seeds, "by_size": by_size,
        "shifted_baseline_states_2000": {name: summarise([s[name] for s in shifted]) for name in shifted[0]},
        "elevation_proposals_2000": proposals,
        "simulator": None if args.no_simulator else simulator_figures(args.rallies),
        "seconds": round(time.perf_counter() - started, 1),
    }, indent=2))


if __name__ == "__main__":
    main()

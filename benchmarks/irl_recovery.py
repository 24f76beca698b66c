"""Benchmark: how well each IRL method recovers a known reward as the number of expert strokes grows.

Prints JSON: the cosine similarity (standardised weights, cells centred:
:func:`pingpong_irl.reward_cosine`) between the true and the learned reward of a
Boltzmann-toy expert (β = 8, 32 candidates per stroke, horizon 1, the 17 features of
:data:`pingpong_irl.testing.toy.TOY_FEATURES`), per method and data size, over several
seeds; the RE fit on the expert's own candidates (the ceiling of the sampled variant);
the players variant against a random player whose states are shifted; and the two
elevation proposals of RE on toys with uniform and with physically consistent
(ballistic) candidate shots.

    python benchmarks/irl_recovery.py [--sizes 250 500 1000 2000 4000] [--seeds 3]
"""

from __future__ import annotations

import argparse
import json
import time
import warnings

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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[250, 500, 1000, 2000, 4000])
    parser.add_argument("--seeds", type=int, default=3)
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
        "seconds": round(time.perf_counter() - started, 1),
    }, indent=2))


if __name__ == "__main__":
    main()

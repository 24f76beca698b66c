"""Simulated skill populations for ``benchmarks/skill.py``, kept in the package's disk cache.

    python benchmarks/skill_population.py [--seeds 0 1 2] [--opponents same crossed] [--rallies 320]

simulates every population the benchmark needs (one process, ``nice`` it on a shared
machine) through :func:`pingpong_irl.studies.simulation_cache.cached_simulation`, so a
population is played once per scenario, seed and simulator source, in
``$PINGPONG_IRL_CACHE`` (default ``~/.cache/pingpong-irl``).
"""

from __future__ import annotations

import argparse
import time

import pandas as pd

from pingpong_irl.sim import parse_scenario
from pingpong_irl.studies.simulation_cache import cached_simulation
from pingpong_irl.testing.skill import skill_scenario

N_EXPERTS = N_NOVICES = 12
RALLIES = 320
"""Rallies per player: about 1.25 strokes per rally for the shortest-rallying players, so ≥ 400 strokes each."""


def population(seed: int, opponents: str = "same", rallies: int = RALLIES) -> tuple[pd.DataFrame, dict]:
    """Give the strokes and scenario data of one population, simulating it if it is not cached."""
    data = skill_scenario(N_EXPERTS, N_NOVICES, rallies, opponents=opponents, seed=seed)
    scenario = parse_scenario(data, source=f"skill population {opponents} seed {seed}",
                              name=f"skill_{opponents}_{seed}")
    result, _ = cached_simulation(scenario, n_jobs=1)
    return result.strokes, data


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--opponents", nargs="+", default=["same", "crossed"])
    parser.add_argument("--rallies", type=int, default=RALLIES)
    args = parser.parse_args()
    for opponents in args.opponents:
        for seed in args.seeds:
            started = time.perf_counter()
            strokes, _ = population(seed, opponents, args.rallies)
            counts = strokes["hitter"].astype(str).value_counts()
            print(f"{opponents} seed {seed}: {len(strokes)} strokes, fewest per player "
                  f"{counts[~counts.index.str.startswith('opponent')].min()}, {time.perf_counter() - started:.0f} s",
                  flush=True)


if __name__ == "__main__":
    main()

"""Simulated skill populations for ``benchmarks/skill.py``, cached on disk outside the repository.

    python benchmarks/skill_population.py [--seeds 0 1 2] [--opponents same crossed] [--rallies 250]

simulates every population the benchmark needs (one process each, ``nice`` it on a shared
machine) into ``$PINGPONG_IRL_CACHE`` (default ``~/.cache/pingpong-irl/skill``), where the
benchmark reads them; a population already there is not simulated again.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

import pandas as pd

from pingpong_irl.sim import parse_scenario, simulate
from pingpong_irl.testing.skill import skill_scenario

N_EXPERTS = N_NOVICES = 12
RALLIES = 250
"""Rallies per player: enough for about 400 strokes of the shortest-rallying players."""


def cache_dir() -> Path:
    return Path(os.environ.get("PINGPONG_IRL_CACHE", Path.home() / ".cache" / "pingpong-irl")) / "skill"


def population(seed: int, opponents: str = "same", rallies: int = RALLIES) -> tuple[pd.DataFrame, dict]:
    """Give the strokes and scenario data of one population, simulating it if it is not cached."""
    data = skill_scenario(N_EXPERTS, N_NOVICES, rallies, opponents=opponents, seed=seed)
    path = cache_dir() / f"{opponents}_seed{seed}_rallies{rallies}.parquet"
    if path.exists():
        return pd.read_parquet(path), data
    path.parent.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    strokes = simulate(parse_scenario(data), n_jobs=1).strokes
    tmp = path.with_suffix(".tmp.parquet")
    strokes.to_parquet(tmp)
    tmp.replace(path)
    path.with_suffix(".json").write_text(json.dumps({"scenario": data, "seconds": time.perf_counter() - started}))
    return strokes, data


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
            print(f"{opponents} seed {seed}: {len(strokes)} strokes, {time.perf_counter() - started:.0f} s", flush=True)


if __name__ == "__main__":
    main()

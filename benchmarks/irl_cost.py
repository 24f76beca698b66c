"""Benchmark: where the time of an RE fit from strokes goes (target ≤ 1 s for 2,000 expert strokes at H = 2).

Simulates one player against a skilled opponent (``styles.toml``'s placer_1, H = 2; cached on
disk), takes the first rallies holding ``--strokes`` of its strokes, fits
``RelativeEntropyIRL(horizon=2)`` ``--repeats`` times from cold (the sampler's memo emptied),
then once at H = 3 as the next horizon of a sweep (the memo reused), and prints JSON: wall
and CPU time of the fits, the inclusive time of their parts, measured by wrapping them (the
stroke table and features; the proposal's quantile GBM; the outcome model's GBMs and
calibration; the continuation, fitted and queried; building the choice sets, which includes
the outcome and continuation queries; the L-BFGS-B solver), and the load average, since
timings on a shared machine under load are upper bounds.

    python benchmarks/irl_cost.py [--strokes 2000] [--repeats 3]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import time
import warnings
from collections import defaultdict
from pathlib import Path

import numpy as np
import pandas as pd

from pingpong_irl import RelativeEntropyIRL
from pingpong_irl.irl import base, continuation, outcomes, relative_entropy, sampler, shots
from pingpong_irl.sim import load_scenario, simulate
from pingpong_irl.sim.scenario import Match
from pingpong_irl.studies.simulation_cache import _key, cache_folder

SCENARIOS = Path(__file__).resolve().parents[1] / "pingpong_irl" / "scenarios"
SPENT: dict[str, float] = defaultdict(float)


def timed(owner, name: str, label: str) -> None:
    """Wrap ``owner.name`` so that its inclusive time adds up under ``label``."""
    inner = getattr(owner, name)

    def wrapper(*args, **kwargs):
        started = time.perf_counter()
        try:
            return inner(*args, **kwargs)
        finally:
            SPENT[label] += time.perf_counter() - started

    setattr(owner, name, wrapper)


PARTS = [
    (base, "prepare_strokes", "stroke table, features and windows"),
    (shots.ShotProposal, "fit", "proposal: quantile GBM of top speed"),
    (outcomes.OutcomeModel, "fit", "outcome model: fit (GBMs, calibration)"),
    (outcomes.OutcomeModel, "predict", "outcome model: predict"),
    (continuation.Continuation, "fit", "continuation (quadratic ridge): fit"),
    (continuation.Continuation, "predict", "continuation (quadratic ridge): predict"),
    (sampler, "build_choice_sets", "choice sets (incl. outcome and continuation predictions)"),
    (relative_entropy, "minimize", "solver (L-BFGS-B)"),
]


def strokes_of(n: int):
    base = load_scenario(SCENARIOS / "styles.toml")
    keep = {k: base.players[k] for k in ("placer_1", "opponent")}
    scenario = dataclasses.replace(base, players=keep, matches=(Match(("placer_1", "opponent"), n // 2 + 100),))
    key = _key(json.dumps(scenario.to_dict(), sort_keys=True, default=str).encode(), 5)[:16]
    path = cache_folder() / "cost" / f"placer_1_{n}_{key}.parquet"
    if path.exists():
        strokes = pd.read_parquet(path)
    else:
        strokes = simulate(scenario, seed=5).strokes
        path.parent.mkdir(parents=True, exist_ok=True)
        strokes.to_parquet(path)
    count = (strokes["hitter"] == "placer_1").groupby(strokes["rally_id"]).sum().cumsum()
    last = count.index[min(int(np.searchsorted(count.to_numpy(), n)), len(count) - 1)]
    return strokes[strokes["rally_id"] <= last].reset_index(drop=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--strokes", type=int, default=2000)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    warnings.simplefilter("ignore")
    strokes = strokes_of(args.strokes)
    for owner, name, label in PARTS:
        timed(owner, name, label)
    walls, cpu = [], []
    for _ in range(args.repeats):  # cold fits: the memo of the feature-independent part is emptied first
        sampler._FITTED.clear()
        started, used = time.perf_counter(), time.process_time()
        est = RelativeEntropyIRL(horizon=2, random_state=0).fit(strokes, "placer_1")
        walls.append(time.perf_counter() - started)
        cpu.append(time.process_time() - used)
    cold = {label: round(SPENT[label] / args.repeats, 3) for _, _, label in PARTS}
    SPENT.clear()
    started, used = time.perf_counter(), time.process_time()
    RelativeEntropyIRL(horizon=3, random_state=0).fit(strokes, "placer_1")  # the next horizon of a sweep: memoised
    warm = (time.perf_counter() - started, time.process_time() - used)
    print(json.dumps({
        "benchmark": "irl_cost", "expert_strokes": int((strokes["hitter"] == "placer_1").sum()),
        "choice_sets": int(est.diagnostics_["n_windows"]), "repeats": args.repeats,
        "fit_seconds_median": round(float(np.median(walls)), 3),
        "fit_cpu_seconds_median": round(float(np.median(cpu)), 3),
        "target_seconds": 1.0, "load_average_1min": round(os.getloadavg()[0], 2),
        "parts_seconds_per_fit": cold,
        "next_horizon_of_a_sweep": {"seconds": round(warm[0], 3), "cpu_seconds": round(warm[1], 3),
                                    "parts_seconds": {label: round(SPENT[label], 3) for _, _, label in PARTS}},
    }, indent=1))


if __name__ == "__main__":
    main()

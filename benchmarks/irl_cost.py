"""Benchmark: where the time of an RE fit from strokes goes (target ≤ 1 s for 2,000 expert strokes at H = 2).

Simulates one player against a skilled opponent (``styles.toml``'s placer_1, H = 2), takes the
first rallies holding ``--strokes`` of its strokes, fits ``RelativeEntropyIRL(horizon=2)``
``--repeats`` times and prints JSON: the wall time of the fit and the inclusive time of its
parts, measured by wrapping them (the stroke table and features; the proposal's quantile
GBM; the outcome model's GBMs and calibration; the continuation's k-NN, fitted and
queried; building the choice sets, which includes the outcome and continuation queries;
the L-BFGS-B solver), and the CPU time of the process with the load average, since timings on a
shared machine under load are upper bounds.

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

from pingpong_irl import RelativeEntropyIRL
from pingpong_irl.irl import base, continuation, outcomes, relative_entropy, sampler, shots
from pingpong_irl.sim import load_scenario, simulate
from pingpong_irl.sim.scenario import Match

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
    (continuation.Continuation, "fit", "continuation k-NN: fit"),
    (continuation.Continuation, "predict", "continuation k-NN: predict"),
    (sampler, "build_choice_sets", "choice sets (incl. outcome and continuation predictions)"),
    (relative_entropy, "minimize", "solver (L-BFGS-B)"),
]


def strokes_of(n: int):
    base = load_scenario(SCENARIOS / "styles.toml")
    keep = {k: base.players[k] for k in ("placer_1", "opponent")}
    scenario = dataclasses.replace(base, players=keep, matches=(Match(("placer_1", "opponent"), n // 2 + 100),))
    strokes = simulate(scenario, seed=5).strokes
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
    for _ in range(args.repeats):
        started, used = time.perf_counter(), time.process_time()
        est = RelativeEntropyIRL(horizon=2, random_state=0).fit(strokes, "placer_1")
        walls.append(time.perf_counter() - started)
        cpu.append(time.process_time() - used)
    print(json.dumps({
        "benchmark": "irl_cost", "expert_strokes": int((strokes["hitter"] == "placer_1").sum()),
        "choice_sets": int(est.diagnostics_["n_windows"]), "repeats": args.repeats,
        "fit_seconds_median": round(float(np.median(walls)), 3),
        "fit_cpu_seconds_median": round(float(np.median(cpu)), 3),
        "target_seconds": 1.0, "load_average_1min": round(os.getloadavg()[0], 2),
        "parts_seconds_per_fit": {label: round(SPENT[label] / args.repeats, 3) for _, _, label in PARTS},
    }, indent=1))


if __name__ == "__main__":
    main()

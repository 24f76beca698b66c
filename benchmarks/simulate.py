"""Benchmark: simulated strokes per second per core, with planning at H = 1, 2, 3 and physics only.

Prints JSON:

* ``planning``: end-to-end strokes per CPU second of one process (rallies between two
  players of horizon H, everything included: planning, physics, footwork, the table);
* ``physics_only``: the same run's H = 3 strokes flown again by the engine alone (hit to
  the receiver's stance line), strokes per CPU second, with coasting (open-air steps flown
  in Python alone, the default) and with every step in the engine, and whether both give
  the same flights;
* ``bare_pymunk``: the bare pymunk step rate for those flights' own step schedules, the
  ceiling any pymunk engine could reach;
* ``parallel``: wall-clock speed-up of ``n_jobs=2`` over one process on the same scenario,
  and whether both give the same strokes (the output depends on the seed alone);
* ``same_strokes_as_recorded``: every shipped scenario still gives its recorded strokes
  (the content hashes of ``tests/golden_simulations.json``);
* ``baseline`` (with ``--baseline DIR``, a checkout of other code): the same per-core rates of
  both codes, measured in alternation in fresh processes (best of ``--rounds``), their ratio,
  the median of each round's ratio (steadier on a shared machine), and whether their
  strokes are identical.

    python benchmarks/simulate.py [--rallies 60] [--parallel-rallies 600] [--baseline DIR [--rounds 2]]
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

from pingpong_irl.ballistics import launch_table
from pingpong_irl.sim import BallState, PhysicsSettings, fly, parse_scenario, physics, simulate
from pingpong_irl.table import HALF_LENGTH

sys.path.insert(0, str(Path(__file__).resolve().parent))
from physics import bare_seconds  # noqa: E402  (the physics benchmark's bare-step timer)

WEIGHTS = {"won": 3.0, "lost": -3.0, "opp_distance": 0.5, "cell_long_bh": 0.5}
TARGET_H3 = 400.0
HERE = Path(__file__).resolve()


def scenario(horizon: int, rallies: int, seed: int = 1):
    """Give a scenario of two players of the same horizon playing ``rallies`` rallies."""
    return parse_scenario({
        "simulation": {"seed": seed},
        "players": [{"id": "a", "horizon": horizon, "weights": WEIGHTS},
                    {"id": "b", "horizon": horizon, "weights": WEIGHTS}],
        "matches": [{"players": ["a", "b"], "rallies": rallies}]})


def per_core_rate(horizon: int, rallies: int) -> tuple[float, object]:
    """Give (strokes per CPU second, strokes) of a one-process run."""
    start = time.process_time()
    result = simulate(scenario(horizon, rallies))
    return len(result.strokes) / (time.process_time() - start), result.strokes


def digest(strokes: pd.DataFrame) -> str:
    """Give the content hash of a stroke table (as the golden-simulation test computes it)."""
    return f"{int(pd.util.hash_pandas_object(strokes, index=False).sum()) % 2**64:016x}"


def horizon_rates(rallies: int) -> dict:
    """Give per-core rates and stroke hashes at H = 1, 2, 3 of the code this process imports."""
    out = {}
    for horizon in (1, 2, 3):
        rate, strokes = per_core_rate(horizon, rallies)
        out[f"H{horizon}"] = {"strokes_per_s": round(rate), "hash": digest(strokes)}
    return out


def against_baseline(directory: str, rallies: int, rounds: int = 2) -> dict:
    """Measure this code and the code in ``directory`` in alternation, in fresh processes; give both and the ratio."""
    runs: dict[str, list[dict]] = {"current": [], "baseline": []}
    for _ in range(rounds):
        for name, path in (("baseline", directory), ("current", str(HERE.parents[1]))):
            env = {**os.environ, "PYTHONPATH": path}
            done = subprocess.run([sys.executable, str(HERE), "--rates-only", "--rallies", str(rallies)], env=env,
                                  capture_output=True, text=True, check=True)
            runs[name].append(json.loads(done.stdout))
    best = {name: {h: max(r[h]["strokes_per_s"] for r in found) for h in found[0]} for name, found in runs.items()}
    paired = {h: [c[h]["strokes_per_s"] / b[h]["strokes_per_s"] for c, b in zip(runs["current"], runs["baseline"],
                                                                               strict=True)] for h in best["current"]}
    return {"rates_current": best["current"], "rates_baseline": best["baseline"],
            "ratio": {h: round(best["current"][h] / best["baseline"][h], 2) for h in best["current"]},
            "median_ratio_of_rounds": {h: round(float(np.median(r)), 2) for h, r in paired.items()},
            "same_strokes": all(runs["current"][0][h]["hash"] == runs["baseline"][0][h]["hash"]
                                for h in runs["current"][0]),
            "rounds": rounds, "best_of_rounds": True}


def recorded_scenarios() -> dict:
    """Tell, per shipped scenario, whether it still gives the strokes recorded in tests/golden_simulations.json."""
    sys.path.insert(0, str(HERE.parents[1] / "tests"))
    from test_sim_golden import GOLDEN, SCENARIOS, content_hash

    golden = json.loads(GOLDEN.read_text(encoding="utf-8"))
    return {name: content_hash(name) == golden.get(name) for name in SCENARIOS}


def physics_only(strokes) -> dict:
    """Fly the recorded strokes again with the engine alone and with bare pymunk steps."""
    settings = PhysicsSettings()
    starts = [BallState(0.0, r.hit_x, r.hit_y, r.hit_z, r.vx, r.vy, r.vz, r.spin_x, r.spin_y, r.spin_z)
              for r in strokes.itertuples()]
    lines = [-np.sign(s.x) * (HALF_LENGTH + 0.6) for s in starts]
    seconds: dict[bool, list[float]] = {True: [], False: []}
    flown: dict[bool, list] = {}
    try:
        for coasting in (True, False, True, False):  # alternated, best of two each
            physics.COASTING = coasting
            begin = time.process_time()
            flown[coasting] = [fly(s, line, settings=settings, record=True)
                               for s, line in zip(starts, lines, strict=True)]
            seconds[coasting].append(time.process_time() - begin)
    finally:
        physics.COASTING = True
    engine = min(seconds[True])
    flights = flown[True]
    schedules = [np.diff(f.track[:, 0]) for f in flights]
    bare = bare_seconds(starts, schedules, settings)
    steps = sum(len(s) for s in schedules)
    return {"strokes_per_s": round(len(starts) / engine), "steps_per_flight": round(steps / len(starts), 1),
            "every_step_in_engine_strokes_per_s": round(len(starts) / min(seconds[False])),
            "coasting_speedup": round(min(seconds[False]) / engine, 2),
            "coasted_flights_identical": all(a == b for a, b in zip(flown[True], flown[False], strict=True)),
            "bare_pymunk_steps_per_s": round(steps / bare), "bare_pymunk_flights_per_s": round(len(starts) / bare)}


def parallel_speedup(rallies: int) -> dict:
    """Give the wall-clock times of one and two processes on the same H = 2 scenario, and whether they agree.

    Both runs use the same seed; their stroke tables must be identical, value for value
    (the simulator's output depends on the seed only, not on how many processes play it).
    """
    times, tables = {}, {}
    for jobs in (1, 2):
        begin = time.perf_counter()
        tables[jobs] = simulate(scenario(2, rallies), n_jobs=jobs).strokes
        times[jobs] = time.perf_counter() - begin
    digests = {jobs: hashlib.sha256(pd.util.hash_pandas_object(t, index=True).to_numpy().tobytes()).hexdigest()[:16]
               for jobs, t in tables.items()}
    return {"one_process_s": round(times[1], 2), "two_processes_s": round(times[2], 2),
            "speedup": round(times[1] / times[2], 2), "strokes": len(tables[1]),
            "same_output_for_1_and_2_jobs": bool(tables[1].equals(tables[2])), "output_sha256": digests}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rallies", type=int, default=60)
    parser.add_argument("--parallel-rallies", type=int, default=600)
    parser.add_argument("--baseline", help="a checkout of other code to compare with (its rates and strokes)")
    parser.add_argument("--rounds", type=int, default=2, help="alternating rounds against the baseline")
    parser.add_argument("--rates-only", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    launch_table()  # built once per process (about 3 s); not part of any rate
    if args.rates_only:
        print(json.dumps(horizon_rates(args.rallies)))
        return
    rates, strokes = {}, None
    for horizon in (1, 2, 3):
        rate, strokes = per_core_rate(horizon, args.rallies)
        rates[f"H{horizon}"] = round(rate)
    print(json.dumps({
        "benchmark": "simulate",
        "rallies_per_run": args.rallies,
        "planning_strokes_per_s_per_core": rates,
        "physics_only": physics_only(strokes),
        "parallel": parallel_speedup(args.parallel_rallies),
        "same_strokes_as_recorded": recorded_scenarios(),
        **({"baseline": against_baseline(args.baseline, args.rallies, args.rounds)} if args.baseline else {}),
        "target_h3_strokes_per_s": TARGET_H3,
        "meets_target": bool(rates["H3"] >= TARGET_H3),
        "cpus": os.cpu_count(),
        "load_average": [round(v, 2) for v in os.getloadavg()],
    }, indent=2))


if __name__ == "__main__":
    main()

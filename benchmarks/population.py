"""Population-sized work, serially, on two local processes and on a local Dask cluster: speed-ups and overhead.

A population of N players × about M strokes is built from a simulated scenario's players,
replicated with relabelled player, match and rally ids (every copy a player of its own).
Three jobs run on it: per-player RE fits (H = 1), the skill study (leave one player out,
half the players labelled expert) and DPM-IRL style clustering (two chains). Each runs with
``n_jobs=1``, with ``n_jobs=2`` (local processes) and on a ``distributed.LocalCluster`` of
two worker processes through :func:`pingpong_irl.parallel.on_cluster`. The per-task
overhead of each runner is measured with empty tasks. Prints JSON.

    python benchmarks/population.py [--players 16] [--rallies 40] [--jobs fits skill cluster]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
import warnings

import numpy as np
import pandas as pd
from joblib import delayed

from pingpong_irl.cluster import cluster_styles
from pingpong_irl.errors import FitWarning
from pingpong_irl.irl import RelativeEntropyIRL
from pingpong_irl.parallel import on_cluster, runner
from pingpong_irl.sim import parse_scenario
from pingpong_irl.studies.simulation_cache import cached_simulation
from pingpong_irl.studies.skill import classify_skill

TEMPLATE = [("fast", 8.0, "cell_long_bh = 1.0, ball_speed = 0.6"),
            ("wide", 6.0, "edge_side = -1.2, opp_distance = 0.8"),
            ("short", 6.0, "cell_short_mid = 0.9, angle_elevation = -0.5"),
            ("weak", 2.0, "cell_mid_mid = 0.5")]
"""The players copied into the population: id, rationality, style weights (won +3, lost −3 added)."""


def population(n_players: int, rallies: int) -> tuple[pd.DataFrame, list[str]]:
    """Give a stroke table of ``n_players`` subjects (copies of the template's players) and their ids."""
    lines = ["[simulation]", "seed = 4", "", "[[players]]", 'id = "opponent"', "rationality = 5.0",
             "weights = { opp_distance = 0.5, won = 3.0, lost = -3.0 }", ""]
    for pid, beta, weights in TEMPLATE:
        lines += ["[[players]]", f'id = "{pid}"', f"rationality = {beta}", f"weights = {{ {weights}, won = 3.0, "
                  "lost = -3.0 }", "", "[[matches]]", f'players = ["{pid}", "opponent"]', f"rallies = {rallies}", ""]
    import tomllib

    scenario = parse_scenario(tomllib.loads("\n".join(lines)), name="population")
    strokes = cached_simulation(scenario, n_jobs=2)[0].strokes
    copies, subjects = [], []
    for copy in range(int(np.ceil(n_players / len(TEMPLATE)))):
        part = strokes.copy()
        rename = {pid: f"{pid}_{copy}" for pid, _, _ in TEMPLATE}
        for column in ("hitter", "receiver", "rally_winner"):
            part[column] = part[column].astype(object).replace(rename)
        part["match_id"] = part["match_id"].astype(str) + f"#{copy}"
        copies.append(part)
        subjects += [rename[pid] for pid, _, _ in TEMPLATE]
    subjects = subjects[:n_players]
    table = pd.concat(copies, ignore_index=True)
    keep = table["match_id"].isin(table.loc[table["hitter"].isin(subjects), "match_id"].unique())
    return table[keep].reset_index(drop=True), subjects


def _fit_one(strokes: pd.DataFrame, player: str) -> float:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FitWarning)
        est = RelativeEntropyIRL(horizon=1, random_state=0).fit(strokes, [player], ["opponent"])
    return float(est.weights_["won"])


def _noop(i: int) -> int:
    return i


def run_job(name: str, strokes: pd.DataFrame, subjects: list[str], n_jobs: int) -> float:
    """Run one job; give its wall time [s]."""
    start = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FitWarning)
        if name == "fits":
            runner(n_jobs)(delayed(_fit_one)(strokes, p) for p in subjects)
        elif name == "skill":
            experts = [p for p in subjects if not p.startswith("weak")]
            novices = [p for p in subjects if p.startswith("weak")]
            classify_skill(strokes, experts, novices, baselines=False, resamples=200, reason_bootstrap=0,
                           n_jobs=n_jobs)
        else:
            cluster_styles(strokes, "dpm-irl", subjects, ["opponent"], 1, random_state=0, n_sweeps=200, n_chains=2,
                           n_jobs=n_jobs, progress=False)
    return time.perf_counter() - start


def overhead(n_jobs: int, tasks: int = 200) -> float:
    """Give the wall time per empty task of a runner [ms]."""
    runner(n_jobs)(delayed(_noop)(i) for i in range(4))  # start the workers first
    start = time.perf_counter()
    runner(n_jobs)(delayed(_noop)(i) for i in range(tasks))
    return 1000 * (time.perf_counter() - start) / tasks


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--players", type=int, default=16)
    parser.add_argument("--rallies", type=int, default=60, help="rallies per template player against the opponent")
    parser.add_argument("--jobs", nargs="+", default=["fits", "skill", "cluster"], choices=["fits", "skill", "cluster"])
    args = parser.parse_args()
    strokes, subjects = population(args.players, args.rallies)
    per_player = strokes["hitter"].astype(str).value_counts()[subjects]
    out = {"benchmark": "population", "players": len(subjects), "strokes": len(strokes),
           "strokes_per_player": {"min": int(per_player.min()), "median": float(per_player.median()),
                                  "max": int(per_player.max())},
           "jobs": {}, "overhead_ms_per_task": {}}
    from distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None,
                      silence_logs=40) as cluster:
        for name in args.jobs:
            serial = run_job(name, strokes, subjects, 1)
            local = run_job(name, strokes, subjects, 2)
            with on_cluster(cluster.scheduler_address):
                dask = run_job(name, strokes, subjects, 2)
            out["jobs"][name] = {"serial_s": round(serial, 2), "two_processes_s": round(local, 2),
                                 "local_cluster_2_workers_s": round(dask, 2),
                                 "speedup_two_processes": round(serial / local, 2),
                                 "speedup_local_cluster": round(serial / dask, 2)}
        out["overhead_ms_per_task"] = {"serial": round(overhead(1), 3), "two_processes": round(overhead(2), 3)}
        with on_cluster(cluster.scheduler_address):
            out["overhead_ms_per_task"]["local_cluster"] = round(overhead(2), 3)
    out.update(cores=os.cpu_count(), load_average=[round(v, 2) for v in os.getloadavg()],
               python=platform.python_version())
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()

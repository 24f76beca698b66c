"""The main job's wall time, cold (an empty cache) and warm (a rerun), against its targets (3 min cold, 60 s warm).

Each run is ``pingpong-irl demo`` in a fresh process, as a user runs it, with the cache in a
temporary folder: the cold run simulates, runs every study and writes the report; the warm run
reruns into the same folder. The cold run's own step timings (``summary.json``) say where the
time goes. Prints JSON.

    python benchmarks/demo.py [--scenario paper] [--quick] [--n-jobs 2] [--cache DIR]

``--cache DIR`` uses that cache folder instead of an empty one (after ``analysis/paper_study.py``
has filled the default cache, ``--cache ~/.cache/pingpong-irl`` measures two warm runs; the first
run is reported as cold only when its cache folder started empty).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def run(argv: list[str], env: dict) -> dict:
    """Run the command in a fresh process; give its wall time and the CPU time of it and its children."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    done = subprocess.run([sys.executable, "-m", "pingpong_irl.cli", *argv], env=env, capture_output=True, text=True)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode != 0:
        raise SystemExit(f"benchmarks/demo.py: the demo failed: {done.stderr.strip()}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return {"wall_s": round(wall, 1), "cpu_s": round(cpu, 1)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="paper")
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--n-jobs", type=int, default=2)
    parser.add_argument("--cache", type=Path, default=None, help="cache folder (default: a new, empty one)")
    args = parser.parse_args()
    load_before = os.getloadavg()
    with tempfile.TemporaryDirectory() as tmp:
        cache = args.cache.expanduser() if args.cache else Path(tmp) / "cache"
        started_empty = not (cache / "demo").is_dir() or not any((cache / "demo").iterdir())
        env = {**os.environ, "PINGPONG_IRL_CACHE": str(cache)}
        out = Path(tmp) / "demo"
        argv = ["demo", "--scenario", args.scenario, "--out", str(out), "--n-jobs", str(args.n_jobs), "--quiet",
                *(["--quick"] if args.quick else [])]
        cold = run(argv, env)
        steps = json.loads((out / "summary.json").read_text(encoding="utf-8"))["timings_s"]
        warm = run(argv, env)
    print(json.dumps({
        "benchmark": "demo", "scenario": args.scenario, "quick": args.quick, "n_jobs": args.n_jobs,
        "first_run_was_cold": started_empty, "first": cold, "warm": warm, "first_run_steps_s": steps,
        "targets": {"cold_under_180_s": cold["wall_s"] < 180 if started_empty else None,
                    "warm_under_60_s": warm["wall_s"] < 60},
        "cores": os.cpu_count(), "load_average_before": [round(v, 2) for v in load_before],
        "load_average_after": [round(v, 2) for v in os.getloadavg()], "python": platform.python_version(),
    }, indent=2))


if __name__ == "__main__":
    main()

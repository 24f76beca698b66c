"""Benchmark: how long ``import pingpong_irl`` and its heavier sub-packages take in a fresh interpreter.

Prints JSON: per module, the median over ``--repeat`` fresh interpreters of the cumulative
``python -X importtime`` figure [s], and which heavy third-party packages the bare
``import pingpong_irl`` loads (the package's front imports the stroke table and the
features eagerly and everything else on first use).
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys

MODULES = ("pandas", "pingpong_irl", "pingpong_irl.sim", "pingpong_irl.irl", "pingpong_irl.report")
HEAVY = ("numpy", "pandas", "pyarrow", "scipy", "sklearn", "cvxpy", "pymunk", "matplotlib", "joblib", "jinja2", "tqdm")


def import_seconds(module: str) -> float:
    """Give the cumulative import time [s] of ``module`` in a fresh interpreter."""
    run = subprocess.run([sys.executable, "-X", "importtime", "-c", f"import {module}"], capture_output=True,
                         text=True, check=True)
    last = [line for line in run.stderr.splitlines() if line.startswith("import time:")][-1]
    return int(last.split("|")[1]) / 1e6


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=7, help="fresh interpreters per module (default 7)")
    args = parser.parse_args()
    code = f"import sys, pingpong_irl; print(','.join(m for m in {HEAVY!r} if m in sys.modules))"
    loaded = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip()
    out = {"median_import_s": {m: round(statistics.median(import_seconds(m) for _ in range(args.repeat)), 3)
                               for m in MODULES},
           "repeat": args.repeat, "heavy_modules_loaded_by_import_pingpong_irl": loaded.split(",") if loaded else []}
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()

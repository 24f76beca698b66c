"""Benchmark: documented features of 10⁶ synthetic strokes, against a per-stroke Python reference.

Prints JSON: strokes per second of :func:`pingpong_irl.compute_features` (best of
``--repeat`` runs, one core), the rate of a plain per-stroke Python implementation measured
on a sample in the same run, their ratio, and the largest difference between the two.

    python benchmarks/features.py [--strokes 1000000] [--reference-strokes 20000]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import time

import numpy as np

from pingpong_irl import FEATURE_NAMES, compute_features
from pingpong_irl.table import HALF_LENGTH, HALF_WIDTH
from pingpong_irl.testing import synthetic_strokes


def reference_features(row: dict, smash_threshold: float = 15.0, elbow_offset: float = 0.2) -> dict:
    """Compute one stroke's features the straightforward way (scalar math, no numpy)."""
    s = -1.0 if row["hit_x"] > 0 else 1.0
    bx, by = s * row["bounce_x"], s * row["bounce_y"]
    vx, vy, vz = s * row["vx"], s * row["vy"], row["vz"]
    fh = -1.0 if row.get("receiver_handedness") == "left" else 1.0
    failed = row["outcome"] in ("net", "out")
    out = {name: 0.0 for name in FEATURE_NAMES}
    if not failed:
        bx, by = min(max(bx, 0.0), HALF_LENGTH), min(max(by, -HALF_WIDTH), HALF_WIDTH)
        depth = min(2, max(0, math.ceil(bx / (HALF_LENGTH / 3)) - 1))
        side = min(2, max(0, math.floor((HALF_WIDTH - fh * by) / (2 * HALF_WIDTH / 3))))
        out[f"cell_{('short', 'mid', 'long')[depth]}_{('fh', 'mid', 'bh')[side]}"] = 1.0
        out["edge_side"] = HALF_WIDTH - abs(by)
        out["edge_end"] = HALF_LENGTH - bx
        ry = s * row["receiver_y"]
        out["opp_distance"] = abs(by - ry)
        out["opp_motion"] = s * row["receiver_vy"] * (0.0 if by == ry else math.copysign(1.0, by - ry))
        hx, hy, rx = s * row["hit_x"], s * row["hit_y"], s * row["receiver_x"]
        ball_y = by + (by - hy) / (bx - hx) * (rx - bx)
        out["elbow_distance"] = abs(ball_y - (ry + fh * elbow_offset))
    speed = math.sqrt(vx * vx + vy * vy + vz * vz)
    out["ball_speed"] = speed
    out["angle_lateral"] = -fh * math.atan2(vy, vx)
    out["angle_elevation"] = math.atan2(vz, math.hypot(vx, vy))
    out["smash"] = float(speed >= smash_threshold)
    out["won"] = float(row["outcome"] == "winner")
    out["lost"] = float(failed)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--strokes", type=int, default=1_000_000)
    parser.add_argument("--reference-strokes", type=int, default=20_000)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()

    strokes = synthetic_strokes(args.strokes, random_state=0)
    times = []
    for _ in range(args.repeat):
        start = time.perf_counter()
        features = compute_features(strokes, validate=False)
        times.append(time.perf_counter() - start)
    vectorised = args.strokes / min(times)

    start = time.perf_counter()
    compute_features(strokes, validate=True)
    with_validation = args.strokes / (time.perf_counter() - start)

    sample = strokes.iloc[: args.reference_strokes]
    records = sample.to_dict("records")
    start = time.perf_counter()
    reference = [reference_features(row) for row in records]
    reference_rate = len(records) / (time.perf_counter() - start)
    expected = np.array([[r[name] for name in FEATURE_NAMES] for r in reference])
    got = features.values.iloc[: args.reference_strokes][list(FEATURE_NAMES)].to_numpy()

    print(json.dumps({
        "benchmark": "features",
        "strokes": args.strokes,
        "features": len(FEATURE_NAMES),
        "strokes_per_s": round(vectorised),
        "strokes_per_s_with_validation": round(with_validation),
        "seconds": round(min(times), 4),
        "reference_strokes": len(records),
        "reference_strokes_per_s": round(reference_rate),
        "speedup_vs_reference": round(vectorised / reference_rate, 1),
        "max_abs_difference_vs_reference": float(np.max(np.abs(got - expected))),
        "target_strokes_per_s": 1_000_000,
        "meets_target": bool(vectorised >= 1_000_000),
        "threads": os.environ.get("OMP_NUM_THREADS", "default"),
        "python": platform.python_version(),
    }, indent=2))


if __name__ == "__main__":
    main()

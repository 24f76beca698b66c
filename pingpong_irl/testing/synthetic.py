"""Random but valid stroke tables for tests and benchmarks (no physics: use the simulator for that)."""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..strokes import validate_strokes
from ..table import HALF_LENGTH, HALF_WIDTH


def synthetic_strokes(n_strokes: int, random_state: int | np.random.Generator | None = 0,
                      mean_rally_length: float = 5.0, n_matches: int = 4) -> pd.DataFrame:
    """Give a validated stroke table of ``n_strokes`` random strokes played from both ends.

    Rallies alternate hitters, end in a winner, a net or an out ball, and carry every
    optional column, so every documented feature is available.
    """
    rng = np.random.default_rng(random_state)
    lengths = rng.geometric(1.0 / mean_rally_length, size=n_strokes)
    ends = np.cumsum(lengths)
    n_rallies = int(np.searchsorted(ends, n_strokes) + 1)
    lengths = lengths[:n_rallies]
    lengths[-1] -= int(ends[n_rallies - 1] - n_strokes)
    rally = np.repeat(np.arange(n_rallies), lengths)
    starts = np.concatenate([[0], np.cumsum(lengths)[:-1]])
    index = np.arange(n_strokes) - starts[rally]
    last = index == lengths[rally] - 1
    match = rally % n_matches

    # Player A of each rally starts at x < 0 in half the rallies: strokes come from both ends.
    a_end = np.where(rng.random(n_rallies) < 0.5, 1.0, -1.0)[rally]
    side = np.where(index % 2 == 0, a_end, -a_end)  # +1: hitter at x < 0
    hitter_number = 2 * match + index % 2
    receiver_number = 2 * match + 1 - index % 2
    hitter = np.char.add("p", hitter_number.astype(str))
    receiver = np.char.add("p", receiver_number.astype(str))

    ending = rng.choice(np.array(["winner", "net", "out"]), size=n_rallies, p=[0.5, 0.25, 0.25])[rally]
    outcome = np.where(last, ending, "in")
    failed = (outcome == "net") | (outcome == "out")
    last_hitter = hitter[starts + lengths - 1][rally]
    last_receiver = receiver[starts + lengths - 1][rally]
    winner = np.where(ending == "winner", last_hitter, last_receiver)

    speed = rng.gamma(6.0, 2.0, n_strokes)
    lateral = rng.normal(0.0, 0.25, n_strokes)
    elevation = rng.normal(0.1, 0.15, n_strokes)
    vx = speed * np.cos(elevation) * np.cos(lateral)
    vy = speed * np.cos(elevation) * np.sin(lateral)
    vz = speed * np.sin(elevation)
    bounce_x = rng.uniform(0.05, HALF_LENGTH, n_strokes)
    bounce_y = rng.uniform(-HALF_WIDTH, HALF_WIDTH, n_strokes)
    bounce_x[failed] = np.nan
    bounce_y[failed] = np.nan
    t_hit = rally * 20.0 + index * 0.8 + rng.uniform(0.0, 0.1, n_strokes)
    t_bounce = np.where(failed, np.nan, t_hit + rng.uniform(0.2, 0.5, n_strokes))
    hand = np.array(["right", "left"])

    frame = pd.DataFrame({
        "match_id": np.char.add("m", match.astype(str)),
        "rally_id": np.char.add("r", rally.astype(str)),
        "stroke_index": index,
        "hitter": hitter,
        "receiver": receiver,
        "t_hit": t_hit,
        "hit_x": -side * rng.uniform(1.3, 2.6, n_strokes),
        "hit_y": side * rng.uniform(-0.9, 0.9, n_strokes),
        "hit_z": rng.uniform(0.05, 0.6, n_strokes),
        "vx": side * vx, "vy": side * vy, "vz": vz,
        "bounce_x": side * bounce_x, "bounce_y": side * bounce_y, "t_bounce": t_bounce,
        "outcome": outcome,
        "rally_winner": winner,
        "spin_x": rng.normal(0, 30, n_strokes), "spin_y": rng.normal(0, 80, n_strokes),
        "spin_z": rng.normal(0, 30, n_strokes),
        "hitter_x": -side * rng.uniform(1.6, 3.0, n_strokes), "hitter_y": side * rng.uniform(-1, 1, n_strokes),
        "receiver_x": side * rng.uniform(1.6, 3.0, n_strokes), "receiver_y": side * rng.uniform(-1, 1, n_strokes),
        "receiver_vx": side * rng.normal(0, 1, n_strokes), "receiver_vy": side * rng.normal(0, 1.5, n_strokes),
        "hitter_handedness": hand[(hitter_number % 4 == 3).astype(int)],
        "receiver_handedness": hand[(receiver_number % 4 == 3).astype(int)],
        "source": "synthetic",
    })
    return validate_strokes(frame, "synthetic strokes")

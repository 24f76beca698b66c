"""Hypothesis strategies for valid strokes and stroke tables (needs the ``hypothesis`` package)."""

from __future__ import annotations

import numpy as np
import pandas as pd
from hypothesis import strategies as st

from ..strokes import validate_strokes
from ..table import HALF_LENGTH, HALF_WIDTH

_finite = dict(allow_nan=False, allow_infinity=False)


@st.composite
def strokes_rows(draw, landed: bool | None = None) -> dict:
    """Draw one stroke as a dict of column values, hitter at either end, any outcome."""
    end = draw(st.sampled_from([1.0, -1.0]))  # +1: hitter at x < 0
    outcome = draw(st.sampled_from(["in", "winner"] if landed else ["net", "out"] if landed is False
                                   else ["in", "winner", "net", "out"]))
    failed = outcome in ("net", "out")
    speed = draw(st.floats(0.5, 40.0, **_finite))
    lateral = draw(st.floats(-1.2, 1.2, **_finite))
    elevation = draw(st.floats(-1.0, 1.2, **_finite))
    bx = draw(st.floats(0.001, HALF_LENGTH, **_finite))
    by = draw(st.floats(-HALF_WIDTH, HALF_WIDTH, **_finite))
    row = {
        "hit_x": -end * draw(st.floats(0.05, 3.5, **_finite)),
        "hit_y": end * draw(st.floats(-1.5, 1.5, **_finite)),
        "hit_z": draw(st.floats(-0.5, 1.5, **_finite)),
        "vx": end * speed * np.cos(elevation) * np.cos(lateral),
        "vy": end * speed * np.cos(elevation) * np.sin(lateral),
        "vz": speed * np.sin(elevation),
        "bounce_x": np.nan if failed else end * bx,
        "bounce_y": np.nan if failed else end * by,
        "t_hit": draw(st.floats(0.0, 1e4, **_finite)),
        "outcome": outcome,
        "receiver_x": end * draw(st.floats(1.0, 4.0, **_finite)),
        "receiver_y": end * draw(st.floats(-2.0, 2.0, **_finite)),
        "receiver_vx": end * draw(st.floats(-4.0, 4.0, **_finite)),
        "receiver_vy": end * draw(st.floats(-4.0, 4.0, **_finite)),
        "spin_x": draw(st.floats(-300, 300, **_finite)),
        "spin_y": draw(st.floats(-300, 300, **_finite)),
        "spin_z": draw(st.floats(-300, 300, **_finite)),
        "receiver_handedness": draw(st.sampled_from(["right", "left"])),
    }
    row["t_bounce"] = np.nan if failed else row["t_hit"] + 0.3
    return row


@st.composite
def stroke_tables(draw, min_strokes: int = 1, max_strokes: int = 12, landed: bool | None = None) -> pd.DataFrame:
    """Draw a valid stroke table: one stroke per rally, so any mix of outcomes is legal."""
    rows = draw(st.lists(strokes_rows(landed=landed), min_size=min_strokes, max_size=max_strokes))
    frame = pd.DataFrame(rows)
    n = len(frame)
    frame.insert(0, "match_id", "m")
    frame.insert(1, "rally_id", [f"r{i}" for i in range(n)])
    frame.insert(2, "stroke_index", 0)
    frame.insert(3, "hitter", "a")
    frame.insert(4, "receiver", "b")
    frame["rally_winner"] = np.where(frame["outcome"] == "winner", "a", "b")
    return validate_strokes(frame, "generated strokes")

"""ITTF table geometry, the project frame, and mirroring strokes into the hitter's frame.

The project frame (docs/design.md §2): origin at the centre of the playing surface, x along the
table's length, y across it, z up, SI units. The hitter's frame is the project frame
turned by 180° about z where needed, so that the hitter stands at x < 0 and plays toward
+x; the receiver then faces −x and its right-hand side is +y.
"""

from __future__ import annotations

import numpy as np

# ITTF Handbook 2024, rules 2.1 (table), 2.2 (net assembly), 2.3 (ball).
TABLE_LENGTH = 2.74
"""Length of the playing surface along x [m]."""
TABLE_WIDTH = 1.525
"""Width of the playing surface along y [m]."""
HALF_LENGTH = TABLE_LENGTH / 2.0
"""L: distance from the net to an end line [m]."""
HALF_WIDTH = TABLE_WIDTH / 2.0
"""W: distance from the centre line to a side line [m]."""
TABLE_HEIGHT = 0.76
"""Height of the playing surface above the floor [m]."""
NET_HEIGHT = 0.1525
"""Height of the net above the playing surface [m]."""
NET_OVERHANG = 0.1525
"""How far the net posts stand outside each side line [m]."""
BALL_DIAMETER = 0.040
"""Ball diameter [m]."""
BALL_RADIUS = BALL_DIAMETER / 2.0
"""Ball radius [m]."""
BALL_MASS = 0.0027
"""Ball mass [kg]."""
GRAVITY = 9.81
"""Standard gravity [m/s²]."""

CELL_DEPTHS = ("short", "mid", "long")
"""Thirds of the receiver's half along x, nearest the net first."""
CELL_SIDES = ("fh", "mid", "bh")
"""Thirds of the table across y, labelled from the receiver's handedness."""


def hitter_side_sign(hit_x: np.ndarray, vx: np.ndarray, bounce_x: np.ndarray | None = None) -> np.ndarray:
    """Give +1 where the hitter stands at x < 0 and −1 where the stroke must be mirrored.

    The hitter's end is the sign of ``hit_x`` (a legal hit is over or behind one's own
    half); where ``hit_x`` is 0 or missing, the ball's direction of travel decides, and
    where that is missing too, the bounce (on the receiver's half, so at the other end).
    """
    hit_x = np.asarray(hit_x, dtype=float)
    vx = np.asarray(vx, dtype=float)
    by_position = np.where(hit_x > 0.0, -1.0, 1.0)
    by_velocity = np.where(vx < 0.0, -1.0, 1.0)
    if bounce_x is not None:
        bounce_x = np.asarray(bounce_x, dtype=float)
        by_velocity = np.where(np.isnan(vx) & (bounce_x < 0.0), -1.0, by_velocity)
    undecided = ~(np.abs(hit_x) > 0.0)  # True for 0 and NaN
    return np.where(undecided, by_velocity, by_position)


def mirror(values: np.ndarray, sign: np.ndarray) -> np.ndarray:
    """Turn x- or y-like quantities into the hitter's frame (multiply by the side sign).

    The 180° turn about z maps (x, y) to (−x, −y); z-like quantities are unchanged.
    """
    return np.asarray(values, dtype=float) * sign


def cell_indices(bounce_x: np.ndarray, lateral_from_right: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Give (depth, side) indices 0–2 of receiver-half bounces in the hitter's frame.

    ``lateral_from_right`` is y measured positive toward the receiver's forehand side
    (y for a right-handed receiver, −y for a left-handed one); side 0 is forehand.
    Values on a boundary go to the cell nearer the net along x and to the one nearer the
    backhand across y.
    """
    bx = np.asarray(bounce_x, dtype=float)
    fh = np.asarray(lateral_from_right, dtype=float)
    depth = np.clip(np.ceil(bx / (HALF_LENGTH / 3.0)) - 1.0, 0, 2)
    third = TABLE_WIDTH / 3.0
    side = np.clip(np.floor((HALF_WIDTH - fh) / third), 0, 2)
    # NaN (no bounce) → cell 0, as np.nan_to_num would (the clipped values hold no infinities), at less cost.
    return (np.where(np.isnan(depth), 0.0, depth).astype(np.int64),
            np.where(np.isnan(side), 0.0, side).astype(np.int64))


XY_COLUMNS = ("hit_x", "hit_y", "vx", "vy", "bounce_x", "bounce_y", "spin_x", "spin_y",
              "hitter_x", "hitter_y", "receiver_x", "receiver_y", "receiver_vx", "receiver_vy",
              "receiver_elbow_y")
"""Stroke-table columns that change sign under the half turn about z (x → −x, y → −y)."""


def half_turn(strokes, rows=None):
    """Give a copy of a stroke table turned 180° about z on ``rows`` (a boolean mask; all if None).

    Positions, velocities and the x/y components of spin change sign; heights, times and
    ``spin_z`` do not. Turning a stroke gives the same stroke seen from the other end.
    """
    import pandas as pd

    turned = strokes.copy()
    mask = np.ones(len(strokes), dtype=bool) if rows is None else np.asarray(rows, dtype=bool)
    for name in XY_COLUMNS:
        if name in turned.columns:
            values = turned[name].to_numpy(dtype=float, copy=True)
            values[mask] = -values[mask]
            turned[name] = pd.Series(values, index=turned.index)
    return turned


def to_hitter_frame(strokes):
    """Give a copy of a stroke table with every stroke turned so that its hitter is at x < 0."""
    sign = hitter_side_sign(strokes["hit_x"].to_numpy(dtype=float), strokes["vx"].to_numpy(dtype=float),
                            strokes["bounce_x"].to_numpy(dtype=float))
    return half_turn(strokes, sign < 0)

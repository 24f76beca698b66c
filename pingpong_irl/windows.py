"""Horizon windows (docs/design.md §4): a stroke and the same player's next shots in the rally.

For a stroke at index t by player p, the H-window is p's strokes t, t+2, …, t+2(H−1)
in the same rally; its value under weights w is the average J_H = (1/H') Σ w·f over the
H' ≤ H strokes that exist (a window cut short by the end of the rally averages what
exists, so its terminal features carry the outcome). Since J_H is linear in w, a window
is summarised by its mean feature vector.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from .errors import FitError
from .strokes import ID_COLUMNS, rally_codes


def window_members(strokes: pd.DataFrame, horizon: int) -> np.ndarray:
    """Give an (n, horizon) array of the row positions in each stroke's window, −1 past its end.

    Column 0 is the stroke itself. A window ends early at the end of the rally, at a gap
    in ``stroke_index``, or where the hitter of stroke t+2i is not the hitter of t.
    """
    horizon = check_horizon(horizon)
    n = len(strokes)
    members = np.full((n, horizon), -1, dtype=np.int64)
    members[:, 0] = np.arange(n)
    if n == 0 or horizon == 1:
        return members
    later = rally_offset_rows(strokes, tuple(range(2, 2 * horizon, 2)))
    hitter = pd.factorize(strokes["hitter"])[0]
    alive = np.ones(n, dtype=bool)
    for i in range(1, horizon):  # a loop over the horizon, not over strokes
        row = later[:, i - 1]
        alive &= (row >= 0) & (hitter[np.maximum(row, 0)] == hitter)
        members[alive, i] = row[alive]
    return members


def rally_offset_rows(strokes: pd.DataFrame, offsets: tuple[int, ...]) -> np.ndarray:
    """Give an (n, len(offsets)) array of the rows of strokes t+offset in each stroke's rally, −1 if absent.

    Stroke t+offset is the stroke of the same match and rally whose ``stroke_index`` is
    the stroke's own plus ``offset`` (negative offsets look back: −1 is the previous stroke).
    """
    n = len(strokes)
    offsets = tuple(int(k) for k in offsets)
    found_rows = np.full((n, len(offsets)), -1, dtype=np.int64)
    if n == 0 or not offsets:
        return found_rows
    key = rally_codes(strokes).astype(np.int64)
    index = strokes["stroke_index"].to_numpy(dtype=np.int64)
    # One sortable number per stroke, (rally, stroke_index), spaced so no offset reaches another rally.
    span = int(index.max()) + max(abs(k) for k in offsets) + 1
    code = key * span + index
    order = np.argsort(code, kind="stable")
    code_sorted = code[order]
    for j, offset in enumerate(offsets):  # a loop over offsets, not over strokes
        target = code + offset
        found = np.minimum(np.searchsorted(code_sorted, target), n - 1)
        hit = code_sorted[found] == target
        found_rows[hit, j] = order[found[hit]]
    return found_rows


def window_means(values: np.ndarray, members: np.ndarray) -> np.ndarray:
    """Average the feature rows of each window's members (rows of ``values``), ignoring −1."""
    values = np.asarray(values, dtype=float)
    present = members >= 0
    total = np.zeros((members.shape[0], values.shape[1]))
    for i in range(members.shape[1]):  # H ≤ a handful: the loop is over horizon, not strokes
        rows = present[:, i]
        total[rows] += values[members[rows, i]]
    return total / present.sum(axis=1, keepdims=True)


def window_table(strokes: pd.DataFrame, features: pd.DataFrame, horizon: int) -> pd.DataFrame:
    """Give one row per stroke: its identifying columns, window length and mean window features.

    ``features`` holds one row per stroke in the order of ``strokes`` (as
    :func:`pingpong_irl.features.compute_features` gives them).
    """
    if len(features) != len(strokes):
        raise FitError(f"features: expected one row per stroke ({len(strokes)}), got {len(features)}.")
    members = window_members(strokes, horizon)
    means = window_means(features.to_numpy(dtype=float), members)
    ids = strokes[list(ID_COLUMNS)].reset_index(drop=True)
    ids["window_length"] = (members >= 0).sum(axis=1)
    return pd.concat([ids, pd.DataFrame(means, columns=features.columns)], axis=1)


def check_horizon(horizon) -> int:
    """Give ``horizon`` as an int after checking it is a positive whole number."""
    if isinstance(horizon, bool) or not isinstance(horizon, (int, np.integer)) or horizon < 1:
        raise FitError(f"horizon: expected a whole number of shots ≥ 1, got {horizon!r}.")
    return int(horizon)

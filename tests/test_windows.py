"""Horizon windows: the player's own next strokes in the rally and their average."""

import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from pingpong_irl import window_means, window_members, window_table
from pingpong_irl.errors import FitError

from conftest import make_strokes


def _rally(n, rally="r0", **kw):
    return [dict(rally_id=rally, stroke_index=i, hitter="ab"[i % 2], receiver="ba"[i % 2],
                 hit_x=-1.8 if i % 2 == 0 else 1.8, vx=8.0 if i % 2 == 0 else -8.0,
                 bounce_x=0.8 if i % 2 == 0 else -0.8, **kw) for i in range(n)]


def test_members_are_the_players_own_next_strokes_cut_at_the_rally_end():
    strokes = make_strokes(_rally(5))
    members = window_members(strokes, 3)
    assert members.tolist() == [[0, 2, 4], [1, 3, -1], [2, 4, -1], [3, -1, -1], [4, -1, -1]]


def test_horizon_one_is_the_stroke_alone():
    strokes = make_strokes(_rally(3))
    assert window_members(strokes, 1).tolist() == [[0], [1], [2]]


def test_windows_do_not_depend_on_row_order_or_cross_rallies():
    strokes = make_strokes(_rally(4, "r0") + _rally(3, "r1"))
    shuffled = strokes.sample(frac=1.0, random_state=3).reset_index(drop=True)
    members = window_members(shuffled, 2)
    for row, window in enumerate(members):
        first = shuffled.iloc[row]
        for position in window[window >= 0][1:]:
            later = shuffled.iloc[position]
            assert later.rally_id == first.rally_id and later.hitter == first.hitter
            assert later.stroke_index == first.stroke_index + 2


def test_a_gap_in_the_stroke_indices_ends_the_window():
    rows = _rally(5)
    del rows[2]  # strokes 0, 1, 3, 4: stroke 0's next own shot is missing
    members = window_members(make_strokes(rows), 3)
    assert members[0].tolist() == [0, -1, -1]
    assert members[1].tolist() == [1, 2, -1]  # 1 → 3 (row 2)


def test_window_means_average_what_exists():
    values = np.array([[1.0, 0.0], [2.0, 1.0], [4.0, 3.0]])
    members = np.array([[0, 2, -1], [1, -1, -1]])
    np.testing.assert_allclose(window_means(values, members), [[2.5, 1.5], [2.0, 1.0]])


def test_window_table_keeps_ids_and_lengths():
    strokes = make_strokes(_rally(4))
    features = pd.DataFrame({"f": [1.0, 2.0, 3.0, 4.0]})
    table = window_table(strokes, features, 2)
    assert table["window_length"].tolist() == [2, 2, 1, 1]
    assert table["f"].tolist() == [2.0, 3.0, 3.0, 4.0]
    assert table["hitter"].tolist() == ["a", "b", "a", "b"]


@pytest.mark.parametrize("bad", [0, -1, 1.5, True, "2"])
def test_bad_horizons_are_refused(bad):
    with pytest.raises(FitError, match="horizon"):
        window_members(make_strokes(_rally(2)), bad)


def test_windows_load_without_the_solvers_or_the_simulator():
    # A fresh interpreter: the window functions must not pull in scikit-learn, cvxpy, scipy or pymunk.
    code = ("import sys, pingpong_irl as pp; pp.window_table; "
            "print(','.join(m for m in ('sklearn', 'cvxpy', 'scipy', 'pymunk', 'joblib', 'pingpong_irl.irl') "
            "if m in sys.modules))")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert result.stdout.strip() == ""

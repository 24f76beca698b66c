"""The player table: counts from the stroke table, handedness only where it is recorded."""

from __future__ import annotations

import numpy as np

from pingpong_irl.players import player_table, players_summary
from pingpong_irl.strokes import validate_strokes

from conftest import make_strokes


def _table():
    return validate_strokes(make_strokes([
        dict(rally_id="r1", stroke_index=0, hitter="a", receiver="b", hitter_handedness="right",
             receiver_handedness="left", rally_winner="a", outcome="in"),
        dict(rally_id="r1", stroke_index=1, hitter="b", receiver="a", t_hit=0.7, hit_x=1.8, vx=-8.0,
             bounce_x=-0.8, t_bounce=1.0, hitter_handedness="left", receiver_handedness="right",
             rally_winner="a", outcome="net", bounce_y=np.nan),
        dict(match_id="m2", rally_id="r1", stroke_index=0, hitter="a", receiver="c", rally_winner="c",
             hitter_handedness="left", outcome="out", bounce_x=np.nan, bounce_y=np.nan, t_bounce=np.nan),
    ]))


def test_counts_strokes_hit_and_rallies_and_matches_played():
    table = player_table(_table()).set_index("player")
    assert table.loc["a", ["strokes", "rallies", "matches"]].tolist() == [2, 2, 2]
    assert table.loc["b", ["strokes", "rallies", "matches"]].tolist() == [1, 1, 1]
    assert table.loc["c", ["strokes", "rallies", "matches"]].tolist() == [0, 1, 1]  # received only
    assert table.loc["a", "match_ids"] == ["m", "m2"]
    assert table["rallies_won"].to_dict() == {"a": 1, "b": 0, "c": 1}


def test_handedness_is_recorded_unknown_or_mixed():
    table = player_table(_table()).set_index("player")
    assert table.loc["b", "handedness"] == "left"
    assert table.loc["a", "handedness"] == "mixed"  # right twice, left once in the records
    assert table.loc["a", ["right", "left"]].tolist() == [2, 1]
    assert table.loc["c", "handedness"] == "unknown"  # nothing recorded: not guessed


def test_the_summary_counts_the_unknowns():
    summary = players_summary(_table())
    assert summary["handedness_unknown"] == 1 and summary["handedness_mixed"] == 1
    assert summary["rallies"] == 2 and summary["matches"] == 2 and summary["strokes"] == 3

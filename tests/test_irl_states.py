"""State vectors: the hit, the incoming ball turned into the hitter's frame, serves marked, not invented."""

import math

import numpy as np
import pytest

from pingpong_irl.irl import STATE_COLUMNS, stroke_states
from pingpong_irl.irl.states import SERVE_SEPARATION
from pingpong_irl.strokes import validate_strokes

from conftest import make_strokes


@pytest.fixture
def rally():
    """A three-stroke rally: a serves from x < 0, b returns from x > 0, a plays again."""
    return validate_strokes(make_strokes([
        dict(stroke_index=0, hitter="a", receiver="b", hit_x=-1.8, hit_y=0.3, hit_z=0.3, vx=8.0, vy=-1.0, vz=1.0,
             bounce_x=0.9, bounce_y=-0.2, receiver_y=0.5, receiver_vy=1.0),
        dict(stroke_index=1, hitter="b", receiver="a", hit_x=1.6, hit_y=0.2, hit_z=0.25, vx=-10.0, vy=2.0, vz=0.5,
             bounce_x=-0.7, bounce_y=0.4, receiver_y=-0.1, receiver_vy=-2.0),
        dict(stroke_index=2, hitter="a", receiver="b", hit_x=-1.5, hit_y=0.1, hit_z=0.2, vx=9.0, vy=0.5, vz=0.8,
             bounce_x=1.0, bounce_y=0.3, receiver_y=0.2, receiver_vy=0.0),
    ], rally_winner="a"))


def test_the_incoming_ball_is_the_previous_stroke_seen_from_the_hitter(rally):
    states = stroke_states(rally).values
    # Stroke 1, played from x > 0: the serve's velocity (8, −1, 1) turns into (−8, 1, 1), its bounce into (−0.9, 0.2).
    row = states.iloc[1]
    assert row["hit_x"] == pytest.approx(-1.6) and row["hit_y"] == pytest.approx(-0.2)
    assert row["in_speed"] == pytest.approx(math.sqrt(66))
    assert row["in_angle_lateral"] == pytest.approx(math.atan2(1, 8))
    assert row["in_angle_elevation"] == pytest.approx(math.atan2(1, math.sqrt(65)))
    assert (row["in_bounce_x"], row["in_bounce_y"]) == pytest.approx((-0.9, 0.2))
    # Stroke 2, from x < 0: stroke 1's velocity (−10, 2, 0.5) is already in a's frame.
    row = states.iloc[2]
    assert row["in_angle_lateral"] == pytest.approx(math.atan2(2, 10))
    assert (row["in_bounce_x"], row["in_bounce_y"]) == pytest.approx((-0.7, 0.4))


def test_receiver_columns_are_mirrored_like_positions(rally):
    states = stroke_states(rally).values
    assert states["receiver_y"].tolist() == pytest.approx([0.5, 0.1, 0.2])
    assert states["receiver_vy"].tolist() == pytest.approx([1.0, 2.0, 0.0])


def test_a_serve_is_marked_and_gets_no_invented_incoming_ball(rally):
    states = stroke_states(rally).values
    assert states["serve"].tolist() == [1.0, 0.0, 0.0]
    incoming = ["in_speed", "in_angle_lateral", "in_angle_elevation", "in_bounce_x", "in_bounce_y"]
    assert states.loc[0, incoming].isna().all() and states.loc[1:, incoming].notna().all().all()


def test_columns_the_table_lacks_are_reported_not_filled(rally):
    states = stroke_states(rally)
    assert "hitter_x" not in states.columns and "receiver_x" not in states.columns
    assert "does not have" in states.unavailable["hitter_x"]
    assert set(states.columns) <= set(STATE_COLUMNS) and "receiver_y" in states.columns


def test_a_missing_previous_stroke_is_noted(rally):
    states = stroke_states(rally.iloc[[0, 2]].reset_index(drop=True))
    assert np.isnan(states.values.loc[1, "in_speed"])
    assert any("previous stroke is not in the table" in note for note in states.notes)


def test_standardised_states_keep_serves_apart_and_put_missing_values_at_the_mean(rally):
    states = stroke_states(rally)
    z = states.standardised()
    columns = list(states.columns)
    assert np.isfinite(z).all()
    assert z[0, columns.index("in_speed")] == 0.0
    serve = columns.index("serve")
    assert z[0, serve] - z[1, serve] == pytest.approx(SERVE_SEPARATION)
    assert z[:, columns.index("hit_x")].mean() == pytest.approx(0.0)

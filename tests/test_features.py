"""The documented reward features, against values computed by hand.

Hand calculations for the four strokes of the ``hand_strokes`` fixture (hitter's frame):

A  bounce (0.9, −0.5): 0.9 ≤ 2L/3 = 0.913 → mid; y = −0.5 < −W/3 for a right-hander → bh.
   edge_side 0.7625 − 0.5 = 0.2625, edge_end 1.37 − 0.9 = 0.47, opp_distance |−0.5 − 0.2| = 0.7,
   opp_motion 1.0·sign(−0.7) = −1, speed √102, lateral −atan2(−1, 10) = atan(0.1),
   elevation atan2(1, √101). Elbow: the line (−1.8, 0.3) → (0.9, −0.5) reaches x = 2.2 at
   y = −0.5 − 0.8/2.7·1.3 = −0.885185; elbow 0.2 + 0.2 = 0.4; distance 1.285185.
B  turned: hit (−1.5, 0.2), v (20, −2, −1), bounce (1.2, 0.6), receiver (2.0, −0.1) moving +0.5.
   Long; left-hander's forehand is −y, so y = 0.6 → bh. edge_side 0.1625, edge_end 0.17,
   opp_distance 0.7, opp_motion +0.5, speed √405 ≥ 15 → smash, lateral +atan2(−2, 20),
   elevation atan2(−1, √404). Elbow: line reaches x = 2.0 at y = 0.6 + 0.4/2.7·0.8 = 0.718519;
   elbow −0.1 − 0.2 = −0.3; distance 1.018519. A winner.
C  net ball: no placement, lost.   D  out ball from x > 0: no placement, lost.
"""

import math

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings

from pingpong_irl import CELL_FEATURES, FEATURE_NAMES, FEATURES, compute_features, feature_table
from pingpong_irl.errors import FeatureError
from pingpong_irl.table import HALF_LENGTH, HALF_WIDTH, half_turn
from pingpong_irl.testing.strategies import stroke_tables

from conftest import make_strokes

EXPECTED = {
    "A": {"cell_mid_bh": 1.0, "edge_side": 0.2625, "edge_end": 0.47, "opp_distance": 0.7, "opp_motion": -1.0,
          "ball_speed": math.sqrt(102), "angle_lateral": math.atan(0.1),
          "angle_elevation": math.atan2(1, math.sqrt(101)), "elbow_distance": 1.285185185, "smash": 0.0,
          "won": 0.0, "lost": 0.0},
    "B": {"cell_long_bh": 1.0, "edge_side": 0.1625, "edge_end": 0.17, "opp_distance": 0.7, "opp_motion": 0.5,
          "ball_speed": math.sqrt(405), "angle_lateral": math.atan2(-2, 20),
          "angle_elevation": math.atan2(-1, math.sqrt(404)), "elbow_distance": 1.018518519, "smash": 1.0,
          "won": 1.0, "lost": 0.0},
    "C": {"edge_side": 0.0, "edge_end": 0.0, "opp_distance": 0.0, "opp_motion": 0.0, "elbow_distance": 0.0,
          "ball_speed": math.sqrt(148), "angle_lateral": 0.0, "angle_elevation": math.atan2(-2, 12),
          "smash": 0.0, "won": 0.0, "lost": 1.0},
    "D": {"edge_side": 0.0, "edge_end": 0.0, "opp_distance": 0.0, "opp_motion": 0.0, "elbow_distance": 0.0,
          "ball_speed": math.sqrt(94), "angle_lateral": -math.atan2(-3, 9),
          "angle_elevation": math.atan2(2, math.sqrt(90)), "smash": 0.0, "won": 0.0, "lost": 1.0},
}


@pytest.mark.parametrize("row, label", [(0, "A"), (1, "B"), (2, "C"), (3, "D")])
def test_hand_computed_features(hand_strokes, row, label):
    values = compute_features(hand_strokes).values.iloc[row]
    expected = {name: 0.0 for name in CELL_FEATURES} | EXPECTED[label]
    for name, value in expected.items():
        assert values[name] == pytest.approx(value, abs=1e-6), name


def test_every_documented_feature_is_computed_with_its_documented_name(hand_strokes):
    features = compute_features(hand_strokes)
    assert features.available == FEATURE_NAMES
    assert len(FEATURE_NAMES) == 20 and set(feature_table().columns) == {"symbol", "unit", "description"}
    assert FEATURES["edge_side"].symbol == "δtx" and FEATURES["opp_motion"].unit == "m/s"


def test_smash_threshold_is_configurable(hand_strokes):
    assert compute_features(hand_strokes, smash_threshold=10.0).values["smash"].tolist() == [1, 1, 1, 0]


def test_measured_elbow_is_used_when_present(hand_strokes):
    frame = hand_strokes.assign(receiver_elbow_y=[0.1, np.nan, np.nan, np.nan])
    features = compute_features(frame)
    # A: the ball reaches the hitting line at y = −0.885185; the measured elbow is at 0.1.
    assert features.values["elbow_distance"].iloc[0] == pytest.approx(0.985185185)
    assert features.values["elbow_distance"].iloc[1] == pytest.approx(1.018518519)
    assert any("elbow not measured for 1 of 4" in note for note in features.notes)


def test_elbow_offset_is_configurable(hand_strokes):
    features = compute_features(hand_strokes, elbow_offset=0.0)
    assert features.values["elbow_distance"].iloc[0] == pytest.approx(1.085185185)  # |−0.885 − 0.2|


def test_missing_receiver_position_makes_its_features_unavailable(hand_strokes):
    frame = hand_strokes.drop(columns=["receiver_x", "receiver_y", "receiver_vy"])
    features = compute_features(frame)
    assert set(features.unavailable) == {"opp_distance", "opp_motion", "elbow_distance"}
    assert "receiver_y" in features.unavailable["opp_distance"]
    assert "opp_distance" not in features.values.columns  # not filled with zeros
    assert features.values["edge_side"].iloc[0] == pytest.approx(0.2625)


def test_an_empty_column_is_unavailable_too(hand_strokes):
    features = compute_features(hand_strokes.assign(receiver_vy=np.nan))
    assert "opp_motion" in features.unavailable and "holds no values" in features.unavailable["opp_motion"]


def test_partly_missing_inputs_give_nan_on_those_strokes_only(hand_strokes):
    frame = hand_strokes.copy()
    frame.loc[0, "receiver_y"] = np.nan
    features = compute_features(frame)
    assert np.isnan(features.values["opp_distance"].iloc[0])
    assert features.values["opp_distance"].iloc[1] == pytest.approx(0.7)
    assert features.values["opp_distance"].iloc[2] == 0.0  # a net ball has no placement
    assert features.missing_counts["opp_distance"] == 1


def test_missing_handedness_is_assumed_right_and_said(hand_strokes):
    frame = hand_strokes.drop(columns=["receiver_handedness"])
    features = compute_features(frame)
    # B's receiver is now taken as right-handed: y = 0.6 is its forehand.
    assert features.values["cell_long_fh"].iloc[1] == 1.0
    assert features.values["angle_lateral"].iloc[1] == pytest.approx(-math.atan2(-2, 20))
    assert any("assumed right-handed" in note for note in features.notes)


def test_source_placement_cell_is_used_when_the_bounce_was_not_measured():
    frame = make_strokes([dict(bounce_x=np.nan, bounce_y=np.nan, bounce_cell="long_fh"),
                          dict(rally_id="r1", bounce_x=np.nan, bounce_y=np.nan)])
    features = compute_features(frame)
    assert features.values.loc[0, CELL_FEATURES].tolist() == [0, 0, 0, 0, 0, 0, 1, 0, 0]
    assert features.values.loc[1, CELL_FEATURES].isna().all()  # landed, placement unknown
    assert "edge_side" in features.unavailable


def test_bad_settings_are_refused(hand_strokes):
    with pytest.raises(FeatureError, match="smash_threshold"):
        compute_features(hand_strokes, smash_threshold=-1)
    with pytest.raises(FeatureError, match="default_handedness"):
        compute_features(hand_strokes, default_handedness="both")


@settings(max_examples=60, deadline=None)
@given(stroke_tables())
def test_a_stroke_and_its_mirror_image_have_identical_features(strokes):
    original = compute_features(strokes).values
    mirrored = compute_features(half_turn(strokes)).values
    pd.testing.assert_frame_equal(original, mirrored, atol=1e-9, rtol=0)


@settings(max_examples=60, deadline=None)
@given(stroke_tables(landed=True))
def test_a_ball_on_the_table_is_in_exactly_one_cell(strokes):
    cells = compute_features(strokes).values[list(CELL_FEATURES)]
    assert (cells.sum(axis=1) == 1).all()


@settings(max_examples=60, deadline=None)
@given(stroke_tables(landed=False))
def test_a_ball_that_missed_the_table_is_in_no_cell(strokes):
    cells = compute_features(strokes).values[list(CELL_FEATURES)]
    assert (cells.sum(axis=1) == 0).all()


@settings(max_examples=60, deadline=None)
@given(stroke_tables())
def test_edge_distances_lie_in_their_ranges_and_angles_are_finite(strokes):
    values = compute_features(strokes).values
    assert values["edge_side"].between(0, HALF_WIDTH).all()
    assert values["edge_end"].between(0, HALF_LENGTH).all()
    assert np.isfinite(values[["angle_lateral", "angle_elevation"]].to_numpy()).all()
    assert values["angle_lateral"].abs().max() <= math.pi
    assert values["angle_elevation"].abs().max() <= math.pi / 2

"""What the outcome model learns from: the winner model's inputs follow the launch trust, and a winner model with
too few landed balls leaves ``won`` out of the fit (it would be a fixed share of 1 − ``lost``)."""

import warnings
from pathlib import Path

import pytest

from pingpong_irl import FitWarning, RelativeEntropyIRL
from pingpong_irl.irl import ShotSampler
from pingpong_irl.strokes import read_strokes
from pingpong_irl.testing.toy import boltzmann_toy

SAMPLE = Path(__file__).resolve().parents[1] / "data" / "sample_strokes.csv"


@pytest.fixture(scope="module")
def toy():
    return boltzmann_toy(300, random_state=5, flight="ballistic")


@pytest.mark.parametrize("elevation, uses_elevation", [("ballistic", True), ("uniform", False)])
def test_the_winner_model_learns_the_elevation_only_from_trusted_launches(toy, elevation, uses_elevation):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FitWarning)
        est = RelativeEntropyIRL(horizon=1, alternatives=ShotSampler(elevation=elevation, n_alternatives=8, n_aims=4),
                                 random_state=0).fit(toy.strokes, "expert")
    inputs = est.sampler_.outcomes_.won_features_
    assert ("angle_elevation" in inputs) is uses_elevation, inputs
    assert "ball_speed" in inputs and "edge_side" in inputs


def test_won_is_left_out_with_a_note_when_too_few_landed_balls_teach_the_winner_model():
    strokes = read_strokes(SAMPLE)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", FitWarning)
        est = RelativeEntropyIRL(horizon=1, random_state=0).fit(strokes, "expert", [])
    assert est.sampler_.outcomes_.won_is_constant
    assert "won" not in est.raw_weights_.index and "lost" in est.raw_weights_.index
    assert any("won cannot be told apart from lost" in str(w.message) for w in caught)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FitWarning)
        pooled = RelativeEntropyIRL(horizon=1, random_state=0).fit(strokes, "expert")  # every other player's balls too
    assert not pooled.sampler_.outcomes_.won_is_constant and "won" in pooled.raw_weights_.index

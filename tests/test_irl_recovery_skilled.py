"""Recovery of a simulated player's known reward against a skilled opponent, by RE, MMS and MMG at their defaults.

The scenario is written here: a greedy subject (H = 1, rationality 8) who likes deep balls
to the backhand, far from the receiver and away from its elbow, fast and flat, and wins
and fails as +3/−3, against an opponent who plays well (rationality 5) — the case where
a reward learned against a random feeder went wrong. The benchmark
``benchmarks/irl_recovery.py`` gives the figures over the whole grid.
"""

import tomllib
import warnings

import numpy as np
import pytest

from pingpong_irl import FitWarning, MaxMarginGameIRL, MaxMarginStateIRL, RelativeEntropyIRL, reward_cosine

SCENARIO = """
[simulation]
seed = 31

[[players]]
id = "opponent"
horizon = 1
rationality = 5.0
execution_noise = 0.05
weights = { cell_long_mid = 0.3, opp_distance = 0.5, won = 3.0, lost = -3.0 }

[[players]]
id = "subject"
horizon = 1
rationality = 8.0
execution_noise = 0.045
max_speed = 26.0
weights = { cell_long_bh = 0.6, cell_short_fh = -0.5, opp_distance = 1.2, elbow_distance = -0.6, ball_speed = 0.08, \
            angle_elevation = -1.0, won = 3.0, lost = -3.0 }

[[matches]]
players = ["subject", "opponent"]
rallies = 300
"""


@pytest.fixture(scope="module")
def skilled_play():
    from pingpong_irl.sim import parse_scenario, simulate

    result = simulate(parse_scenario(tomllib.loads(SCENARIO)), n_jobs=2)
    return result.strokes, result.truth["players"]["subject"]["weights"]


def _fit(est, strokes):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FitWarning)
        return est.fit(strokes, "subject")


@pytest.mark.slow
@pytest.mark.parametrize("make, floor", [
    (lambda: RelativeEntropyIRL(horizon=1, random_state=0), 0.9),
    (lambda: MaxMarginStateIRL(horizon=1, random_state=0), 0.7),
    (lambda: MaxMarginGameIRL(horizon=1, random_state=0), 0.7),
], ids=["re", "mms", "mmg"])
def test_defaults_recover_the_reward_of_a_player_against_a_skilled_opponent(skilled_play, make, floor):
    strokes, truth = skilled_play
    assert 600 <= (strokes["hitter"] == "subject").sum() <= 1000
    est = _fit(make(), strokes)
    cosine = reward_cosine(truth, est.raw_weights_, est.feature_scale_["std"])
    assert cosine >= floor, cosine
    # true won > 0 > lost: the learned outcome weights have the same signs
    assert est.raw_weights_["won"] > 0 > est.raw_weights_["lost"], est.raw_weights_[["won", "lost"]]
    assert np.isfinite(est.raw_weights_.to_numpy()).all()

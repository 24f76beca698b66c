"""Recovery of a known reward: a Boltzmann expert whose weights are written here, not taken from the toy module.

The scenario: a player who likes balls deep to the backhand, away from the receiver and
against its movement, flat and fast, and dislikes short balls to the forehand and the
centre; rationality β = 8 over 32 candidates per stroke; the baseline player chooses at
random. Figures measured (seed 11, 2,000 expert strokes, horizon 1): RE sampled 0.94,
MMS source 0.83, MMS soft 0.97, MMG 0.84, RE with the random player's windows 0.82; RE
sampled fitted with H = 2 0.94 (see benchmarks/irl.py for more seeds and sizes).
"""


import numpy as np
import pytest

from pingpong_irl import MaxMarginGameIRL, MaxMarginStateIRL, RelativeEntropyIRL, reward_cosine
from pingpong_irl.irl import ShotSampler
from pingpong_irl.testing.toy import TOY_FEATURES, boltzmann_toy

from conftest import tolerated_fit_warnings

SCENARIO = {"cell_long_bh": 0.45, "cell_long_mid": 0.15, "cell_short_fh": -0.35, "cell_short_mid": -0.25,
            "edge_end": -0.25, "opp_distance": 0.4, "opp_motion": -0.15, "ball_speed": 0.03,
            "angle_elevation": -0.7, "elbow_distance": 0.15}


@pytest.fixture(scope="module")
def scenario():
    return boltzmann_toy(2000, weights=SCENARIO, beta=8.0, n_candidates=32, random_state=11)


@pytest.fixture(autouse=True)
def _small_fits_may_warn():
    """Small fits may say they are unreliable; a fit that did not converge fails the test."""
    with tolerated_fit_warnings():
        yield


def _cosine(scenario, est):
    return reward_cosine(scenario.weights, est.raw_weights_, est.feature_scale_["std"])


def test_re_with_sampled_alternatives_recovers_the_reward_direction(scenario):
    est = RelativeEntropyIRL(horizon=1, features=TOY_FEATURES, random_state=0).fit(scenario.strokes, "expert")
    assert _cosine(scenario, est) >= 0.9


def test_re_on_the_experts_own_candidates_recovers_it_almost_exactly(scenario):
    candidates = scenario.expert_candidates
    est = RelativeEntropyIRL(horizon=1, epsilon=0.0).fit_windows(candidates[:, 0], candidates[:, 1:],
                                                                 feature_names=TOY_FEATURES)
    std = RelativeEntropyIRL(horizon=1, features=TOY_FEATURES).fit(scenario.strokes, "expert").feature_scale_["std"]
    assert reward_cosine(scenario.weights, est.raw_weights_, std) >= 0.97


@pytest.mark.slow
def test_every_method_points_the_right_way(scenario):
    fits = {
        "re_sampled": RelativeEntropyIRL(horizon=1, features=TOY_FEATURES, random_state=0),
        "re_players": RelativeEntropyIRL(horizon=1, features=TOY_FEATURES, alternatives="players"),
        "mms": MaxMarginStateIRL(horizon=1, features=TOY_FEATURES),
        "mms_soft": MaxMarginStateIRL(horizon=1, features=TOY_FEATURES, variant="soft"),
        "mmg": MaxMarginGameIRL(horizon=1, features=TOY_FEATURES),
    }
    cosines = {name: _cosine(scenario, est.fit(scenario.strokes, "expert", ["novice"])) for name, est in fits.items()}
    assert min(cosines.values()) > 0.7, cosines
    assert cosines["re_sampled"] > cosines["re_players"], cosines


@pytest.mark.slow
def test_recovery_improves_with_more_strokes():
    small = boltzmann_toy(300, weights=SCENARIO, random_state=12)
    large = boltzmann_toy(3000, weights=SCENARIO, random_state=12)
    cos = [_cosine(toy, RelativeEntropyIRL(horizon=1, features=TOY_FEATURES, random_state=0).fit(toy.strokes,
                                                                                                  "expert"))
           for toy in (small, large)]
    assert cos[1] > cos[0]


@pytest.mark.slow
def test_the_ballistic_proposal_recovers_physically_consistent_shots():
    toy = boltzmann_toy(2000, weights=SCENARIO, flight="ballistic", random_state=13)
    est = RelativeEntropyIRL(horizon=1, features=TOY_FEATURES, alternatives=ShotSampler(elevation="ballistic"), random_state=0)
    assert _cosine(toy, est.fit(toy.strokes, "expert")) >= 0.85


def test_recovery_at_a_longer_horizon_keeps_the_direction(scenario):
    # A greedy expert fitted with H = 2: the later window strokes are its other greedy choices.
    est = RelativeEntropyIRL(horizon=2, features=TOY_FEATURES, alternatives=ShotSampler(n_alternatives=16), random_state=0)
    assert _cosine(scenario, est.fit(scenario.strokes, "expert")) >= 0.8
    assert np.isfinite(est.diagnostics_["log_likelihood"])


# --- on the simulator ------------------------------------------------------------------

SIMULATED = """
[simulation]
seed = 22

[[players]]
id = "attacker"
handedness = "right"
horizon = 1
rationality = 8.0
execution_noise = 0.04
max_speed = 24.0
weights = { cell_long_bh = 0.8, cell_long_fh = 0.4, cell_short_mid = -0.5, opp_distance = 1.2, angle_elevation = -1.0, ball_speed = 0.05, won = 3.0, lost = -3.0 }

[[players]]
id = "feeder"
horizon = 1
rationality = 0.0
execution_noise = 0.06

[[matches]]
players = ["attacker", "feeder"]
rallies = 900
"""


@pytest.fixture(scope="module")
def simulated():
    import tomllib

    from pingpong_irl.sim import parse_scenario, simulate

    return simulate(parse_scenario(tomllib.loads(SIMULATED)), n_jobs=2)


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="measured on the current simulator (set-ups pay): the ballistic fit gives 0.899, "
                   "with smash +0.68 per std although the truth has none (0.968 without the smash feature); "
                   "docs/rewards.md, what remains unmet")
def test_re_sampled_recovers_a_simulated_players_reward(simulated):
    # Measured (seeds 22, 23, 24, 25; about 1,850 attacker strokes, 1,370–1,470 of them not
    # serves; serves left out): the ballistic proposal 0.96, 0.98, 0.93, 0.93 (with serves
    # competing against direct shots 0.74, 0.65, 0.70, 0.68); the default uniform proposal
    # 0.85, 0.87, 0.84, 0.86. The random feeder's shots cover the action space, so the
    # outcomes of the ballistic proposal's shots are regressed from shots like them; against
    # skilled opponents (simulator/paper.toml, styles.toml) the uniform proposal does better.
    # RE against the random feeder's windows 0.68 (seed 22), MMS 0.46, MMS soft 0.40, MMG 0.60.
    truth = simulated.truth["players"]["attacker"]["weights"]
    strokes = simulated.strokes
    assert (strokes["hitter"] == "attacker").sum() <= 2000
    est = RelativeEntropyIRL(horizon=1, alternatives=ShotSampler(elevation="ballistic"), random_state=0).fit(strokes, "attacker")
    assert est.diagnostics_["alternatives"]["flight_model_check"]["median_landing_error_m"] < 0.01
    assert reward_cosine(truth, est.raw_weights_, est.feature_scale_["std"]) >= 0.9
    default = RelativeEntropyIRL(horizon=1, random_state=0).fit(strokes, "attacker")
    assert reward_cosine(truth, default.raw_weights_, default.feature_scale_["std"]) >= 0.8
    players = RelativeEntropyIRL(horizon=1, alternatives="players").fit(strokes, "attacker")
    assert reward_cosine(truth, players.raw_weights_, players.feature_scale_["std"]) < reward_cosine(
        truth, est.raw_weights_, est.feature_scale_["std"])

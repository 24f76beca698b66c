"""The estimators' objectives on tiny hand-made windows whose optimum is known in closed form.

Every fit here uses ``standardise=False``, so weights are in the windows' own units and
the expected values below follow from the formulas alone.
"""

import math
import warnings
from functools import partial

import numpy as np
import pytest

from pingpong_irl.errors import FitError
from pingpong_irl.irl import MaxMarginGameIRL, MaxMarginStateIRL, RelativeEntropyIRL, hoeffding_epsilon

from conftest import tolerated_fit_warnings

SOURCE_MMS = partial(MaxMarginStateIRL, alternatives="players", variant="source")
SOFT_MMS = partial(MaxMarginStateIRL, alternatives="players", variant="soft")
PLAYERS_MMG = partial(MaxMarginGameIRL, alternatives="players")


@pytest.fixture(autouse=True)
def _small_fits_may_warn():
    """Small fits may say they are unreliable; a fit that did not converge fails the test."""
    with tolerated_fit_warnings():
        yield


# --- MMS ------------------------------------------------------------------------------

EXPERT = np.array([[1.0, 0.0], [0.0, 2.0]])
EXPERT_STATES = np.array([[0.0], [10.0]])
BASELINE = np.array([[0.0, 0.0], [1.0, 1.0], [3.0, 3.0]])
BASELINE_STATES = np.array([[0.1], [9.0], [12.0]])


def test_mms_source_maximiser_is_the_mean_difference_over_two_lambda():
    # k = 1: expert 0 ↔ baseline 0 (distance 0.1), expert 1 ↔ baseline 1 (distance 1).
    # differences (1, 0) and (−1, 1): mean (0, 0.5); λ = 0.5 → w = (0, 0.5), objective 0.25 − 0.125.
    mms = SOURCE_MMS(lam=0.5, standardise=False).fit_windows(EXPERT, BASELINE, EXPERT_STATES,
                                                                    BASELINE_STATES)
    np.testing.assert_allclose(mms.weights_.to_numpy(), [0.0, 0.5], atol=1e-12)
    assert mms.diagnostics_["objective"] == pytest.approx(0.125)
    assert mms.diagnostics_["mean_neighbour_distance"] == pytest.approx(0.55)


def test_mms_source_with_two_neighbours_averages_them():
    # expert 0 ↔ baselines 0, 1: mean (0.5, 0.5), difference (0.5, −0.5);
    # expert 1 ↔ baselines 1, 2: mean (2, 2), difference (−2, 0); mean (−0.75, −0.25); λ = 1.
    mms = SOURCE_MMS(k_neighbors=2, lam=1.0, standardise=False).fit_windows(
        EXPERT, BASELINE, EXPERT_STATES, BASELINE_STATES)
    np.testing.assert_allclose(mms.weights_.to_numpy(), [-0.375, -0.125], atol=1e-12)


def test_mms_source_optimum_beats_every_perturbation_of_the_stated_objective():
    rng = np.random.default_rng(0)
    expert, baseline = rng.normal(size=(30, 3)), rng.normal(size=(40, 3))
    e_states, b_states = rng.normal(size=(30, 2)), rng.normal(size=(40, 2))
    lam = 0.7
    mms = SOURCE_MMS(lam=lam, standardise=False).fit_windows(expert, baseline, e_states, b_states)
    nearest = np.argmin(((e_states[:, None, :] - b_states[None, :, :]) ** 2).sum(-1), axis=1)
    differences = expert - baseline[nearest]

    def objective(w):
        return np.mean(differences @ w) - lam * w @ w

    w = mms.weights_.to_numpy()
    for step in rng.normal(scale=0.05, size=(50, 3)):
        assert objective(w) >= objective(w + step)


def test_mms_soft_margin_with_one_short_difference_points_along_it():
    # One difference d = (0.3, 0.4) with ‖d‖ = 0.5 < 1: the hinge 1 − w·d is least at w = d/‖d‖.
    mms = SOFT_MMS(standardise=False).fit_windows(
        [[0.3, 0.4]], [[0.0, 0.0]], [[0.0]], [[0.0]])
    np.testing.assert_allclose(mms.weights_.to_numpy(), [0.6, 0.8], atol=1e-6)
    assert mms.diagnostics_["objective"] == pytest.approx(0.5, abs=1e-6)


# --- MMG ------------------------------------------------------------------------------

def test_mmg_with_two_orthogonal_margins_splits_the_angle():
    # μ_E = (1, 1); players a (0, 1) and b (1, 0): differences (1, 0), (0, 1) → w = (1, 1)/√2, t = 1/√2;
    # reported t·w = (0.5, 0.5).
    mmg = PLAYERS_MMG(standardise=False).fit_game_values([[1.0, 1.0]], [[0.0, 1.0], [1.0, 0.0]],
                                                          baseline_players=["a", "b"])
    np.testing.assert_allclose(mmg.weights_.to_numpy(), [0.5, 0.5], atol=1e-6)
    assert mmg.diagnostics_["margin"] == pytest.approx(1 / math.sqrt(2), abs=1e-6)
    assert mmg.diagnostics_["groups"] == "players"


def test_mmg_with_one_baseline_player_uses_bootstrap_groups_of_its_rallies():
    # Identical rallies: every bootstrap group has μ = (0, 1), the difference is (1, −1), w = (1, −1)/√2,
    # t = √2, so t·w = (1, −1).
    mmg = PLAYERS_MMG(standardise=False, n_groups=7, random_state=0).fit_game_values(
        [[1.0, 0.0], [1.0, 0.0]], [[0.0, 1.0]] * 3)
    np.testing.assert_allclose(mmg.weights_.to_numpy(), [1.0, -1.0], atol=1e-6)
    assert mmg.diagnostics_["n_groups"] == 7
    assert mmg.diagnostics_["margin"] == pytest.approx(math.sqrt(2), abs=1e-6)


def test_mmg_without_a_separating_reward_warns_and_gives_zero_weights():
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        mmg = PLAYERS_MMG(standardise=False).fit_game_values([[0.0, 0.0]], [[1.0, 0.0], [-1.0, 0.0]],
                                                              baseline_players=["a", "b"])
    assert any("margin" in str(w.message) for w in caught)
    assert np.abs(mmg.weights_.to_numpy()).max() == 0.0


# --- RE ---------------------------------------------------------------------------------

def test_re_players_with_zero_epsilon_reweights_the_baseline_to_the_expert_mean():
    # Baseline {0, 1}, expert mean 0.75: P(1) = e^θ/(1 + e^θ) = 0.75 → θ = ln 3.
    re = RelativeEntropyIRL(alternatives="players", epsilon=0.0, standardise=False).fit_windows(
        [[1.0], [1.0], [1.0], [0.0]], [[0.0], [1.0]])
    assert re.weights_.iloc[0] == pytest.approx(math.log(3.0), abs=1e-5)


@pytest.mark.parametrize("epsilon, expected", [(0.1, math.log(0.65 / 0.35)), (0.3, 0.0)])
def test_re_epsilon_stops_the_match_at_the_edge_of_the_tolerance(epsilon, expected):
    # |E_P − 0.75| ≤ ε: E_P = 0.75 − ε when that is above the baseline's 0.5, else θ = 0.
    re = RelativeEntropyIRL(alternatives="players", epsilon=epsilon, standardise=False).fit_windows(
        [[1.0], [1.0], [1.0], [0.0]], [[0.0], [1.0]])
    assert re.weights_.iloc[0] == pytest.approx(expected, abs=1e-5)


def test_re_importance_weights_enter_the_partition_function():
    # w = (3, 1) on {0, 1}, expert mean 0.5: e^θ/(3 + e^θ) = 0.5 → θ = ln 3.
    re = RelativeEntropyIRL(alternatives="players", epsilon=0.0, standardise=False).fit_windows(
        [[1.0], [0.0]], [[0.0], [1.0]], importance_weights=[3.0, 1.0])
    assert re.weights_.iloc[0] == pytest.approx(math.log(3.0), abs=1e-5)
    assert re.diagnostics_["ess_importance"] == pytest.approx(1 / (0.75**2 + 0.25**2))


def test_re_players_zero_epsilon_matches_feature_expectations_in_several_dimensions():
    rng = np.random.default_rng(1)
    baseline = rng.normal(size=(200, 3))
    expert = rng.normal(loc=[0.3, -0.2, 0.1], size=(100, 3))
    re = RelativeEntropyIRL(alternatives="players", epsilon=0.0).fit_windows(expert, baseline)
    scores = baseline @ re.raw_weights_.to_numpy()
    p = np.exp(scores - scores.max())
    p /= p.sum()
    np.testing.assert_allclose(p @ baseline, expert.mean(axis=0), atol=1e-5)
    assert re.diagnostics_["gradient_norm"] < 1e-5


def test_re_sampled_with_zero_epsilon_is_the_conditional_logit_maximum():
    # Four sets {observed, alternative}; the observed has feature 1 in three of them → σ(θ) = 3/4.
    re = RelativeEntropyIRL(epsilon=0.0, standardise=False).fit_windows(
        [[1.0], [1.0], [1.0], [0.0]], [[[0.0]], [[0.0]], [[0.0]], [[1.0]]])
    assert re.weights_.iloc[0] == pytest.approx(math.log(3.0), abs=1e-5)
    expected = 0.75 * math.log(0.75) + 0.25 * math.log(0.25)
    assert re.diagnostics_["log_likelihood"] == pytest.approx(expected, abs=1e-8)
    assert re.diagnostics_["dual_value"] == pytest.approx(expected, abs=1e-8)  # no tolerance to subtract


def test_re_sampled_leaves_out_unusable_alternatives():
    # Set 0 offers {1, 0, 5 (unusable)}; without the mask the 5 would dominate.
    expert, alternatives = [[1.0], [0.0]], [[[0.0], [5.0]], [[1.0], [1.0]]]
    masked = RelativeEntropyIRL(epsilon=0.0, standardise=False).fit_windows(
        expert, alternatives, valid=[[True, False], [True, True]])
    # Likelihood: σ(θ) · (1/(1 + 2e^θ)) is largest at e^θ = 1/√2.
    assert masked.weights_.iloc[0] == pytest.approx(math.log(1 / math.sqrt(2)), abs=1e-5)


def test_hoeffding_epsilon_is_range_times_root_log_over_2n():
    assert hoeffding_epsilon(np.array([2.0]), 200, 0.05)[0] == pytest.approx(2 * math.sqrt(math.log(40) / 400))


def test_re_sampled_epsilon_uses_the_root_mean_square_of_the_set_ranges():
    # Set ranges 1 and 3 → √((1 + 9)/2) = √5 in place of (b − a); n = 2.
    re = RelativeEntropyIRL(delta=0.1, standardise=False).fit_windows(
        [[0.0], [3.0]], [[[1.0]], [[0.0]]])
    expected = math.sqrt(5) * math.sqrt(math.log(2 / 0.1) / 4)
    assert re.diagnostics_["epsilon"][0] == pytest.approx(expected)


def test_re_players_epsilon_uses_the_range_over_expert_and_baseline_windows():
    re = RelativeEntropyIRL(alternatives="players", delta=0.1, standardise=False).fit_windows(
        [[0.0], [1.0]], [[-1.0], [2.0]])
    assert re.diagnostics_["epsilon"][0] == pytest.approx(3 * math.sqrt(math.log(20) / 4))


def test_re_sampled_needs_one_set_of_alternatives_per_expert_window():
    with pytest.raises(FitError, match="one set of alternatives"):
        RelativeEntropyIRL().fit_windows([[0.0], [1.0]], [[[1.0]]])


def test_re_objectives_stay_finite_where_plain_exponentials_overflow():
    from pingpong_irl.irl.problems import ChoiceProblem, PlayersProblem

    rng = np.random.default_rng(0)
    theta = np.array([900.0, -700.0])  # e^(θ·F) overflows float64 for |θ·F| > 709
    options = rng.normal(0.0, 1.0, (5, 6, 2))
    choice = ChoiceProblem(options[:, :1], np.zeros((5, 1)), options, np.zeros((5, 6)), np.arange(5))
    value, gradient = choice.objective(theta)
    assert np.isfinite(value) and np.all(np.isfinite(gradient)) and np.all(np.isfinite(choice.per_set(theta)))
    samples = PlayersProblem(rng.normal(0.0, 1.0, (4, 2)), rng.normal(0.0, 1.0, (50, 2)), np.ones(50), np.arange(4),
                             np.arange(50))
    value, gradient = samples.objective(theta)
    assert np.isfinite(value) and np.all(np.isfinite(gradient))

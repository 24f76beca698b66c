"""The estimators as users meet them: scikit-learn's rules, reported weights, edge cases, solvers, bootstrap."""


import numpy as np
import pandas as pd
import pytest
from sklearn.base import clone
from sklearn.exceptions import NotFittedError

from pingpong_irl import (
    CELL_FEATURES,
    FitWarning,
    MaxMarginGameIRL,
    MaxMarginStateIRL,
    RelativeEntropyIRL,
    compute_features,
    window_means,
    window_members,
)
from pingpong_irl.errors import FitError, ParameterError
from pingpong_irl.irl import ShotSampler
from pingpong_irl.testing.toy import TOY_FEATURES, boltzmann_toy

from conftest import tolerated_fit_warnings

FAST_RE = dict(alternatives=ShotSampler(n_alternatives=8), random_state=0)
FAST_SAMPLED = dict(alternatives=ShotSampler(n_alternatives=6, n_aims=4), random_state=0)
ESTIMATORS = {
    "mmg": lambda **kw: MaxMarginGameIRL(alternatives="players", **kw),
    "mms": lambda **kw: MaxMarginStateIRL(alternatives="players", variant="source", **kw),
    "mms_soft": lambda **kw: MaxMarginStateIRL(alternatives="players", variant="soft", **kw),
    "mmg_sampled": lambda **kw: MaxMarginGameIRL(**FAST_SAMPLED, **kw),
    "mms_sampled": lambda **kw: MaxMarginStateIRL(**FAST_SAMPLED, **kw),
    "re_sampled": lambda **kw: RelativeEntropyIRL(**FAST_RE, **kw),
    "re_players": lambda **kw: RelativeEntropyIRL(alternatives="players", **kw),
}


@pytest.fixture(scope="module")
def toy():
    return boltzmann_toy(300, random_state=5, rally_length=6)


@pytest.fixture(autouse=True)
def _small_fits_may_warn():
    """Small fits may say they are unreliable; a fit that did not converge fails the test."""
    with tolerated_fit_warnings():
        yield


def _fit(name, strokes, experts="expert", baseline=None, **kw):
    return ESTIMATORS[name](**{"horizon": 2, "features": TOY_FEATURES, **kw}).fit(strokes, experts, baseline)


# --- scikit-learn's rules ------------------------------------------------------------

@pytest.mark.parametrize("name", ESTIMATORS)
def test_parameters_round_trip_through_get_params_set_params_and_clone(name):
    est = ESTIMATORS[name](horizon=2)
    params = est.get_params()
    assert params["horizon"] == 2
    twin = clone(est).set_params(horizon=1, bootstrap=3)
    assert twin.get_params()["horizon"] == 1 and est.get_params() == params


def test_init_stores_parameters_untouched_and_fit_checks_them(toy):
    est = MaxMarginStateIRL(variant="nonsense", k_neighbors=-1)
    assert est.variant == "nonsense" and est.k_neighbors == -1
    with pytest.raises(ParameterError, match="variant"):
        est.fit(toy.strokes, "expert")


@pytest.mark.parametrize("name", ESTIMATORS)
def test_fit_returns_self_with_fitted_attributes(name, toy):
    est = ESTIMATORS[name](horizon=2, features=TOY_FEATURES)
    assert est.fit(toy.strokes, "expert") is est
    assert isinstance(est.weights_, pd.Series) and list(est.weights_.index) == list(est.feature_names_in_)
    assert est.n_features_in_ == len(TOY_FEATURES)
    assert est.experts_ == ("expert",) and est.baseline_ == ("novice",)
    for key in ("solver", "status", "iterations", "objective", "gradient_norm", "ess", "n_windows", "time_s",
                "warnings"):
        assert key in est.diagnostics_, key


@pytest.mark.parametrize("name", ESTIMATORS)
def test_methods_that_need_a_fit_say_so(name, toy):
    est = ESTIMATORS[name]()
    with pytest.raises(NotFittedError):
        est.reward(toy.strokes)
    with pytest.raises(NotFittedError):
        est.summary()


# --- reported weights ------------------------------------------------------------------

def test_raw_weights_are_per_std_weights_over_the_std_and_cells_are_centred(toy):
    est = _fit("re_sampled", toy.strokes)
    std = est.feature_scale_["std"]
    np.testing.assert_allclose(est.raw_weights_, est.weights_ / std)
    assert est.raw_weights_[list(CELL_FEATURES)].sum() == pytest.approx(0.0, abs=1e-12)
    strokes = toy.strokes
    # Sampled alternatives fit every stroke but the serves (stroke_index 0): the scale is theirs.
    used = (strokes["hitter"].isin(["expert", "novice"]) & (strokes["stroke_index"] > 0)).to_numpy()
    windows = window_means(compute_features(strokes).values[list(TOY_FEATURES)].to_numpy(),
                           window_members(strokes, 2))[used]
    np.testing.assert_allclose(est.feature_scale_["mean"], windows.mean(axis=0))
    np.testing.assert_allclose(std, windows.std(axis=0))


def test_reward_is_the_window_average_of_the_raw_reward(toy):
    est = _fit("mms", toy.strokes)
    strokes = toy.strokes
    values = compute_features(strokes).values[list(TOY_FEATURES)].to_numpy()
    members = window_members(strokes, 2)
    per_stroke = values @ est.raw_weights_.to_numpy()
    expected = np.array([per_stroke[m[m >= 0]].mean() for m in members])
    np.testing.assert_allclose(est.reward(strokes).to_numpy(), expected)


def test_the_result_dictionary_has_the_documented_shape(toy):
    est = _fit("mmg", toy.strokes, bootstrap=4, random_state=1)
    out = est.result_.to_dict()
    assert {"method", "horizon", "experts", "baseline", "weights", "feature_scale", "diagnostics"} <= set(out)
    assert out["method"] == "mmg" and out["horizon"] == 2 and out["experts"] == ["expert"]
    entry = out["weights"]["opp_distance"]
    assert set(entry) == {"per_std", "raw", "ci", "uncertain"} and len(entry["ci"]) == 2
    assert set(out["feature_scale"]["opp_distance"]) == {"mean", "std"}
    assert "opp_distance" in est.summary() and "MMG" in est.summary()


# --- edge cases ------------------------------------------------------------------------

def test_a_constant_feature_is_left_out_with_a_warning(toy):
    # Every toy shot lands: 'lost' is 0 throughout.
    with pytest.warns(FitWarning, match="'lost' is constant"):
        est = MaxMarginStateIRL(horizon=1).fit(toy.strokes, "expert")
    assert "lost" not in est.weights_.index and "won" in est.weights_.index
    assert any("lost" in w for w in est.diagnostics_["warnings"])


def test_unavailable_features_are_left_out_and_a_requested_one_is_warned_about(toy):
    strokes = toy.strokes.drop(columns=["receiver_vy", "receiver_vx"])
    est = MaxMarginStateIRL(horizon=1).fit(strokes, "expert")
    assert "opp_motion" not in est.weights_.index and "opp_motion" in est.diagnostics_["unavailable"]
    with pytest.warns(FitWarning, match="'opp_motion' is not available"):
        est = MaxMarginStateIRL(horizon=1, features=["opp_motion", "opp_distance"]).fit(strokes, "expert")
    assert list(est.weights_.index) == ["opp_distance"]


@pytest.mark.parametrize("name", ["mmg", "mms", "mms_soft", "re_players"])
def test_no_baseline_strokes_is_an_error(name, toy):
    with pytest.raises(FitError, match="baseline"):
        _fit(name, toy.strokes, baseline=[])


def test_re_sampled_needs_no_baseline_players(toy):
    only_expert = _fit("re_sampled", toy.strokes, baseline=[])
    assert only_expert.baseline_ == () and np.isfinite(only_expert.weights_).all()


@pytest.mark.parametrize("bad, match", [(["nobody"], "nobody"), ("", "no player id")])
def test_unknown_or_missing_experts_are_errors(bad, match, toy):
    with pytest.raises(FitError, match=match):
        _fit("mms", toy.strokes, experts=bad)


def test_an_expert_in_the_baseline_is_an_error(toy):
    with pytest.raises(FitError, match="also an expert"):
        _fit("mms", toy.strokes, baseline=["expert", "novice"])


def test_too_few_strokes_for_the_horizon_is_an_error():
    strokes = boltzmann_toy(150, rally_length=2, random_state=0).strokes  # one shot each per rally
    with pytest.raises(FitError, match="horizon 2"):
        MaxMarginStateIRL(horizon=2).fit(strokes, "expert")
    MaxMarginStateIRL(horizon=1).fit(strokes, "expert")


def _twins(strokes):
    """The toy's rallies again as a second match in which 'twin' plays exactly what 'expert' played."""
    copy = strokes.copy()
    copy["match_id"] = "copy"
    for column in ("hitter", "receiver", "rally_winner"):
        copy[column] = copy[column].astype(str).replace({"expert": "twin", "novice": "novice_copy"})
    return pd.concat([strokes, copy], ignore_index=True)


@pytest.mark.parametrize("name, baseline, match", [
    ("mms", ["twin"], "do not differ"), ("re_players", ["twin"], "do not differ"),
    ("mmg", ["twin"], "do not differ"),
    ("mmg", ["twin", "novice"], "margin"),  # one baseline player equals the experts: no separating reward
])
def test_experts_identical_to_the_baseline_give_near_zero_weights_and_a_warning(name, baseline, match, toy):
    strokes = _twins(toy.strokes)
    with pytest.warns(FitWarning, match=match):
        est = ESTIMATORS[name](horizon=1, features=TOY_FEATURES).fit(strokes, "expert", baseline)
    genuine = ESTIMATORS[name](horizon=1, features=TOY_FEATURES).fit(toy.strokes, "expert", ["novice"])
    assert np.linalg.norm(est.weights_) < 0.1 * np.linalg.norm(genuine.weights_)


def test_re_sampled_with_an_expert_who_plays_at_random_warns_of_zero_weights():
    toy = boltzmann_toy(300, beta=0.0, random_state=2)
    with pytest.warns(FitWarning, match="every weight is 0"):
        est = RelativeEntropyIRL(horizon=1, features=TOY_FEATURES, **FAST_RE).fit(toy.strokes, "expert")
    assert np.abs(est.weights_).max() < 0.05


# --- solvers -----------------------------------------------------------------------------

def test_a_fit_that_did_not_converge_says_so_in_every_output(toy):
    est = RelativeEntropyIRL(horizon=1, max_iter=1, features=TOY_FEATURES, random_state=0)
    with pytest.warns(FitWarning, match="stopped before converging"):
        est.fit(toy.strokes, "expert")
    result = est.result_.to_dict()
    assert result["diagnostics"]["converged"] is False
    assert any("stopped before converging" in w for w in result["diagnostics"]["warnings"])  # the JSON
    assert "NOT CONVERGED" in est.summary() and "warning: RE: L-BFGS-B stopped before converging" in est.summary()
    assert np.all(np.isfinite(est.weights_))  # never NaN weights, converged or not


def test_a_failing_first_solver_falls_back_to_the_next(toy):
    est = _fit("mms_soft", toy.strokes, solvers=("NOT_A_SOLVER", "SCS"))
    assert est.diagnostics_["solver"] == "SCS" and est.diagnostics_["status"].startswith("optimal")
    reference = _fit("mms_soft", toy.strokes)
    np.testing.assert_allclose(est.weights_, reference.weights_, atol=1e-3)


def test_when_every_solver_fails_the_error_is_one_sentence(toy):
    with pytest.raises(FitError, match="no solver found an optimum") as info:
        _fit("mmg", toy.strokes, solvers=("OSQP", "NOT_A_SOLVER"))
    assert "\n" not in str(info.value) and "OSQP" in str(info.value)


# --- bootstrap -----------------------------------------------------------------------------

def test_bootstrap_intervals_are_reproducible_and_independent_of_n_jobs(toy):
    one = _fit("re_players", toy.strokes, bootstrap=6, random_state=3, n_jobs=1)
    two = _fit("re_players", toy.strokes, bootstrap=6, random_state=3, n_jobs=2)
    pd.testing.assert_frame_equal(one.ci_, two.ci_)
    assert (one.ci_["low"] <= one.ci_["high"]).all() and one.diagnostics_["bootstrap"] == 6
    other = _fit("re_players", toy.strokes, bootstrap=6, random_state=4)
    assert not one.ci_.equals(other.ci_)


def test_bootstrap_resamples_whole_rallies(toy):
    from pingpong_irl.irl.bootstrap import resample_groups

    a, b = resample_groups([np.array([0, 0, 1, 2]), np.array([2, 1, 1])], np.random.default_rng(0))
    labels_a, labels_b = np.array([0, 0, 1, 2])[a], np.array([2, 1, 1])[b]
    for label in (0, 1, 2):
        count = np.sum(labels_a == label) / 2 if label == 0 else np.sum(labels_a == label)
        assert count == np.sum(labels_b == label) / (2 if label == 1 else 1)


def test_without_bootstrap_there_are_no_intervals(toy):
    est = _fit("mms", toy.strokes)
    assert est.ci_ is None and est.result_.to_dict()["weights"]["edge_side"]["ci"] is None


# --- RE held-out likelihood ------------------------------------------------------------------

def test_held_out_log_likelihood_beats_a_reward_that_knows_nothing(toy):
    est = RelativeEntropyIRL(horizon=1, features=TOY_FEATURES, **FAST_RE).fit(toy.strokes, "expert")
    held_out = boltzmann_toy(300, random_state=99).strokes
    ll = est.log_likelihood(held_out)
    flat = est.log_likelihood(held_out, weights={name: 0.0 for name in TOY_FEATURES})  # the same choice sets
    assert ll > flat + 0.1
    per_stroke = est.log_likelihood(held_out, per_stroke=True)
    shots = ((held_out["hitter"] == "expert") & (held_out["stroke_index"] > 0)).sum()  # serves are not scored
    assert len(per_stroke) == shots == 225 and per_stroke.mean() == pytest.approx(ll)
    assert est.log_likelihood(held_out) == ll  # the same alternatives for the same seed
    assert est.log_likelihood(held_out, random_state=1) != ll
    assert est.log_likelihood(held_out, "novice") < ll


def test_log_likelihood_is_refused_where_the_method_defines_none(toy):
    est = _fit("re_players", toy.strokes)
    with pytest.raises(FitError, match="sampled alternatives"):
        est.log_likelihood(toy.strokes)


def test_a_greedy_player_is_not_made_to_look_far_sighted():
    # The toy expert chooses each shot greedily (H = 1). With its alternatives' later strokes
    # regressed over every player's (the random novice's among them), H = 2 looked 0.23 nats
    # per shot better; regressed over its own strokes, 0.14 nats worse.
    train, held = boltzmann_toy(1500, random_state=5).strokes, boltzmann_toy(800, random_state=6).strokes
    ll = {h: RelativeEntropyIRL(horizon=h, features=TOY_FEATURES, alternatives=ShotSampler(n_alternatives=16),
                                random_state=0).fit(train, "expert").log_likelihood(held, per_stroke=True,
                                                                                    random_state=1)
          for h in (1, 2)}
    assert ll[1].index.equals(ll[2].index)  # the same shots scored at every horizon
    assert ll[2].mean() < ll[1].mean() + 0.02


def test_the_rally_bootstrap_of_a_mean_resamples_whole_rallies():
    from pingpong_irl.irl.bootstrap import group_mean_interval

    rng = np.random.default_rng(0)
    values, groups = rng.normal(size=60), np.repeat(np.arange(12), 5)[rng.permutation(60)]
    mean, low, high = group_mean_interval(values, groups, 400, np.random.default_rng(1))
    counts = np.random.default_rng(1).multinomial(12, np.full(12, 1 / 12), size=400)
    means = [np.mean(np.concatenate([np.repeat(values[groups == g], c) for g, c in enumerate(row)]))
             for row in counts]  # the straightforward resample, one replicate at a time
    assert mean == pytest.approx(values.mean())
    assert (low, high) == pytest.approx(tuple(np.percentile(means, [2.5, 97.5])))
    assert group_mean_interval(np.ones(60), groups, 50, rng)[1:] == (1.0, 1.0)


def test_strokes_left_out_for_missing_features_are_reported_with_the_feature_to_blame(toy):
    strokes = toy.strokes.copy()
    expert = np.flatnonzero((strokes["hitter"] == "expert").to_numpy())
    strokes.loc[strokes.index[expert[: len(expert) // 2]], "vz"] = np.nan  # speed and elevation unknown there
    with pytest.warns(FitWarning, match=r"left out for missing feature values, most often 'ball_speed'"):
        MaxMarginStateIRL(horizon=1).fit(strokes, "expert", ["novice"])
    strokes.loc[strokes.index[expert[:-1]], "vz"] = np.nan
    with pytest.raises(FitError, match=r"1 usable stroke.*most often 'ball_speed'.*--features"):
        MaxMarginStateIRL(horizon=1).fit(strokes, "expert", ["novice"])

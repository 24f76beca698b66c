"""Sampled alternatives: the proposal, the outcome model, latent aims, choice sets and their hygiene."""

import math
import warnings

import numpy as np
import pytest
from scipy.stats import norm

from pingpong_irl import FitWarning, RelativeEntropyIRL, compute_features, window_members
from pingpong_irl.ballistics import integrate, topspin_vector
from pingpong_irl.errors import ParameterError
from pingpong_irl.features import CELL_FEATURES
from pingpong_irl.irl import ShotSampler
from pingpong_irl.irl.choice_sets import _normal_log_density, _truncated_normal, expected_windows
from pingpong_irl.irl.outcomes import _inside, _landed_share
from pingpong_irl.irl.shots import serves
from pingpong_irl.strokes import validate_strokes
from pingpong_irl.table import BALL_RADIUS, HALF_LENGTH, HALF_WIDTH, NET_HEIGHT
from pingpong_irl.testing.toy import TOY_FEATURES, boltzmann_toy


@pytest.fixture(scope="module")
def ballistic_toy():
    return boltzmann_toy(400, random_state=3, flight="ballistic")


@pytest.fixture(scope="module")
def fitted(ballistic_toy):
    """A sampler fitted on the ballistic toy's non-serve strokes (experts' continuation over the expert)."""
    strokes = validate_strokes(ballistic_toy.strokes)
    names = list(TOY_FEATURES) + ["won", "lost"]
    values = compute_features(strokes).values[names].to_numpy(dtype=float)
    members = window_members(strokes, 2)
    rows = np.flatnonzero(~serves(strokes))
    expert = rows[strokes["hitter"].to_numpy()[rows] == "expert"]
    sampler = ShotSampler(n_alternatives=12, n_aims=6).fit(strokes, values, members, rows, expert, 2, 0)
    return strokes, sampler, names, expert


def test_proposal_aims_lie_on_the_receivers_half_and_speeds_within_the_drawn_range(fitted):
    strokes, sampler, _, expert = fitted
    shots = sampler.shots_of(strokes)
    drawn = sampler.proposal_.sample(shots, expert, 50, np.random.default_rng(0))
    assert (drawn.aim_x >= 0).all() and (drawn.aim_x <= HALF_LENGTH).all()
    assert (np.abs(drawn.aim_y) <= HALF_WIDTH).all()
    low = sampler.proposal_.speed_range_[0]
    top = sampler.proposal_.top_speed(shots, expert)
    assert (drawn.speed >= low).all() and (drawn.speed <= top[:, None] + 1e-9).all()


def test_ballistic_alternatives_fly_to_their_aims_over_the_net(fitted):
    strokes, sampler, _, expert = fitted
    shots = sampler.shots_of(strokes)
    drawn = sampler.proposal_.sample(shots, expert[:20], 10, np.random.default_rng(1))
    ok = drawn.valid.ravel()
    v = drawn.velocity.reshape(-1, 3)[ok]
    hit = np.repeat(shots.hit[expert[:20]], 10, axis=0)[ok]
    _, p, pv = integrate(hit, v, topspin_vector(v[:, :2], np.zeros(len(v))), 1.5, dt=2e-4)
    down = np.argmax((p[..., 2] < BALL_RADIUS) & (pv[..., 2] < 0), axis=0)
    landed = p[down, np.arange(len(v)), :2]
    aim = np.stack([drawn.aim_x.ravel()[ok], drawn.aim_y.ravel()[ok]], -1)
    # The toy's strokes carry no spin, so the proposal's launches have none: the flight lands at the aim
    # within the launch table's interpolation accuracy (see tests/test_ballistics.py).
    assert np.median(np.linalg.norm(landed - aim, axis=-1)) < 0.01
    # Alternatives into the net stay candidates (their risk is the outcome model's); the clearance they carry
    # is the flight's height over the net.
    at_net = np.argmax(p[..., 0] >= 0, axis=0)
    height = p[at_net, np.arange(len(v)), 2] - BALL_RADIUS - NET_HEIGHT
    assert np.median(np.abs(height - drawn.net_clearance[drawn.valid])) < 0.01


def test_truncated_normal_draws_stay_inside_and_their_density_integrates_to_one():
    rng = np.random.default_rng(2)
    mean, std = np.array([0.1, 1.3]), np.array([0.2, 0.5])
    x, log_density = _truncated_normal(rng, mean, std, 0.0, HALF_LENGTH, 5000)
    assert (x >= 0).all() and (x <= HALF_LENGTH).all()
    grid = np.linspace(0.0, HALF_LENGTH, 20001)
    density = np.exp(_normal_log_density(np.broadcast_to(grid, (2, len(grid))), mean, std, 0.0, HALF_LENGTH))
    assert np.trapezoid(density, grid, axis=1) == pytest.approx([1.0, 1.0], abs=1e-6)
    # The draws follow that density: their mean is the truncated normal's (scipy's formula).
    from scipy.stats import truncnorm

    expected = [truncnorm.mean((0 - m) / s, (HALF_LENGTH - m) / s, loc=m, scale=s)
                for m, s in zip(mean, std, strict=True)]
    assert x.mean(axis=1) == pytest.approx(expected, abs=0.01)
    assert np.isneginf(_normal_log_density(np.array([[-0.1], [2.0]]), mean, std, 0.0, HALF_LENGTH)).all()


def test_an_aim_nearer_a_line_fails_more_often_as_a_normal_error_says():
    sigma = np.array([0.05])
    inside = _inside(np.array([0.7, 0.7]), np.array([0.0, HALF_WIDTH - 0.05]), sigma)
    assert inside[0] == pytest.approx(1.0, abs=1e-6)
    # At 5 cm from the side line with σ = 5 cm, the side line alone takes 1 − Φ(1) of the balls.
    assert inside[1] == pytest.approx(norm.cdf(1.0) * (norm.cdf((HALF_LENGTH - 0.7) / 0.05) - norm.cdf(-0.7 / 0.05)),
                                      abs=1e-9)


@pytest.mark.parametrize("rate", [0.0, 0.1, 0.3, 0.6])
def test_the_landed_share_makes_the_rate_add_up_with_failed_aims_failing_half_the_time(rate):
    m = _landed_share(np.array(rate))
    assert rate * 0.5 + (1 - rate) * m == pytest.approx(rate)


def test_outcomes_are_probabilities_and_cells_and_lost_sum_to_one_on_every_candidate(fitted):
    strokes, sampler, names, expert = fitted
    shots = sampler.shots_of(strokes)
    drawn = sampler.proposal_.sample(shots, expert, 20, np.random.default_rng(4))
    won, lost = sampler.outcomes_.predict(shots, expert, drawn)
    assert (won >= 0).all() and (lost >= 0).all() and (won + lost <= 1 + 1e-12).all()
    windows = expected_windows(shots, expert, drawn, names, sampler.outcomes_, sampler.continuation_)
    total = windows[..., [names.index(c) for c in CELL_FEATURES]].sum(axis=-1) + windows[..., names.index("lost")]
    assert total[drawn.valid] == pytest.approx(1.0, abs=1e-9)


def test_a_strokes_outcome_estimate_never_learns_from_its_own_rallies():
    # Winners only in the rallies of fold 0 (rally codes 0, 3, 6, ... with three folds): predictions for those
    # strokes come from models trained on folds 1 and 2, where nothing wins.
    toy = boltzmann_toy(600, random_state=8)
    strokes = validate_strokes(toy.strokes)
    from pingpong_irl.strokes import rally_codes

    fold0 = rally_codes(strokes) % 3 == 0
    last = strokes["stroke_index"].to_numpy() == strokes.groupby("rally_id")["stroke_index"].transform("max")
    outcome = np.where(last & fold0, "winner", "in")
    strokes = validate_strokes(strokes.assign(outcome=outcome))
    names = list(TOY_FEATURES)
    values = compute_features(strokes).values[names].to_numpy(dtype=float)
    rows = np.flatnonzero(~serves(strokes))
    sampler = ShotSampler(n_alternatives=4, n_aims=0).fit(strokes, values, window_members(strokes, 1), rows, rows,
                                                         1, 0)
    shots = sampler.shots_of(strokes)
    drawn = sampler.proposal_.sample(shots, rows, 4, np.random.default_rng(0))
    won, _ = sampler.outcomes_.predict(shots, rows, drawn)
    in_fold0 = fold0[rows]
    assert won[in_fold0].max() < 0.05 < won[~in_fold0].mean()


def test_latent_aims_gather_around_where_the_ball_came_down(fitted):
    strokes, sampler, names, expert = fitted
    sets = sampler.choice_sets(strokes, expert[:50], names, np.random.default_rng(5))
    shots = sampler.shots_of(strokes)
    landing = shots.landing[sets.rows]
    present = np.isfinite(sets.chosen_log_weight)
    assert present.sum(axis=1).min() >= 1 and (present.sum(axis=1) <= 6).all()
    # The chosen set's edge_end is L − aim_x of aims near the landing (the toy has no failures: σ is small).
    edge_end = np.where(present, sets.chosen[..., names.index("edge_end")], np.nan)
    assert np.nanmean(np.abs(np.nanmean(edge_end, axis=1) - (HALF_LENGTH - landing[:, 0]))) < 0.05


def test_a_failed_ball_whose_landing_is_unknown_counts_as_the_chance_of_failing():
    toy = boltzmann_toy(300, random_state=9)
    strokes = validate_strokes(toy.strokes).copy()
    failed = (strokes["hitter"] == "expert").to_numpy() & (strokes["stroke_index"].to_numpy() == 1)
    strokes.loc[failed, "outcome"] = "out"
    strokes.loc[failed, ["bounce_x", "bounce_y", "t_bounce"]] = np.nan
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FitWarning)
        est = RelativeEntropyIRL(horizon=1, features=list(TOY_FEATURES) + ["lost"], random_state=0,
                                 alternatives=ShotSampler(n_alternatives=8, n_aims=4)).fit(strokes, "expert")
    info = est.diagnostics_["alternatives"]
    assert info["failed_with_unknown_landing"] == int(failed.sum())
    assert not info["launches_trusted"]  # the uniform toy's elevations are independent of its bounces


def test_the_flight_model_check_trusts_consistent_launches_and_warns_about_the_others(ballistic_toy):
    consistent = RelativeEntropyIRL(horizon=1, features=TOY_FEATURES, random_state=0,
                                    alternatives=ShotSampler(n_alternatives=4, n_aims=2)).fit(ballistic_toy.strokes,
                                                                                               "expert")
    check = consistent.diagnostics_["alternatives"]["flight_model_check"]
    assert check["median_landing_error_m"] < 0.02 and consistent.diagnostics_["alternatives"]["launches_trusted"]
    independent = boltzmann_toy(300, random_state=4).strokes
    with pytest.warns(FitWarning, match="launches are not trusted"):
        RelativeEntropyIRL(horizon=1, features=TOY_FEATURES, random_state=0,
                           alternatives=ShotSampler(n_alternatives=4, n_aims=2)).fit(independent, "expert")


def test_serves_are_left_out_of_the_choice_sets_unless_asked_for(ballistic_toy):
    expert = (ballistic_toy.strokes["hitter"] == "expert").to_numpy()
    serving = int((expert & (ballistic_toy.strokes["stroke_index"].to_numpy() == 0)).sum())
    fits = {flag: RelativeEntropyIRL(horizon=1, features=TOY_FEATURES, random_state=0, alternatives=ShotSampler(
        n_alternatives=4, n_aims=2, include_serves=flag)).fit(ballistic_toy.strokes, "expert")
        for flag in (False, True)}
    assert fits[False].diagnostics_["serves_left_out"] == serving > 0
    assert fits[True].diagnostics_["serves_left_out"] == 0


@pytest.mark.parametrize("make, match", [
    (lambda: RelativeEntropyIRL(alternatives=ShotSampler(n_alternatives=0)), "n_alternatives"),
    (lambda: RelativeEntropyIRL(alternatives=ShotSampler(elevation="steep")), "elevation"),
    (lambda: RelativeEntropyIRL(epsilon="tight"), "epsilon"),
    (lambda: RelativeEntropyIRL(alternatives="random"), "alternatives"),
    (lambda: RelativeEntropyIRL(horizon=0), "horizon"),
])
def test_bad_parameters_are_refused_at_fit_with_their_name(make, match, ballistic_toy):
    est = make()  # stored as given, as scikit-learn's rules say
    with pytest.raises(ParameterError, match=match):
        est.fit(ballistic_toy.strokes, "expert")


def test_the_outcome_features_get_no_tolerance_and_the_style_features_hoeffdings(ballistic_toy):
    names = list(TOY_FEATURES) + ["won", "lost"]
    strokes = ballistic_toy.strokes.copy()
    strokes.loc[strokes.index[1::7], "outcome"] = "out"  # some failures, so that lost varies
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FitWarning)
        auto = RelativeEntropyIRL(horizon=1, features=names, random_state=0,
                                  alternatives=ShotSampler(n_alternatives=4, n_aims=2)).fit(strokes, "expert")
        both = RelativeEntropyIRL(horizon=1, features=names, random_state=0, epsilon="hoeffding",
                                  alternatives=ShotSampler(n_alternatives=4, n_aims=2)).fit(strokes, "expert")
    fitted = list(auto.feature_names_in_)
    eps_auto, eps_hoeffding = np.array(auto.diagnostics_["epsilon"]), np.array(both.diagnostics_["epsilon"])
    outcome = np.isin(fitted, ["won", "lost"])
    assert (eps_auto[outcome] == 0).all() and (eps_hoeffding[outcome] > 0).all()
    assert eps_auto[~outcome] == pytest.approx(eps_hoeffding[~outcome])
    assert math.isfinite(auto.diagnostics_["log_likelihood"])


def test_a_failed_ball_whose_landing_is_unknown_is_scored_at_its_recorded_launch():
    # Its aims lie anywhere on the receiver's half, but at the speed it was hit with, weighted by failing: scored at
    # any speed, a failed fast ball counted as a failed shot of any speed.
    from pingpong_irl.irl.choice_sets import SPEED_ERROR

    toy = boltzmann_toy(300, random_state=9)
    strokes = validate_strokes(toy.strokes).copy()
    failed = (strokes["hitter"] == "expert").to_numpy() & (strokes["stroke_index"].to_numpy() == 1)
    strokes.loc[failed, "outcome"] = "out"
    strokes.loc[failed, ["bounce_x", "bounce_y", "t_bounce"]] = np.nan
    names = ["ball_speed", "edge_end", "lost"]
    values = compute_features(strokes).values[names].to_numpy(dtype=float)
    rows = np.flatnonzero(~serves(strokes))
    expert = rows[strokes["hitter"].to_numpy()[rows] == "expert"]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FitWarning)
        sampler = ShotSampler(n_alternatives=16, n_aims=8).fit(strokes, values, window_members(strokes, 1), rows,
                                                               expert, 1, 0)
    sets = sampler.choice_sets(strokes, expert, names, np.random.default_rng(2))
    censored = failed[sets.rows]
    assert censored.sum() >= 20 and not sampler.trusted_launch_
    speed = np.linalg.norm(strokes[["vx", "vy", "vz"]].to_numpy(dtype=float), axis=1)[sets.rows][censored]
    present = np.isfinite(sets.chosen_log_weight[censored])
    chosen_speed = np.where(present, sets.chosen[censored][..., 0], np.nan)
    assert (present.sum(axis=1) >= 4).all()
    assert np.nanmax(np.abs(chosen_speed / speed[:, None] - 1.0)) < 5 * SPEED_ERROR
    weight = np.where(present, sets.chosen_log_weight[censored], np.nan)
    lost = np.where(present, sets.chosen[censored][..., 2], np.nan)
    assert np.allclose(np.exp(weight)[present], lost[present], rtol=1e-9)  # weighted by their chance of failing

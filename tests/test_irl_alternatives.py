"""Sampled alternatives: the stated proposal, physically consistent shots, and what follows a shot."""

import numpy as np
import pytest

from pingpong_irl.ballistics import integrate, topspin_vector
from pingpong_irl.errors import FitError
from pingpong_irl.features import CELL_FEATURES, compute_features, shot_features
from pingpong_irl.irl import PROPOSAL_PERCENTILES, ActionProposal, window_members
from pingpong_irl.irl.alternatives import AlternativeSampler, proposal_for
from pingpong_irl.strokes import validate_strokes
from pingpong_irl.table import BALL_RADIUS, HALF_LENGTH, HALF_WIDTH, NET_HEIGHT
from pingpong_irl.testing import synthetic_strokes

from conftest import make_strokes

HITS = np.array([[-1.8, 0.3, 0.3], [-2.4, -0.5, 0.1], [-1.4, 0.0, 0.6]])


def test_uniform_proposal_draws_inside_its_stated_ranges_toward_the_bounce():
    proposal = ActionProposal((5.0, 15.0), (-0.1, 0.4))
    shots = proposal.sample(HITS, np.zeros(3), 200, np.random.default_rng(0))
    assert shots.valid.all()
    assert (shots.bounce_x > 0).all() and (shots.bounce_x <= HALF_LENGTH).all()
    assert (np.abs(shots.bounce_y) <= HALF_WIDTH).all()
    speed = np.linalg.norm(shots.velocity, axis=-1)
    assert speed.min() >= 5.0 and speed.max() <= 15.0
    elevation = np.arctan2(shots.velocity[..., 2], np.hypot(shots.velocity[..., 0], shots.velocity[..., 1]))
    assert elevation.min() >= -0.1 and elevation.max() <= 0.4
    run = np.stack([shots.bounce_x - HITS[:, :1], shots.bounce_y - HITS[:, 1:2]], -1)
    cross = run[..., 0] * shots.velocity[..., 1] - run[..., 1] * shots.velocity[..., 0]
    assert np.abs(cross).max() < 1e-9 and (shots.velocity[..., 0] > 0).all()


def test_ballistic_proposal_shots_fly_to_their_bounce_over_the_net():
    proposal = ActionProposal((6.0, 18.0), (-0.1, 0.4), elevation="ballistic")
    shots = proposal.sample(HITS, np.zeros(3), 40, np.random.default_rng(1))
    assert shots.valid.all()
    v = shots.velocity.reshape(-1, 3)
    hit = np.repeat(HITS, 40, axis=0)
    speed = np.linalg.norm(v, axis=-1)
    assert speed.min() >= 6.0 and speed.max() <= 18.0
    _, p, pv = integrate(hit, v, topspin_vector(v[:, :2], np.zeros(len(v))), 1.5, dt=2e-4)
    landing = np.argmax((p[..., 2] < BALL_RADIUS) & (pv[..., 2] < 0), axis=0)
    landed = p[landing, np.arange(len(v)), :2]
    target = np.stack([shots.bounce_x.ravel(), shots.bounce_y.ravel()], -1)
    error = np.linalg.norm(landed - target, axis=-1)
    # The launch solver interpolates a table: a few centimetres are its accuracy (see test_ballistics).
    assert np.median(error) < 0.01 and np.percentile(error, 95) < 0.04
    at_net = np.argmax(p[..., 0] >= 0, axis=0)
    assert (p[at_net, np.arange(len(v)), 2] - BALL_RADIUS - NET_HEIGHT).min() > -0.01


def test_a_bad_proposal_is_refused():
    with pytest.raises(FitError, match="elevation"):
        ActionProposal((5.0, 10.0), (0.0, 0.2), elevation="steep")
    with pytest.raises(FitError, match="speed_range"):
        ActionProposal((10.0, 5.0), (0.0, 0.2))


def test_default_ranges_are_percentiles_of_the_fitted_strokes():
    strokes = synthetic_strokes(500, random_state=2)
    rows = np.arange(250)
    proposal = proposal_for(strokes, rows)
    v = strokes[["vx", "vy", "vz"]].to_numpy()[rows]
    speed = np.linalg.norm(v, axis=1)
    assert proposal.speed_range == pytest.approx(tuple(np.percentile(speed, PROPOSAL_PERCENTILES)))
    assert proposal.to_dict()["bounce_x_range"] == [0.0, HALF_LENGTH]


def _serve_rallies(n, later_bounce=(1.2, -0.6), outcome_of_serve="in"):
    """Rallies of three strokes: a serves (random), b returns, a plays the same shot every time."""
    rng = np.random.default_rng(3)
    rows = []
    for r in range(n):
        rows += [
            dict(rally_id=f"r{r}", stroke_index=0, hitter="a", receiver="b", hit_x=-1.8, hit_y=rng.uniform(-.5, .5),
                 vx=rng.uniform(6, 12), vy=rng.normal(0, 1), vz=rng.uniform(0.5, 2), bounce_x=rng.uniform(0.1, 1.3),
                 bounce_y=rng.uniform(-0.7, 0.7), receiver_y=0.3, receiver_vy=0.5, outcome=outcome_of_serve),
            dict(rally_id=f"r{r}", stroke_index=1, hitter="b", receiver="a", hit_x=1.8, vx=-8.0, bounce_x=-0.8,
                 receiver_y=-0.2, receiver_vy=0.0),
            dict(rally_id=f"r{r}", stroke_index=2, hitter="a", receiver="b", hit_x=-1.8, hit_y=0.2, vx=11.0, vy=-1.0,
                 vz=0.4, bounce_x=later_bounce[0], bounce_y=later_bounce[1], receiver_y=0.0, receiver_vy=0.0,
                 outcome="winner"),
        ]
    return validate_strokes(make_strokes(rows, rally_winner="a"))


def test_the_continuation_of_an_alternative_is_the_observed_one_when_every_rally_continues_alike():
    strokes = _serve_rallies(40)
    names = ("cell_long_bh", "edge_side", "ball_speed", "won")
    values = compute_features(strokes).values[list(names)].to_numpy()
    members = window_members(strokes, 2)
    proposal = ActionProposal((6.0, 12.0), (0.0, 0.3))
    sampler = AlternativeSampler(proposal, names, 2, 5, k_neighbors=5).fit(strokes, values, members,
                                                                           np.arange(len(strokes)))
    serves = np.flatnonzero(strokes["stroke_index"].to_numpy() == 0)
    windows, valid = sampler.windows(strokes, serves, np.random.default_rng(7))
    # The same draws, features computed here from the shots: (f_alt + f(stroke 2)) / 2 with won = lost = 0.
    shots = proposal.sample(np.column_stack([np.full(40, -1.8), strokes["hit_y"].to_numpy()[serves],
                                             strokes["hit_z"].to_numpy()[serves]]), np.zeros(40), 5,
                            np.random.default_rng(7))
    columns = {"hit_x": -1.8, "hit_y": strokes["hit_y"].to_numpy()[serves][:, None], "vx": shots.velocity[..., 0],
               "vy": shots.velocity[..., 1], "vz": shots.velocity[..., 2], "bounce_x": shots.bounce_x,
               "bounce_y": shots.bounce_y, "receiver_y": 0.3, "receiver_vy": 0.5}
    own = shot_features(columns, np.zeros((40, 5), dtype=int))
    later = values[2]
    for j, name in enumerate(names):
        expected = ((0.0 if name == "won" else own[name]) + later[j]) / 2
        np.testing.assert_allclose(windows[..., j], expected, atol=1e-9, err_msg=name)
    assert valid.all()


def test_placement_of_an_alternative_is_weighted_by_its_chance_to_land():
    strokes = synthetic_strokes(3000, random_state=4)
    names = (*CELL_FEATURES, "edge_end", "ball_speed", "lost")
    values = compute_features(strokes).values[list(names)].to_numpy()
    proposal = proposal_for(strokes, np.arange(len(strokes)))
    sampler = AlternativeSampler(proposal, names, 1, 8, k_neighbors=10).fit(
        strokes, values, window_members(strokes, 1), np.arange(len(strokes)))
    windows, _ = sampler.windows(strokes, np.arange(200), np.random.default_rng(0))
    cells_and_lost = windows[..., :9].sum(axis=-1) + windows[..., -1]
    np.testing.assert_allclose(cells_and_lost, 1.0, atol=1e-12)
    lost = windows[..., -1]
    assert 0.0 < lost.mean() < 1.0


# --- the elevation proposal chosen from the data, and serves ------------------------------

def test_the_flight_model_check_tells_consistent_launches_from_independent_ones():
    from pingpong_irl.irl.alternatives import landing_error
    from pingpong_irl.testing.toy import boltzmann_toy

    errors = {}
    for flight in ("uniform", "ballistic"):
        strokes = validate_strokes(boltzmann_toy(200, flight=flight, random_state=3).strokes)
        errors[flight], compared = landing_error(strokes, np.arange(len(strokes)))
        assert compared > 100
    assert errors["ballistic"] < 0.05 < 0.5 < errors["uniform"]  # measured 6 mm and 1.6 m


def test_serves_are_left_out_of_the_candidate_sets_unless_asked_for():
    import warnings

    from pingpong_irl import FitWarning, RelativeEntropyIRL
    from pingpong_irl.testing.toy import TOY_FEATURES, boltzmann_toy

    strokes = boltzmann_toy(200, random_state=4).strokes
    n_serves = int(((strokes["hitter"] == "expert") & (strokes["stroke_index"] == 0)).sum())
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FitWarning)
        left_out = RelativeEntropyIRL(horizon=1, features=TOY_FEATURES, n_alternatives=8, random_state=0).fit(
            strokes, "expert")
        kept = RelativeEntropyIRL(horizon=1, features=TOY_FEATURES, n_alternatives=8, include_serves=True,
                                  random_state=0).fit(strokes, "expert")
    assert n_serves > 0
    assert left_out.diagnostics_["serves_left_out"] == n_serves and kept.diagnostics_["serves_left_out"] == 0
    assert left_out.diagnostics_["n_windows"] == 200 - n_serves and kept.diagnostics_["n_windows"] == 200
    assert left_out.diagnostics_["alternatives"]["flight_model_check"]["landings_compared"] > 0


def test_an_unknown_elevation_is_refused():
    from pingpong_irl import RelativeEntropyIRL
    from pingpong_irl.testing.toy import boltzmann_toy

    with pytest.raises(FitError, match="elevation"):
        RelativeEntropyIRL(horizon=1, elevation="steep").fit(boltzmann_toy(50, random_state=1).strokes, "expert")


# --- how an alternative's outcome is estimated -----------------------------------------------

def test_boosted_outcomes_are_probabilities_and_keep_cells_and_lost_summing_to_one():
    strokes = synthetic_strokes(3000, random_state=4)
    names = (*CELL_FEATURES, "won", "lost")
    values = compute_features(strokes).values[list(names)].to_numpy()
    sampler = AlternativeSampler(proposal_for(strokes, np.arange(len(strokes))), names, 1, 8,
                                 outcome_model="boosting").fit(strokes, values, window_members(strokes, 1),
                                                               np.arange(len(strokes)))
    windows, _ = sampler.windows(strokes, np.arange(200), np.random.default_rng(0))
    won, lost = windows[..., -2], windows[..., -1]
    assert (won >= 0).all() and (lost >= 0).all() and (won + lost <= 1 + 1e-12).all()
    np.testing.assert_allclose(windows[..., :9].sum(axis=-1) + lost, 1.0, atol=1e-12)
    described = sampler.describe()
    assert described["outcome_model"] == "boosting" and described["outcome_rounds"] >= 1


def test_too_few_strokes_for_the_outcome_trees_fall_back_to_the_k_nn_regression_and_say_so():
    strokes = _serve_rallies(20)  # 60 strokes
    names = ("ball_speed", "won")
    values = compute_features(strokes).values[list(names)].to_numpy()
    sampler = AlternativeSampler(ActionProposal((6.0, 12.0), (0.0, 0.3)), names, 1, 5, k_neighbors=5,
                                 outcome_model="boosting").fit(strokes, values, window_members(strokes, 1),
                                                               np.arange(len(strokes)))
    assert sampler.describe()["outcome_model"].startswith("knn (too few")


def test_an_unknown_outcome_model_is_refused_at_fit():
    from pingpong_irl import RelativeEntropyIRL
    from pingpong_irl.testing.toy import boltzmann_toy

    est = RelativeEntropyIRL(horizon=1, outcome_model="forest")
    assert est.outcome_model == "forest"
    with pytest.raises(FitError, match="outcome_model"):
        est.fit(boltzmann_toy(50, random_state=1).strokes, "expert")

"""The planner and footwork models, against closed forms and limiting cases."""

import numpy as np
import pytest

from pingpong_irl.sim import PlayerProfile
from pingpong_irl.sim.footwork import covered_distance, receive, recover
from pingpong_irl.sim.planning import Situation, choose_shot, error_std, sample_targets, shots_to, window_values
from pingpong_irl.table import HALF_LENGTH, HALF_WIDTH


def _situation(comfort=1.0, hit_z=0.3):
    return Situation(*(np.asarray(v, dtype=float) for v in (-1.9, 0.0, hit_z, comfort, 0.0, 0.0)))


def test_covered_distance_is_constant_acceleration_then_cruise():
    # From rest at 10 m/s² up to 3 m/s: 0.3 s to top speed (0.45 m), then 3 m/s.
    np.testing.assert_allclose(covered_distance(np.array([0.2, 0.3, 0.5]), 0.0, 10.0, 3.0), [0.2, 0.45, 1.05])
    assert covered_distance(0.0, 2.0, 10.0, 3.0) == 0.0


def test_a_ball_out_of_reach_is_not_reached_and_a_wide_ball_stretches():
    kw = dict(reaction_time=0.2, acceleration=10.0, top_speed=3.0, reach=0.8)
    near = receive(0.3, 0.5, 0.0, 0.0, 1.0, 10.0, 0.0, **kw)
    wide = receive(1.2, 0.5, 0.0, 0.0, 1.0, 10.0, 0.0, **kw)
    far = receive(2.5, 0.4, 0.0, 0.0, 1.0, 10.0, 0.0, **kw)
    assert near.margin > 0 and wide.margin > 0 > far.margin
    assert near.comfort > wide.comfort
    jammed = receive(0.3, 0.35, 0.0, 0.0, 0.0, 10.0, 0.0, **kw)
    assert jammed.comfort < near.comfort


def test_moving_away_from_the_ball_costs_reach():
    kw = dict(reaction_time=0.2, acceleration=10.0, top_speed=3.0, reach=0.8)
    toward = receive(1.3, 0.5, 0.0, 1.5, 1.0, 10.0, 0.0, **kw)
    away = receive(1.3, 0.5, 0.0, -1.5, 1.0, 10.0, 0.0, **kw)
    assert toward.margin > away.margin and toward.comfort > away.comfort


def test_recovery_walks_home_and_stops():
    y, v = recover(1.0, 0.0, 0.0, 2.0, 10.0, 3.0)
    assert abs(y) < 0.02 and abs(v) < 0.2


def test_execution_error_grows_with_speed_and_discomfort_and_is_smallest_on_high_balls():
    player = PlayerProfile("p", execution_noise=0.05)
    assert error_std(player, 25.0, 1.0, 0.2) > error_std(player, 10.0, 1.0, 0.2)
    assert error_std(player, 10.0, 0.4, 0.2) > error_std(player, 10.0, 1.0, 0.2)
    assert error_std(player, 25.0, 1.0, 0.45) < error_std(player, 25.0, 1.0, 0.15)
    assert error_std(player, 5.0, 1.0, 0.5) == pytest.approx(0.05 * (1 + (5 / 15) ** 2 * 0.2))


def test_candidate_targets_cover_the_receivers_half_and_slow_down_with_discomfort():
    player = PlayerProfile("p", min_speed=4.0, max_speed=24.0)
    rng = np.random.default_rng(0)
    tx, ty, speed = sample_targets(rng, player, (4000,))
    assert 0 <= tx.min() and tx.max() <= HALF_LENGTH and np.abs(ty).max() <= HALF_WIDTH
    assert speed.max() > 23
    _, _, slow = sample_targets(rng, player, (4000,), comfort=0.5)
    assert slow.max() <= 4.0 + 20.0 * 0.25 + 1e-9


def test_a_random_player_chooses_uniformly_among_feasible_shots():
    player = PlayerProfile("p", rationality=0.0, weights={"won": 3.0})
    choice = choose_shot(_situation(), player, PlayerProfile("q"), np.random.default_rng(1), 32, (8,))
    feasible = choice.shots.feasible
    np.testing.assert_allclose(choice.probabilities[feasible], 1.0 / feasible.sum())
    assert choice.probabilities[~feasible].sum() == 0


def test_a_rational_player_takes_the_best_shot():
    player = PlayerProfile("p", rationality=1e4, weights={"edge_end": -5.0, "lost": -1.0})
    choice = choose_shot(_situation(), player, PlayerProfile("q"), np.random.default_rng(2), 32, (8,))
    best = np.nanargmax(np.where(choice.shots.feasible, choice.values, -np.inf))
    assert choice.index == best


def test_horizon_one_values_a_shot_by_its_expected_reward():
    hitter = PlayerProfile("p", weights={"won": 3.0, "lost": -3.0, "opp_distance": 1.0})
    rng = np.random.default_rng(3)
    tx, ty, speed = sample_targets(rng, hitter, (48,))
    shots = shots_to(_situation(), tx, ty, speed, hitter)
    values, outlook = window_values(_situation(), shots, hitter, PlayerProfile("q"), rng, (8,))
    np.testing.assert_allclose(values, outlook.gain)
    expected = (3.0 * outlook.features["won"] - 3.0 * outlook.features["lost"]
                + outlook.features["opp_distance"])
    ok = shots.feasible
    assert ok.sum() > 8
    np.testing.assert_allclose(values[ok], expected[ok])


def test_longer_horizons_value_the_same_shots_differently():
    rng = np.random.default_rng(4)
    weights = {"won": 3.0, "lost": -3.0}
    short, far = PlayerProfile("p", weights=weights, horizon=1), PlayerProfile("p", weights=weights, horizon=3)
    tx, ty, speed = sample_targets(rng, short, (24,))
    shots = shots_to(_situation(), tx, ty, speed, short)
    v1, _ = window_values(_situation(), shots, short, PlayerProfile("q"), rng, (8, 6))
    v3, _ = window_values(_situation(), shots, far, PlayerProfile("q"), rng, (8, 6))
    ok = shots.feasible
    assert not np.allclose(v1[ok], v3[ok])

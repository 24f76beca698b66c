"""The planner and footwork models, against closed forms and limiting cases."""

from dataclasses import replace

import numpy as np
import pytest

from pingpong_irl.sim import PlayerProfile
from pingpong_irl.sim.footwork import covered_distance, receive, recover
from pingpong_irl.sim.planning import (
    Situation,
    assess,
    choose_shot,
    error_std,
    sample_targets,
    shots_to,
    stroke_topspin,
    window_values,
)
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
    assert error_std(player, 5.0, 1.0, 0.5) == pytest.approx(0.05 * (1 + (5 / 15) ** 2 * 0.3))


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


def test_a_stretched_stroke_loses_its_topspin():
    player = PlayerProfile("p", topspin_per_speed=6.0)
    assert stroke_topspin(player, 10.0, 1.0) == pytest.approx(60.0)
    assert stroke_topspin(player, 10.0, 0.5) == pytest.approx(15.0)
    assert stroke_topspin(player, 80.0, 1.0) == pytest.approx(300.0)  # the style's cap


def test_a_receiver_still_off_balance_reaches_fewer_balls():
    hitter, receiver = PlayerProfile("p", weights={"won": 3.0, "lost": -3.0}), PlayerProfile("q")
    ty = np.linspace(-0.7, 0.7, 15)
    tx, speed = np.full(ty.shape, 1.1), np.full(ty.shape, 12.0)
    steady = _situation()
    late = replace(steady, receiver_delay=np.asarray(0.4))
    won = [assess(s, shots_to(s, tx, ty, speed, hitter), hitter, receiver, look_ahead=False).features["won"]
           for s in (steady, late)]
    assert np.all(won[1] >= won[0] - 1e-12) and won[1].mean() > won[0].mean() + 0.1


def test_a_fast_wide_ball_leaves_the_receiver_off_balance_for_the_next_shot():
    """A ball that stretches the receiver leaves it off balance: the planner expects it to react late next time."""
    hitter, receiver = PlayerProfile("p", weights={"won": 3.0, "lost": -3.0}), PlayerProfile("q")
    situation = _situation()
    shots = shots_to(situation, np.array([1.1, 1.1]), np.array([0.0, 0.7]), np.array([20.0, 20.0]), hitter)
    delay = assess(situation, shots, hitter, receiver).next.receiver_delay
    assert delay[1] > 0.3 and delay[0] < 0.05
    # From the same next ball, a receiver that late loses more of the hitter's next shots.
    nxt = replace(_situation(hit_z=0.25), receiver_delay=np.asarray(delay[1]))
    follow = shots_to(nxt, np.array([1.1, 1.1]), np.array([-0.6, 0.6]), np.array([14.0, 14.0]), hitter)
    late = assess(nxt, follow, hitter, receiver, look_ahead=False).features["won"]
    early = assess(_situation(hit_z=0.25), follow, hitter, receiver, look_ahead=False).features["won"]
    assert np.all(late > early + 0.1)


@pytest.mark.slow
def test_set_ups_pay_in_the_executed_rally():
    """In play, a return that leaves the receiver uncomfortable is followed by far more winners on the next shot."""
    from pingpong_irl.sim import Match, builtin_scenario, simulate

    scenario = builtin_scenario("twins")
    scenario = replace(scenario, matches=(Match(("twin_h3", "opponent"), 150),))
    strokes = simulate(scenario).strokes.sort_values(["rally_id", "stroke_index"])
    by_rally = strokes.groupby("rally_id")
    receiver_comfort = by_rally["comfort"].shift(-1)
    next_winner = by_rally["outcome"].shift(-2) == "winner"
    returned = (strokes["outcome"] == "in") & receiver_comfort.notna() & (strokes["stroke_index"] > 0)
    set_up = returned & (receiver_comfort < 0.6)
    assert set_up.sum() >= 30
    assert next_winner[set_up].mean() > next_winner[returned & ~set_up].mean() + 0.2

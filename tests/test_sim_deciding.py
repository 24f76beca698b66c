"""Rallies decided together play exactly as rallies decided one by one."""

import numpy as np
import pandas as pd

from pingpong_irl.sim import PhysicsSettings, parse_scenario
from pingpong_irl.sim.deciding import (
    Aim,
    Decision,
    Line,
    Reach,
    answer,
    decide,
    launch_aims,
    meeting_lines,
    play_together,
    receptions,
)
from pingpong_irl.sim.rally import play_rally, rally_game


def _players():
    scenario = parse_scenario({
        "simulation": {"seed": 4},
        "players": [{"id": "a", "horizon": 3, "weights": {"won": 3.0, "lost": -3.0, "opp_distance": 0.5}},
                    {"id": "b", "horizon": 2, "weights": {"won": 3.0, "lost": -3.0, "cell_long_bh": 0.5},
                     "handedness": "left"}],
        "matches": [{"players": ["a", "b"], "rallies": 1}]})
    return scenario.players["a"], scenario.players["b"]


def _rally_args(rally):
    a, b = _players()
    server, receiver = (a, b) if rally % 2 == 0 else (b, a)
    return (server, receiver, -1.0 if rally % 3 else 1.0, np.random.default_rng([9, rally]))


OPTIONS = {"start_time": 0.0, "n_candidates": 24, "max_strokes": 12, "physics": PhysicsSettings()}


def test_rallies_played_side_by_side_give_the_strokes_of_rallies_played_alone():
    alone = [play_rally(*_rally_args(r), n_lookahead=(5, 3), **OPTIONS) for r in range(8)]
    together = play_together([rally_game(*_rally_args(r), **OPTIONS) for r in range(8)], (5, 3))
    for one, other in zip(alone, together, strict=True):
        left, right = pd.DataFrame(one.rows), pd.DataFrame(other.rows)
        assert len(left) > 0
        pd.testing.assert_frame_equal(left, right, check_exact=True)
    assert sum(len(r.rows) for r in alone) > 16  # the rallies go on for several shots


def _waiting_decisions():
    """Give the serves of ten rallies and the first shot after each serve that goes on."""
    games = [rally_game(*_rally_args(r), **OPTIONS) for r in range(10)]
    decisions = [next(g) for g in games]
    for g, serve in zip(games, list(decisions), strict=True):
        request = serve
        try:
            request = g.send(answer([request], (4,))[0])
            while not isinstance(request, Decision):
                request = g.send(answer([request], (4,))[0])
            decisions.append(request)
        except StopIteration:
            pass
    return decisions


def test_each_decision_of_a_mixed_batch_is_the_one_it_gets_alone():
    decisions, twins = _waiting_decisions(), _waiting_decisions()  # twins: the same draws still to come
    assert {d.hitter.id for d in decisions} == {"a", "b"} and {d.shots is None for d in decisions} == {True, False}
    together = decide(decisions, (4,))
    for decision, choice in zip(twins, together, strict=True):
        alone = decide([decision], (4,))[0]
        assert choice.index == alone.index
        np.testing.assert_array_equal(choice.values, alone.values)
        np.testing.assert_array_equal(choice.probabilities, alone.probabilities)


def test_launches_of_many_aims_at_once_equal_one_by_one():
    rng = np.random.default_rng(3)
    aims = [Aim(np.array([-1.5 - 0.3 * rng.random(), rng.uniform(-0.5, 0.5), 0.1 + 0.3 * rng.random()]),
                np.array([rng.uniform(0.2, 1.3), rng.uniform(-0.7, 0.7)]), float(rng.uniform(4, 25)),
                float(rng.uniform(0, 200))) for _ in range(12)]
    together = launch_aims(aims)
    assert any(bool(s.feasible) for s in together)
    for aim, shot in zip(aims, together, strict=True):
        alone = launch_aims([aim])[0]
        np.testing.assert_array_equal(shot.velocity, alone.velocity)
        np.testing.assert_array_equal(shot.spin, alone.spin)
        assert shot.feasible == alone.feasible


def test_meeting_lines_of_many_balls_at_once_equal_one_by_one():
    rng = np.random.default_rng(4)
    lines = [Line(float(rng.uniform(0.3, 1.3)), float(rng.uniform(-0.7, 0.7)), float(rng.uniform(-0.4, 0.4)),
                  np.array([rng.uniform(3, 15), rng.uniform(-2, 2), -rng.uniform(1, 5)]),
                  np.array([rng.uniform(-50, 50), rng.uniform(-100, 200), 0.0]), float(rng.uniform(0.3, 1.2)))
             for _ in range(12)]
    together = meeting_lines(lines)
    assert len(set(together)) == len(lines)
    assert together == [meeting_lines([line])[0] for line in lines]


def test_receptions_of_many_receivers_at_once_equal_one_by_one():
    rng = np.random.default_rng(5)
    reaches = [Reach(*(float(v) for v in (rng.uniform(-1, 1), rng.uniform(0.3, 1.2), rng.uniform(-0.5, 0.5),
                                          rng.uniform(-1, 1), rng.uniform(0, 0.8), rng.uniform(5, 30),
                                          rng.uniform(0, 0.6), rng.uniform(0.15, 0.4), rng.uniform(6, 12),
                                          rng.uniform(3, 5), rng.uniform(0.5, 0.9)))) for _ in range(12)]
    together = receptions(reaches)
    assert len({float(r.margin) for r in together}) == len(reaches)
    for reach, met in zip(reaches, together, strict=True):
        assert met == receptions([reach])[0]


def test_players_alike_but_for_their_id_are_decided_together_as_they_are_alone(monkeypatch):
    from dataclasses import replace

    from pingpong_irl.sim import deciding

    a, b = _players()
    twin = replace(a, id="a2")
    assert deciding._planning_key(twin) == deciding._planning_key(a)
    assert deciding._planning_key(replace(a, weights={**a.weights, "won": 2.0})) != deciding._planning_key(a)

    def args(rally):
        server = a if rally % 2 else twin
        return (server, b, -1.0, np.random.default_rng([5, rally]))

    sizes = []
    group = deciding._decide_group
    monkeypatch.setattr(deciding, "_decide_group", lambda g, n: (sizes.append(len(g)), group(g, n))[1])
    together = play_together([rally_game(*args(r), **OPTIONS) for r in range(6)], (4,))
    assert sizes[0] == 6  # the first serves of a and of its twin in one group
    alone = [play_rally(*args(r), n_lookahead=(4,), **OPTIONS) for r in range(6)]
    for one, other in zip(alone, together, strict=True):
        pd.testing.assert_frame_equal(pd.DataFrame(one.rows), pd.DataFrame(other.rows), check_exact=True)

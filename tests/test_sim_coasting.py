"""Coasting: open-air steps flown in Python alone give the same flights, bit for bit, as engine steps."""

from __future__ import annotations

import numpy as np
import pytest

from pingpong_irl.sim import coasting, physics
from pingpong_irl.sim.contacts import FlightState, overlaps
from pingpong_irl.sim.physics import BallState, PhysicsSettings, fly
from pingpong_irl.table import BALL_RADIUS as R
from pingpong_irl.table import HALF_LENGTH, HALF_WIDTH, NET_HEIGHT

SETTINGS = PhysicsSettings(max_time=1.5)
CORNER = BallState(0.0, -1.8248668155368828, -0.6047380202834762, 0.4377543758306793, 17.484085340404103,
                   -0.14918315224417888, -1.8864986332150426, 54.82249036084798, 221.83263939535016, 163.67979862392087)
"""A ball that touches the net's foot and the table in one engine step, after a long coast."""


def both_ways(start: BallState, line: float | None, meet=None) -> tuple:
    """Fly ``start`` with coasting and with every step in the engine; give both flights."""
    physics.COASTING = True
    try:
        coasted = fly(start, line, settings=SETTINGS, record=True, meet=meet)
        physics.COASTING = False
        engine = fly(start, line, settings=SETTINGS, record=True, meet=meet)
    finally:
        physics.COASTING = True
    return coasted, engine


def starts(n: int, seed: int):
    """Give n varied starts and hitting lines: strokes, balls beside the table, net cords, the net's foot, drops."""
    rng = np.random.default_rng(seed)
    for i in range(n):
        w = rng.normal(0.0, 150.0, 3)
        kind = i % 5
        if kind == 0:
            s = BallState(0.0, -HALF_LENGTH - rng.uniform(0, 1), rng.uniform(-0.9, 0.9), rng.uniform(0.05, 0.6),
                          rng.uniform(3, 25), rng.uniform(-3, 3), rng.uniform(-3, 4), *w)
        elif kind == 1:
            y = rng.choice([-1, 1]) * rng.uniform(HALF_WIDTH + 0.01, HALF_WIDTH + 0.3)
            s = BallState(0.0, rng.uniform(-2, 2), y, rng.uniform(-0.3, 0.3), rng.uniform(-8, 8), rng.uniform(-3, 3),
                          rng.uniform(-3, 3), *w)
        elif kind == 2:
            s = BallState(0.0, -rng.uniform(0.05, 0.5), rng.uniform(-0.9, 0.9), NET_HEIGHT + rng.uniform(-0.05, 0.05),
                          rng.uniform(2, 15), rng.uniform(-1, 1), rng.uniform(-1, 1), *w)
        elif kind == 3:  # aimed at the foot of the net, where it meets the table
            x0, t = -rng.uniform(0.1, 2.5), rng.uniform(0.01, 0.3)
            z0 = R + 0.5 * 9.8 * t * t * rng.uniform(0, 2) + rng.uniform(0.0005, 0.01)
            s = BallState(0.0, x0, rng.uniform(-0.8, 0.8), z0, (-0.002 - R + rng.uniform(0, 0.003) - x0) / t,
                          rng.normal(0, 0.5), (R + rng.uniform(0, 0.003) - z0) / t + 4.9 * t, *w)
        else:
            s = BallState(0.0, rng.uniform(-1.3, 1.3), rng.uniform(-0.7, 0.7), rng.uniform(0.03, 0.5),
                          rng.uniform(-3, 3), rng.uniform(-1, 1), rng.uniform(-3, 1), *w)
        yield s, (None if i % 3 == 0 else -np.sign(s.x or 1.0) * (HALF_LENGTH + rng.uniform(0, 1)))


def test_coasted_flights_equal_engine_flights_bit_for_bit():
    flown = 0
    for start, line in starts(200, seed=11):
        if overlaps(FlightState(SETTINGS, start, line, False), start.x, start.y, start.z):
            continue
        coasted, engine = both_ways(start, line)
        assert coasted == engine, start  # contacts, end, reason, step count and the recorded track
        flown += 1
    assert flown > 150


def test_coasting_keeps_a_moved_hitting_line():
    def meet(x, y, t, after):
        return np.sign(x) * (HALF_LENGTH + 0.3 + 0.1 * abs(after[2]))

    for start, line in starts(40, seed=12):
        if line is not None and start.x < -HALF_LENGTH:
            coasted, engine = both_ways(start, line, meet)
            assert coasted == engine


def test_a_double_contact_after_a_coast_keeps_the_engines_order():
    coasted, engine = both_ways(CORNER, None)
    assert coasted == engine
    kinds = [c.kind for c in coasted.contacts]
    assert kinds[:2] == ["table", "net"]
    assert coasted.contacts[0].after.vx == coasted.contacts[1].after.vx  # settled in the same step


def test_the_shape_index_decides_that_order(monkeypatch):
    # Coasting that ignored when chipmunk re-files the ball in its shape index would swap the two contacts.
    for module in (physics, coasting):
        monkeypatch.setattr(module, "leaf_box", lambda x, z, vx, vz: (-np.inf, -np.inf, np.inf, np.inf))
    coasted, engine = both_ways(CORNER, None)
    assert [c.kind for c in coasted.contacts][:2] != [c.kind for c in engine.contacts][:2]


@pytest.mark.parametrize("start", [BallState(0.0, -1.8, 0.1, 0.3, 11.0, 0.6, 1.0, wy=100.0),
                                   BallState(0.0, -1.6, 0.0, 0.2, 8.0, 0.0, -2.0, wy=100.0)])
def test_most_steps_of_a_stroke_coast(start, monkeypatch):
    engine_steps = []
    step = physics._air_step
    monkeypatch.setattr(physics, "_air_step", lambda *a: (engine_steps.append(1), step(*a))[1])
    flight = fly(start, HALF_LENGTH + 0.5)
    assert len(engine_steps) < 0.4 * flight.steps

"""The pymunk ball-flight engine against independent calculations (docs/design.md §7).

Expected values come from ``scipy.integrate.solve_ivp`` on the flight equations written
out below and from the rigid-ball Coulomb bounce written out below in vector form; none
of them calls the engine's own integrator or contact code.
"""

from __future__ import annotations

import pickle
from dataclasses import astuple

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from pingpong_irl.ballistics import (
    DRAG_FACTOR,
    MAGNUS_FACTOR,
    MOMENT_OF_INERTIA_FACTOR,
    TABLE_FRICTION,
    TABLE_RESTITUTION,
    integrate,
)
from pingpong_irl.errors import ScenarioError
from pingpong_irl.sim.air import advance
from pingpong_irl.sim.physics import BallState, PhysicsSettings, build_space, fly
from pingpong_irl.table import (
    BALL_MASS,
    BALL_RADIUS,
    GRAVITY,
    HALF_LENGTH,
    HALF_WIDTH,
    NET_HEIGHT,
    NET_OVERHANG,
    TABLE_HEIGHT,
)

R = BALL_RADIUS
HITTING_LINE = HALF_LENGTH + 0.5


# --- independent references -------------------------------------------------------------------

def flight_equations(t, u, spin):
    """d/dt (position, velocity) of a ball in air: gravity, quadratic drag, Magnus lift."""
    v = u[3:]
    a = -DRAG_FACTOR * np.linalg.norm(v) * v + MAGNUS_FACTOR * np.cross(spin, v) - [0.0, 0.0, GRAVITY]
    return np.concatenate([v, a])


def exact_flight(state: BallState, duration: float, event=None):
    """Integrate a free flight with DOP853 at tight tolerances; give the solution (dense)."""
    spin = np.array([state.wx, state.wy, state.wz])
    u0 = [state.x, state.y, state.z, state.vx, state.vy, state.vz]
    return solve_ivp(flight_equations, (state.t, state.t + duration), u0, args=(spin,), method="DOP853",
                     rtol=1e-12, atol=1e-12, dense_output=True, events=event)


def table_touch(t, u, spin):
    """Event: the ball's centre comes down to one radius above the playing surface."""
    return u[2] - R


table_touch.terminal, table_touch.direction = True, -1


def coulomb_bounce(v, w, e=TABLE_RESTITUTION, mu=TABLE_FRICTION):
    """Rigid hollow ball on a rigid table, Coulomb friction: give (v', w') from (v, w) at the touch."""
    v, w = np.asarray(v, float), np.asarray(w, float)
    m, inertia = BALL_MASS, MOMENT_OF_INERTIA_FACTOR * BALL_MASS * R**2
    n = np.array([0.0, 0.0, 1.0])
    arm = -R * n  # centre to contact point
    normal_impulse = -m * (1.0 + e) * (v @ n)
    slip = v + np.cross(w, arm)
    slip -= (slip @ n) * n
    speed = np.linalg.norm(slip)
    reduced_mass = 1.0 / (1.0 / m + R**2 / inertia)
    tangential = np.zeros(3) if speed == 0 else -min(reduced_mass * speed, mu * normal_impulse) * slip / speed
    impulse = normal_impulse * n + tangential
    rolls = reduced_mass * speed <= mu * normal_impulse
    return v + impulse / m, w + np.cross(arm, impulse) / inertia, rolls


def state_at(solution, t, spin) -> BallState:
    """A BallState from an exact solution at time t."""
    return BallState(t, *solution.sol(t), *spin)


# --- contacts ----------------------------------------------------------------------------------

@pytest.mark.parametrize("restitution", [TABLE_RESTITUTION, 0.75])
def test_dropped_ball_rebounds_with_the_configured_restitution(restitution):
    start = BallState(0.0, 0.6, 0.2, 0.30 + R, 0.0, 0.0, 0.0)  # the ITTF test: dropped from 30 cm
    exact = exact_flight(start, 1.0, table_touch)
    t_touch, vz_touch = exact.t_events[0][0], exact.y_events[0][0][5]
    flight = fly(start, settings=PhysicsSettings(table_restitution=restitution, max_time=0.4))
    bounce = flight.contacts[0]
    assert bounce.kind == "table"
    assert bounce.z == pytest.approx(R, abs=1e-9) and bounce.x == pytest.approx(0.6, abs=1e-9)
    assert bounce.t == pytest.approx(t_touch, abs=1e-6)
    assert -bounce.after.vz / vz_touch == pytest.approx(restitution, rel=0.01)


BOUNCES = [  # velocity at the touch [m/s], spin [rad/s]: no spin, topspin, backspin, lateral
    ((2.0, 0.0, -4.0), (0.0, 0.0, 0.0)),  # steep, no spin: rolls off
    ((12.0, 0.0, -2.0), (0.0, 0.0, 0.0)),  # flat and fast, no spin: slides
    ((8.0, 0.0, -3.0), (0.0, 300.0, 0.0)),  # topspin near rolling: rolls off
    ((6.0, 0.0, -3.0), (0.0, 700.0, 0.0)),  # heavy topspin: the contact slips backwards, the ball kicks on
    ((6.0, 0.0, -3.0), (0.0, -300.0, 0.0)),  # backspin: slides, checks the ball
    ((3.0, 0.0, -6.0), (0.0, -150.0, 0.0)),  # steep backspin: rolls off
    ((5.0, 2.0, -3.0), (150.0, 100.0, 80.0)),  # sidespin and lateral speed: slides in 3D
    ((3.0, 1.0, -5.0), (-40.0, 100.0, 60.0)),  # lateral, rolls off
]


def _bounce_through_engine(v, w):
    """Fly a ball into the table from 3 mm above it; give its touch state (exact) and the engine's contact."""
    start = BallState(0.0, 0.3, 0.0, R + 0.003, *v, *w)
    exact = exact_flight(start, 0.1, table_touch)
    touch = exact.y_events[0][0]
    contact = fly(start, settings=PhysicsSettings(max_time=0.01)).contacts[0]
    return touch, contact


@pytest.mark.parametrize("v, w", BOUNCES)
def test_spinning_bounce_follows_the_rigid_ball_coulomb_model(v, w):
    touch, contact = _bounce_through_engine(v, w)
    expected_v, expected_w, _ = coulomb_bounce(touch[3:], w)
    after = contact.after
    got_v = np.array([after.vx, after.vy, after.vz])
    got_w = np.array([after.wx, after.wy, after.wz])
    assert contact.kind == "table"
    np.testing.assert_allclose(got_v, expected_v, rtol=0.02, atol=0.02 * 0.05 * np.linalg.norm(expected_v))
    np.testing.assert_allclose(got_w, expected_w, rtol=0.02, atol=0.02 * 0.05 * np.linalg.norm(expected_w))


def test_bounce_cases_cover_rolling_and_sliding():
    regimes = {coulomb_bounce(v, w)[2] for v, w in BOUNCES}
    assert regimes == {True, False}


def test_table_friction_leaves_the_spin_about_the_vertical_alone():
    _, contact = _bounce_through_engine((5.0, 2.0, -3.0), (150.0, 100.0, 80.0))
    assert contact.after.wz == pytest.approx(80.0, abs=1e-9)


def kinetic_energy(state: BallState) -> float:
    """Translational plus rotational energy [J] of the ball."""
    inertia = MOMENT_OF_INERTIA_FACTOR * BALL_MASS * R**2
    return 0.5 * BALL_MASS * (state.vx**2 + state.vy**2 + state.vz**2) + 0.5 * inertia * (
        state.wx**2 + state.wy**2 + state.wz**2)


_speeds = st.floats(-15.0, 15.0, allow_nan=False)
_spins = st.floats(-800.0, 800.0, allow_nan=False)


@settings(max_examples=60, deadline=None)
@given(vx=_speeds, vy=st.floats(-4.0, 4.0), vz=st.floats(-8.0, -0.5), wx=_spins, wy=_spins, wz=_spins)
def test_no_table_bounce_gains_energy_and_every_bounce_is_on_the_table(vx, vy, vz, wx, wy, wz):
    start = BallState(0.0, 0.4, 0.1, R + 0.01, vx, vy, vz, wx, wy, wz)
    touches = exact_flight(start, 0.1, table_touch).y_events[0]
    assume(len(touches) > 0)  # strong backspin can lift a slow ball clear of the table
    flight = fly(start, settings=PhysicsSettings(max_time=0.1))
    touch, bounce = touches[0], flight.contacts[0]
    before = BallState(bounce.t, *touch[:3], *touch[3:], wx, wy, wz)
    assert bounce.kind == "table" and bounce.z == pytest.approx(R) and abs(bounce.y) <= HALF_WIDTH
    assert kinetic_energy(bounce.after) <= kinetic_energy(before) * (1.0 + 1e-9)


# --- free flight ---------------------------------------------------------------------------------

AWAY = [  # flights away from the table (no contact) for 0.5 s
    BallState(0.0, -1.6, 0.1, 0.3, -8.0, 0.5, 3.0),
    BallState(0.0, -1.6, 0.1, 0.3, -30.0, 1.0, 3.5),
]


@pytest.mark.parametrize("start", AWAY)
def test_drag_only_flight_matches_solve_ivp(start):
    flight = fly(start, settings=PhysicsSettings(max_time=0.5), record=True)
    exact = exact_flight(start, 0.5)
    assert flight.contacts == () and flight.reason == "timeout" and flight.end.t == pytest.approx(0.5)
    deviation = np.linalg.norm(flight.track[:, 1:] - exact.sol(flight.track[:, 0])[:3].T, axis=1)
    assert deviation.max() < 0.005
    assert np.allclose([flight.end.vx, flight.end.vy, flight.end.vz], exact.sol(0.5)[3:], atol=1e-3)


def test_spinning_flight_matches_solve_ivp_with_magnus():
    start = BallState(0.0, -1.6, 0.2, 0.3, -20.0, 1.0, 4.0, wx=60.0, wy=-500.0, wz=150.0)
    flight = fly(start, settings=PhysicsSettings(max_time=0.5), record=True)
    exact = exact_flight(start, 0.5)
    deviation = np.linalg.norm(flight.track[:, 1:] - exact.sol(flight.track[:, 0])[:3].T, axis=1)
    drag_only = exact_flight(BallState(0.0, -1.6, 0.2, 0.3, -20.0, 1.0, 4.0), 0.5).sol(0.5)[:3]
    assert np.linalg.norm(drag_only - exact.sol(0.5)[:3]) > 0.3  # Magnus matters here
    assert deviation.max() < 0.005


def test_stroke_bounces_and_reaches_the_line_where_exact_flight_and_coulomb_say():
    start = BallState(0.0, -1.8, 0.1, 0.3, 11.0, 0.6, 1.0, wx=20.0, wy=100.0, wz=-40.0)
    spin = np.array([start.wx, start.wy, start.wz])
    before = exact_flight(start, 2.0, table_touch)
    t_touch, touch = before.t_events[0][0], before.y_events[0][0]
    v_after, w_after, _ = coulomb_bounce(touch[3:], spin)
    bounce = BallState(t_touch, *touch[:3], *v_after, *w_after)

    def line(t, u, s):
        return u[0] - HITTING_LINE

    line.terminal = True
    after = exact_flight(bounce, 2.0, line)
    flight = fly(start, HITTING_LINE)
    assert flight.reason == "hit_line" and len(flight.contacts) == 1
    contact = flight.contacts[0]
    assert touch[0] > 0.0  # on the far half
    assert np.allclose([contact.t, contact.x, contact.y], [t_touch, touch[0], touch[1]], atol=1e-4)
    end = after.y_events[0][0]
    assert flight.end.x == pytest.approx(HITTING_LINE, abs=1e-7)
    assert flight.end.t == pytest.approx(after.t_events[0][0], abs=1e-3)
    assert np.allclose([flight.end.y, flight.end.z], end[1:3], atol=1e-3)


def test_air_step_agrees_with_the_vectorised_flight_model():
    v, w = np.array([12.0, -1.0, 2.0]), np.array([30.0, 200.0, -50.0])
    _, _, velocities = integrate(np.zeros(3), v, w, duration=0.2, dt=0.002)
    state = tuple(v)
    for _ in range(100):
        state = advance(*state, *w, 0.002)[:3]
    np.testing.assert_allclose(state, velocities[-1], atol=1e-9)


# --- net, side lines, hitting line ----------------------------------------------------------------

def test_fast_ball_never_passes_through_the_net():
    rng = np.random.default_rng(7)
    for _ in range(200):
        z = rng.uniform(R + 0.001, NET_HEIGHT - 0.001)
        start = BallState(0.0, rng.uniform(-1.0, -0.1), rng.uniform(-HALF_WIDTH, HALF_WIDTH), z, 40.0, 0.0, 0.0)
        flight = fly(start, HITTING_LINE, settings=PhysicsSettings(max_time=1.0), record=True)
        assert flight.contacts[0].kind == "net"
        assert flight.track[:, 1].max() < 0.0


def test_ball_beside_the_net_posts_passes_the_net():
    start = BallState(0.0, -0.5, HALF_WIDTH + NET_OVERHANG + 0.05, 0.05, 10.0, 0.0, 0.0)
    flight = fly(start, HITTING_LINE, record=True)
    assert all(c.kind != "net" for c in flight.contacts)
    assert flight.track[:, 1].max() > 0.5


@pytest.mark.parametrize("side", [1.0, -1.0])
def test_ball_aimed_beyond_a_side_line_misses_the_table(side):
    start = BallState(0.0, -1.8, 0.0, 0.35, 9.0, side * 3.2, 1.0)
    exact = exact_flight(start, 2.0, table_touch)
    assert abs(exact.y_events[0][0][1]) > HALF_WIDTH + 0.01  # where it comes down to the table's height
    assert exact.y_events[0][0][0] < HALF_LENGTH
    flight = fly(start, HITTING_LINE)
    assert flight.contacts == () and flight.reason == "floor"
    assert flight.end.z == pytest.approx(-TABLE_HEIGHT + R, abs=1e-7)


def test_ball_just_inside_a_side_line_bounces():
    start = BallState(0.0, -1.8, 0.0, 0.35, 9.0, 2.3, 1.0)
    exact = exact_flight(start, 2.0, table_touch)
    assert HALF_WIDTH - 0.1 < exact.y_events[0][0][1] < HALF_WIDTH
    flight = fly(start, HITTING_LINE)
    assert [c.kind for c in flight.contacts] == ["table"]
    assert flight.contacts[0].y == pytest.approx(exact.y_events[0][0][1], abs=1e-4)


def test_serve_bounces_on_both_halves_then_stops_at_the_line():
    start = BallState(0.0, -1.6, 0.0, 0.2, 8.0, 0.0, -2.0, wy=100.0)
    flight = fly(start, HITTING_LINE)
    xs = [c.x for c in flight.contacts if c.kind == "table"]
    assert xs[0] < 0.0 < xs[1]
    assert flight.reason == "hit_line" and flight.end.x == pytest.approx(HITTING_LINE, abs=1e-7)


def test_ball_past_the_end_line_without_touching_that_half_goes_to_the_floor():
    start = BallState(0.0, -1.8, 0.0, 0.4, 12.0, 0.0, 2.0)
    flight = fly(start, HITTING_LINE)
    assert flight.contacts == () and flight.reason == "floor" and flight.end.x > HITTING_LINE


def test_short_ball_bouncing_twice_reports_both_bounces():
    start = BallState(0.0, -0.3, 0.0, 0.25, 2.0, 0.0, 0.5, wy=-100.0)
    flight = fly(start, HITTING_LINE)
    xs = [c.x for c in flight.contacts if c.kind == "table"]
    assert len(xs) >= 2 and all(0.0 < x < HALF_LENGTH for x in xs[:2])


def test_net_cord_balls_are_deflected_and_some_go_over():
    landed_far, came_back = 0, 0
    for lift in np.linspace(-0.4, 0.95, 12):  # ball centre from below the net's top to just under a radius above
        start = BallState(0.0, -0.1, 0.0, NET_HEIGHT + lift * R, 8.0, 0.0, 0.0, wy=200.0)
        flight = fly(start, HITTING_LINE, settings=PhysicsSettings(max_time=1.5))
        assert flight.contacts[0].kind == "net"
        assert flight.contacts[0].after.vx < 8.0
        landed_far += any(c.kind == "table" and c.x > 0.0 for c in flight.contacts)
        came_back += flight.contacts[0].after.vx < 0.0
    assert landed_far > 0 and came_back > 0


# --- determinism, tracks, validation ------------------------------------------------------------

def test_same_start_gives_the_same_flight_whatever_flew_before():
    start = BallState(0.0, -1.8, 0.1, 0.3, 11.0, 0.6, 1.0, wy=100.0)
    first = fly(start, HITTING_LINE, record=True)
    fly(BallState(0.0, -0.1, 0.0, NET_HEIGHT, 8.0, 0.0, 0.0), HITTING_LINE)  # a net ball in between
    second = fly(start, HITTING_LINE, record=True)
    assert first == second
    assert first != fly(start, HITTING_LINE)  # the same flight, but without its track


def test_track_starts_at_the_start_ends_at_the_end_and_runs_forward():
    start = BallState(0.25, -1.8, 0.1, 0.3, 11.0, 0.6, 1.0, wy=100.0)
    flight = fly(start, HITTING_LINE, record=True)
    np.testing.assert_array_equal(flight.track[0], [start.t, start.x, start.y, start.z])
    np.testing.assert_allclose(flight.track[-1], [flight.end.t, flight.end.x, flight.end.y, flight.end.z])
    assert np.all(np.diff(flight.track[:, 0]) > 0.0)
    assert flight.track.shape == (flight.steps + 1, 4)
    assert np.diff(flight.track[:, 0]).max() <= PhysicsSettings().coarse_dt + 1e-12


def test_track_runs_forward_when_time_runs_out_at_a_bounce():
    start = BallState(0.0, 0.3, 0.0, R + 0.003, 1.0, 0.0, -1.0)
    touch = fly(start, settings=PhysicsSettings(max_time=0.1)).contacts[0].t
    for max_time in np.linspace(touch - 0.0006, touch + 0.0006, 13):
        flight = fly(start, settings=PhysicsSettings(max_time=max_time), record=True)
        assert flight.reason == "timeout" and flight.end.t == pytest.approx(max_time, abs=PhysicsSettings().dt)
        assert np.all(np.diff(flight.track[:, 0]) > 0.0) and flight.track.shape == (flight.steps + 1, 4)


def test_a_stroke_seen_from_the_other_end_is_the_same_stroke():
    start = BallState(0.0, -1.8, 0.1, 0.3, 11.0, 0.6, 1.0, wx=20.0, wy=100.0, wz=-40.0)
    turned = BallState(0.0, 1.8, -0.1, 0.3, -11.0, -0.6, 1.0, wx=-20.0, wy=-100.0, wz=-40.0)
    flight, other = fly(start, HITTING_LINE), fly(turned, -HITTING_LINE)
    half_turn = np.array([1.0, -1.0, -1.0, 1.0, -1.0, -1.0, 1.0, -1.0, -1.0, 1.0])  # t, x, y, z, v, w
    assert other.reason == flight.reason == "hit_line"
    assert [c.kind for c in other.contacts] == [c.kind for c in flight.contacts]
    for mine, theirs in zip([c.after for c in flight.contacts] + [flight.end],
                            [c.after for c in other.contacts] + [other.end], strict=True):
        np.testing.assert_allclose(np.array(astuple(theirs)), half_turn * np.array(astuple(mine)), atol=1e-9)


def test_engine_space_pickles():
    from pingpong_irl.sim.physics import _air_step

    space, _ = build_space(PhysicsSettings(), velocity_func=_air_step)
    copy = pickle.loads(pickle.dumps(space))
    assert len(copy.shapes) == len(space.shapes) == 3


@pytest.mark.parametrize("field, value", [("dt", 0.0), ("dt", 0.01), ("coarse_dt", 0.0001), ("max_time", -1.0),
                                          ("table_restitution", 1.2), ("net_friction", -0.1),
                                          ("collision_slop", 0.1), ("max_travel", 0.05), ("dt", float("nan"))])
def test_nonsense_settings_are_refused(field, value):
    with pytest.raises(ScenarioError, match=field):
        PhysicsSettings(**{field: value})


def test_nonsense_starts_are_refused():
    with pytest.raises(ScenarioError, match="vx"):
        BallState(0.0, 0.0, 0.0, 0.3, float("inf"), 0.0, 0.0)
    with pytest.raises(ScenarioError, match="inside"):
        fly(BallState(0.0, 0.5, 0.0, 0.0, 1.0, 0.0, 0.0))
    with pytest.raises(ScenarioError, match="floor"):
        fly(BallState(0.0, 2.0, 0.0, -TABLE_HEIGHT, 1.0, 0.0, 0.0))

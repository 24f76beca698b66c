"""The free-flight model and the launch solver, against independent integrations."""

import numpy as np
from scipy.integrate import solve_ivp

from pingpong_irl import ballistics as b
from pingpong_irl.table import BALL_RADIUS, GRAVITY, NET_HEIGHT


def _reference_flight(p0, v0, spin, t_end):
    """Integrate the same ODE with scipy at tight tolerance (an independent integrator)."""
    def rhs(_, y):
        v = y[3:]
        a = -b.DRAG_FACTOR * np.linalg.norm(v) * v + b.MAGNUS_FACTOR * np.cross(spin, v)
        a[2] -= GRAVITY
        return np.concatenate([v, a])
    return solve_ivp(rhs, (0, t_end), np.concatenate([p0, v0]), rtol=1e-10, atol=1e-12, dense_output=True)


def test_rk4_flight_matches_solve_ivp():
    p0, v0, spin = np.array([-1.5, 0.2, 0.3]), np.array([12.0, -1.0, 2.0]), np.array([20.0, 150.0, -30.0])
    t, p, v = b.integrate(p0, v0, spin, 0.5, dt=1e-3)
    ref = _reference_flight(p0, v0, spin, 0.5).sol(t)
    assert np.max(np.abs(p - ref[:3].T)) < 1e-6
    assert np.max(np.abs(v - ref[3:].T)) < 1e-5


def test_topspin_pushes_the_ball_down_and_backspin_holds_it_up():
    spin = b.topspin_vector(np.array([[1.0, 0.0], [1.0, 0.0]]), np.array([200.0, -200.0]))
    acc = b.acceleration(np.array([[10.0, 0.0, 0.0], [10.0, 0.0, 0.0]]), spin)
    drag_only = -GRAVITY
    assert acc[0, 2] < drag_only < acc[1, 2]


def test_launched_balls_land_on_their_targets():
    rng = np.random.default_rng(0)
    n = 200
    hit = np.stack([rng.uniform(-3.0, -1.3, n), rng.uniform(-0.7, 0.7, n), rng.uniform(0.0, 0.8, n)], -1)
    target = np.stack([rng.uniform(0.2, 1.3, n), rng.uniform(-0.7, 0.7, n)], -1)
    speed = rng.uniform(4, 30, n)
    topspin = np.where(speed > 10, rng.uniform(0, 200, n), rng.uniform(-120, 80, n))
    shot = b.launch(hit, target, speed, topspin)
    ok = shot.feasible
    assert ok.mean() > 0.6
    np.testing.assert_allclose(np.linalg.norm(shot.velocity[ok], axis=-1), speed[ok])
    t, p, v = b.integrate(hit[ok], shot.velocity[ok], shot.spin[ok], 1.5, dt=2e-4)
    landing = np.argmax((p[..., 2] < BALL_RADIUS) & (v[..., 2] < 0), axis=0)
    landed = p[landing, np.arange(ok.sum()), :2]
    error = np.linalg.norm(landed - target[ok], axis=-1)
    assert np.median(error) < 0.01 and np.percentile(error, 95) < 0.03
    assert np.max(np.abs(t[landing] - shot.flight_time[ok])) < 0.01


def test_unreachable_targets_are_infeasible():
    shot = b.launch(np.array([-3.5, 0.0, 0.0]), np.array([1.3, 0.0]), 2.0, 0.0)
    assert not shot.feasible and np.isnan(shot.velocity).all()


def test_net_clearance_matches_the_integrated_path():
    hit = np.array([[-1.5, 0.0, 0.3], [-2.0, 0.1, 0.25], [-1.8, -0.3, 0.1]])
    target = np.array([[0.3, 0.0], [1.0, 0.4], [0.9, 0.5]])
    speed, topspin = np.array([40.0, 12.0, 9.0]), np.array([100.0, 80.0, 0.0])
    shot = b.launch(hit, target, speed, topspin)
    t, p, v = b.integrate(hit, shot.velocity, shot.spin, 1.0, dt=1e-4)
    at_net = np.argmax(p[..., 0] >= 0, axis=0)
    true_clearance = p[at_net, np.arange(3), 2] - BALL_RADIUS - NET_HEIGHT
    np.testing.assert_allclose(shot.net_clearance, true_clearance, atol=0.01)
    assert shot.net_clearance[0] < 0 < shot.net_clearance[1]  # a 40 m/s ball aimed short hits the net


def test_launch_broadcasts_over_candidates():
    hit = np.array([-1.8, 0.0, 0.3])
    targets = np.stack(np.meshgrid(np.linspace(0.3, 1.2, 4), np.linspace(-0.6, 0.6, 3)), -1)
    shot = b.launch(hit, targets, 12.0, 80.0)
    assert shot.velocity.shape == (3, 4, 3) and shot.feasible.all()
    assert np.all(shot.velocity[..., 0] > 0)


# --- the launch table's disk cache ------------------------------------------------------

def test_the_launch_table_passes_its_own_check_and_damaged_copies_fail_it():
    from dataclasses import replace

    from pingpong_irl.ballistics.tables import TABLE_VERSION, launch_table, launch_table_problem

    table = launch_table()
    assert launch_table_problem(table) is None
    infinite = table.flight_time.copy()
    infinite[0, 0, 0, 0] = np.inf
    cases = {
        "version": replace(table, version=TABLE_VERSION - 1),
        "grid 'speeds'": replace(table, speeds=table.speeds[:-1]),
        "'forward' has shape": replace(table, forward=table.forward[..., :3]),
        "'flight_time' holds infinite values": replace(table, flight_time=infinite),
        "no target is reachable": replace(table, elevation=np.full_like(table.elevation, np.nan)),
        "expected a LaunchTable": {"speeds": table.speeds},
    }
    for expected, damaged in cases.items():
        assert expected in launch_table_problem(damaged)


def test_a_damaged_cached_launch_table_is_rebuilt_and_replaced(tmp_path, monkeypatch):
    from dataclasses import replace

    from pingpong_irl.ballistics import tables

    good = tables.launch_table()
    builds = iter([replace(good, version=-1), good])  # the first build writes a bad entry to the cache

    def build(constants):
        return next(builds)

    monkeypatch.setenv("PINGPONG_IRL_CACHE", str(tmp_path))
    monkeypatch.setattr(tables, "_build_launch_table", build)
    first = tables.load_launch_table()
    assert first.version == tables.TABLE_VERSION and np.array_equal(first.forward, good.forward, equal_nan=True)
    again = tables.load_launch_table()  # the replaced entry is read back: no third build is asked for
    assert again.version == tables.TABLE_VERSION

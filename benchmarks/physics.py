"""Benchmark: the pymunk ball-flight engine on typical strokes, against the bare pymunk step.

Prints JSON: flights per second of :func:`pingpong_irl.sim.physics.fly` on typical strokes
(hit from behind one end line at 5–30 m/s with topspin or backspin, aimed at the far half,
flown to a hitting line 0.5 m behind the far end line), the engine's steps per second and
mean steps per flight, and as the ceiling the step rate of a bare pymunk space (the same
shapes and ball, no velocity_func, no callbacks) stepped through the same flights' step
schedules in the same run. The straightforward reference, the same engine with the fine step
everywhere, is timed on a sample, with the largest difference it makes to where flights
bounce and end. Also the number of flights whose ball passed through the net (must be 0),
for the typical strokes and for 40 m/s balls driven into the net, and, with
``--processes`` > 1, the wall-clock rate of that many worker processes against one. Rates
of one process are per CPU second by default (``--clock cpu``): the rate of a core,
whatever else the machine runs; on an idle machine the wall clock gives the same.

    python benchmarks/physics.py [--flights 2000] [--reference-flights 200] [--seed 0]
                                 [--processes 2] [--coarse-dt 0.005] [--clock cpu]

``typical_strokes``, ``run_flights`` and ``HITTING_LINE`` are importable, so that an end-to-end
benchmark can fly the same strokes.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import os
import platform
import time

import numpy as np

from pingpong_irl.ballistics import integrate, topspin_vector
from pingpong_irl.sim.physics import BallState, Flight, PhysicsSettings, build_space, fly
from pingpong_irl.table import BALL_RADIUS, HALF_LENGTH, HALF_WIDTH, NET_HEIGHT, NET_OVERHANG

HITTING_LINE = HALF_LENGTH + 0.5
"""The receiver's hitting line [m]: 0.5 m behind the far end line."""


def typical_strokes(n: int, seed: int = 0) -> list[BallState]:
    """Give ``n`` strokes hit from behind the x < 0 end line that bounce on the far half.

    Speed 5–30 m/s, topspin −100 (backspin) to 600 rad/s, hit 0.1–0.6 m above the table
    and 0.1–0.7 m behind its end line, aimed at a point of the far half; the elevation
    that reaches the target is found by bisection on the free-flight model of
    :mod:`pingpong_irl.ballistics` (vectorised), and strokes whose flight would not clear
    the net by a ball's radius are drawn again.
    """
    rng = np.random.default_rng(seed)
    found: list[BallState] = []
    while len(found) < n:
        m = 2 * (n - len(found)) + 16
        hit = np.column_stack([rng.uniform(-HALF_LENGTH - 0.7, -HALF_LENGTH - 0.1, m),
                               rng.uniform(-0.6, 0.6, m), rng.uniform(0.1, 0.6, m)])
        target = np.column_stack([rng.uniform(0.35, HALF_LENGTH - 0.1, m),
                                  rng.uniform(-HALF_WIDTH + 0.1, HALF_WIDTH - 0.1, m)])
        speed = rng.uniform(5.0, 30.0, m)
        topspin = rng.uniform(-100.0, 600.0, m)
        along = target - hit[:, :2]
        distance = np.hypot(along[:, 0], along[:, 1])
        u = along / distance[:, None]
        spin = topspin_vector(u, topspin)
        low, high = np.full(m, -0.7), np.full(m, 0.9)
        for _ in range(24):  # landing distance grows with elevation on the flat branch
            mid = 0.5 * (low + high)
            reach, _ = _landing(hit, u, speed, mid, spin)
            short = reach < distance
            low, high = np.where(short, mid, low), np.where(short, high, mid)
        elevation = 0.5 * (low + high)
        reach, clearance = _landing(hit, u, speed, elevation, spin)
        ok = (np.abs(reach - distance) < 0.01) & (clearance > BALL_RADIUS)
        velocity = speed[:, None] * np.column_stack([np.cos(elevation)[:, None] * u, np.sin(elevation)])
        for i in np.flatnonzero(ok)[: n - len(found)]:
            found.append(BallState(0.0, *hit[i], *velocity[i], *spin[i]))
    return found


def _landing(hit: np.ndarray, u: np.ndarray, speed: np.ndarray, elevation: np.ndarray,
             spin: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Give the horizontal distance to where balls first come down to the table's height, and their net clearance."""
    velocity = speed[:, None] * np.column_stack([np.cos(elevation)[:, None] * u, np.sin(elevation)])
    _, p, _ = integrate(hit, velocity, spin, duration=1.5, dt=0.002)
    below = p[..., 2] < BALL_RADIUS
    k = np.where(below.any(axis=0), below.argmax(axis=0), p.shape[0] - 1)
    cols = np.arange(hit.shape[0])
    a, b = p[k - 1, cols], p[k, cols]
    f = (a[:, 2] - BALL_RADIUS) / np.where(a[:, 2] != b[:, 2], a[:, 2] - b[:, 2], 1.0)
    land = a + f[:, None] * (b - a)
    reach = np.hypot(land[:, 0] - hit[:, 0], land[:, 1] - hit[:, 1])
    reach = np.where(below.any(axis=0), reach, np.inf)
    crossed = p[..., 0] >= 0.0
    j = np.where(crossed.any(axis=0), crossed.argmax(axis=0), 1)
    c, d = p[j - 1, cols], p[j, cols]
    g = -c[:, 0] / np.where(d[:, 0] != c[:, 0], d[:, 0] - c[:, 0], 1.0)
    clearance = c[:, 2] + g * (d[:, 2] - c[:, 2]) - BALL_RADIUS - NET_HEIGHT
    return reach, np.where(crossed.any(axis=0) & (j <= k), clearance, -np.inf)


def net_drives(n: int, seed: int = 0, speed: float = 40.0) -> list[BallState]:
    """Give ``n`` balls driven flat at ``speed`` [m/s] into the net at random heights below its top."""
    rng = np.random.default_rng(seed)
    z = rng.uniform(BALL_RADIUS + 0.002, NET_HEIGHT - 0.002, n)
    x = rng.uniform(-1.0, -0.1, n)
    y = rng.uniform(-HALF_WIDTH, HALF_WIDTH, n)
    return [BallState(0.0, x[i], y[i], z[i], speed, 0.0, 0.0) for i in range(n)]


def run_flights(starts: list[BallState], settings: PhysicsSettings = PhysicsSettings(),
                record: bool = False) -> list[Flight]:
    """Fly every start to the hitting line (one process)."""
    return [fly(start, HITTING_LINE, settings=settings, record=record) for start in starts]


def through_net(flight: Flight) -> bool:
    """Tell whether a recorded flight's ball centre crossed x = 0 below the net's top within the net's width."""
    t, x, y, z = flight.track.T
    k = np.flatnonzero(np.sign(x[:-1]) * np.sign(x[1:]) < 0)
    f = -x[k] / (x[k + 1] - x[k])
    zc, yc = z[k] + f * (z[k + 1] - z[k]), y[k] + f * (y[k + 1] - y[k])
    return bool(np.any((zc >= 0.0) & (zc < NET_HEIGHT) & (np.abs(yc) <= HALF_WIDTH + NET_OVERHANG)))


def bare_seconds(starts: list[BallState], schedules: list[np.ndarray], settings: PhysicsSettings,
                 clock=time.process_time) -> float:
    """Time the bare pymunk step through the given step schedules, a fresh bare space per flight."""
    elapsed = 0.0
    for start, dts in zip(starts, schedules, strict=True):
        space, body = build_space(settings)
        body.position, body.velocity, body.angular_velocity = (start.x, start.z), (start.vx, start.vz), -start.wy
        step, dts = space.step, [float(dt) for dt in dts]
        begin = clock()
        for dt in dts:
            step(dt)
        elapsed += clock() - begin
    return elapsed


def _distance(a, b) -> float:
    """Distance [m] between the positions of two ball states or contacts."""
    return float(np.sqrt((a.x - b.x) ** 2 + (a.y - b.y) ** 2 + (a.z - b.z) ** 2))


def _rate(args: tuple[list[BallState], PhysicsSettings]) -> float:
    """Worker: flights per CPU second of one process on its share of strokes."""
    starts, settings = args
    begin = time.process_time()
    run_flights(starts, settings)
    return len(starts) / (time.process_time() - begin)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--flights", type=int, default=2000)
    parser.add_argument("--reference-flights", type=int, default=200)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--processes", type=int, default=min(2, os.cpu_count() or 1))
    parser.add_argument("--coarse-dt", type=float, default=PhysicsSettings().coarse_dt)
    parser.add_argument("--clock", choices=("cpu", "wall"), default="cpu",
                        help="time one process by its CPU time (a core's rate, whatever else runs) or the wall")
    args = parser.parse_args()
    clock = time.process_time if args.clock == "cpu" else time.perf_counter
    load = os.getloadavg()[0]  # other work on the machine slows every figure below
    settings = PhysicsSettings(coarse_dt=args.coarse_dt)
    starts = typical_strokes(args.flights, args.seed)

    run_flights(starts[:50], settings)  # warm up
    begin = clock()
    flights = run_flights(starts, settings)
    engine_s = clock() - begin
    steps = np.array([f.steps for f in flights])

    recorded = run_flights(starts, settings, record=True)  # untimed: schedules and net crossings
    schedules = [np.diff(f.track[:-1, 0]) if f.track.shape[0] > 2 else np.zeros(0) for f in recorded]
    schedules = [np.append(dts, f.end.t - f.track[-2, 0]) for dts, f in zip(schedules, recorded, strict=True)]
    bare_s = bare_seconds(starts, schedules, settings, clock)
    bare_steps = sum(len(s) for s in schedules)

    sample = starts[: args.reference_flights]  # the straightforward reference: the fine step everywhere
    fixed = PhysicsSettings(dt=settings.dt, coarse_dt=settings.dt)
    begin = clock()
    fixed_flights = run_flights(sample, fixed)
    fixed_s = clock() - begin
    # fixed_flights covers the first flights only: zip stops with it
    end_gap = max(_distance(a.end, b.end) for a, b in zip(flights, fixed_flights, strict=False))
    bounce_gap = max(_distance(a.contacts[0], b.contacts[0]) for a, b in zip(flights, fixed_flights, strict=False)
                     if a.contacts and b.contacts)

    drives = net_drives(200, args.seed)
    drive_flights = [fly(start, HITTING_LINE, settings=settings, record=True) for start in drives]

    begin = clock()
    for _ in range(1000):
        build_space(settings)
    build_us = (clock() - begin) * 1e3

    far_bounce = [any(c.kind == "table" and c.x > 0 for c in f.contacts) for f in flights]
    durations = np.array([f.end.t for f in flights])
    result = {
        "benchmark": "physics",
        "python": platform.python_version(),
        "cores": os.cpu_count(),
        "clock": args.clock,
        "load_average_1min_at_start": load,
        "flights": len(flights),
        "seed": args.seed,
        "fine_dt_s": settings.dt,
        "coarse_dt_s": settings.coarse_dt,
        "flights_per_s": len(flights) / engine_s,
        "ms_per_flight": 1e3 * engine_s / len(flights),
        "engine_steps_per_s": float(steps.sum() / engine_s),
        "mean_steps_per_flight": float(steps.mean()),
        "max_steps_per_flight": int(steps.max()),
        "steps_per_flight_at_fixed_fine_dt": float(np.mean(durations) / settings.dt),
        "mean_flight_s": float(np.mean(durations)),
        "bare_pymunk_steps_per_s": bare_steps / bare_s,
        "bare_pymunk_steps_timed": int(bare_steps),
        "engine_to_bare_step_ratio": float(steps.sum() / engine_s) / (bare_steps / bare_s),
        "space_build_us": build_us,
        "fixed_fine_dt_reference": {"flights": len(sample), "flights_per_s": len(sample) / fixed_s,
                                    "mean_steps_per_flight": float(np.mean([f.steps for f in fixed_flights])),
                                    "speedup_of_adaptive": (len(flights) / engine_s) / (len(sample) / fixed_s),
                                    "max_end_difference_m": end_gap, "max_first_contact_difference_m": bounce_gap},
        "reasons": {r: sum(f.reason == r for f in flights) for r in ("hit_line", "floor", "timeout")},
        "far_half_bounce_fraction": float(np.mean(far_bounce)),
        "through_net": sum(through_net(f) for f in recorded),
        "net_drives_40_m_s": {"flights": len(drive_flights),
                              "net_contacts": sum(any(c.kind == "net" for c in f.contacts) for f in drive_flights),
                              "through_net": sum(through_net(f) for f in drive_flights)},
    }
    if args.processes > 1:
        shares = [(starts[i::args.processes], settings) for i in range(args.processes)]
        with multiprocessing.get_context("spawn").Pool(args.processes) as pool:
            pool.map(_rate, [(s[:20], settings) for s, _ in shares])  # warm up the workers
            begin = time.perf_counter()
            worker_rates = pool.map(_rate, shares)
            wall = time.perf_counter() - begin
        begin = time.perf_counter()
        run_flights(starts[: len(starts) // args.processes], settings)
        one = (len(starts) // args.processes) / (time.perf_counter() - begin)
        result["parallel"] = {"processes": args.processes, "wall_flights_per_s": len(starts) / wall,
                              "wall_flights_per_s_one_process": one,
                              "speedup": (len(starts) / wall) / one,
                              "worker_flights_per_cpu_s": worker_rates}
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()

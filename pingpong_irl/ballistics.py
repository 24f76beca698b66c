"""Ball flight in air: the aerodynamic constants and a vectorised model of free flight.

One model serves three users: the pymunk simulator's ``velocity_func`` (one ball, every
physics step), the simulator's planner (thousands of hypothetical shots at once) and the
sampled alternatives of relative-entropy IRL. Accelerations are

    a = −g ẑ − k_D |v| v + k_M (ω × v)

with k_D = ρ C_D A / 2m (quadratic drag) and k_M = ρ A r C_L' / 2m (Magnus lift with a
lift coefficient C_L = C_L' · r|ω|/|v|, linear in the spin ratio). Spin is constant in
flight (its decay over a 1 s flight is a few per cent and is neglected).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from .table import BALL_MASS, BALL_RADIUS, GRAVITY, NET_HEIGHT

AIR_DENSITY = 1.204
"""Density of air at 20 °C and 1 atm [kg/m³]."""
DRAG_COEFFICIENT = 0.5
"""Drag coefficient C_D of a 40 mm ball at table-tennis Reynolds numbers (≈ 0.4–0.55 measured)."""
LIFT_SLOPE = 1.2
"""C_L per unit spin ratio r|ω|/|v|: C_L ≈ 0.24 at spin ratio 0.2, within measured 0.1–0.3."""
CROSS_SECTION = math.pi * BALL_RADIUS**2
"""Frontal area A of the ball [m²]."""
DRAG_FACTOR = AIR_DENSITY * DRAG_COEFFICIENT * CROSS_SECTION / (2.0 * BALL_MASS)
"""k_D [1/m]: drag deceleration is k_D |v|²."""
MAGNUS_FACTOR = AIR_DENSITY * CROSS_SECTION * BALL_RADIUS * LIFT_SLOPE / (2.0 * BALL_MASS)
"""k_M [dimensionless]: Magnus acceleration is k_M ω × v."""
MOMENT_OF_INERTIA_FACTOR = 2.0 / 3.0
"""I = (2/3) m r² for a thin hollow sphere (the celluloid/plastic ball)."""

TABLE_RESTITUTION = 0.9
"""Normal restitution ball–table; ITTF rule 2.1.3 (30 cm drop → about 23 cm) with drag gives ≈ 0.89."""
TABLE_FRICTION = 0.25
"""Coulomb friction ball–table (measured 0.2–0.3)."""
NET_RESTITUTION = 0.2
"""Restitution ball–net: the mesh absorbs most of the ball's speed."""
NET_FRICTION = 0.4
"""Coulomb friction ball–net cord."""


def acceleration(velocity: np.ndarray, spin: np.ndarray) -> np.ndarray:
    """Give the acceleration [m/s²] of balls with ``velocity`` and ``spin`` (arrays of shape (..., 3))."""
    v = np.asarray(velocity, dtype=float)
    w = np.asarray(spin, dtype=float)
    speed = np.sqrt(np.sum(v * v, axis=-1, keepdims=True))
    acc = -DRAG_FACTOR * speed * v + MAGNUS_FACTOR * np.cross(w, v)
    acc[..., 2] -= GRAVITY
    return acc


def topspin_vector(direction_xy: np.ndarray, topspin: np.ndarray) -> np.ndarray:
    """Give the spin vector [rad/s] of a ball with ``topspin`` (backspin < 0) travelling along ``direction_xy``.

    Topspin turns about the horizontal axis z × u, u the unit direction of travel.
    """
    d = np.asarray(direction_xy, dtype=float)
    norm = np.sqrt(np.sum(d * d, axis=-1, keepdims=True))
    u = d / np.where(norm > 0, norm, 1.0)
    s = np.asarray(topspin, dtype=float)[..., None]
    return np.concatenate([-u[..., 1:2] * s, u[..., 0:1] * s, np.zeros_like(s)], axis=-1)


def integrate(position: np.ndarray, velocity: np.ndarray, spin: np.ndarray, duration: float,
              dt: float = 1e-3) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Integrate free flights (no contacts) with classical RK4; give times, positions, velocities.

    Inputs have shape (..., 3); outputs have a leading time axis of length
    ``round(duration / dt) + 1``.
    """
    p = np.array(position, dtype=float)
    v = np.array(velocity, dtype=float)
    w = np.asarray(spin, dtype=float)
    steps = int(round(duration / dt))
    positions = np.empty((steps + 1, *p.shape))
    velocities = np.empty((steps + 1, *v.shape))
    positions[0], velocities[0] = p, v
    for k in range(steps):  # a loop over time steps; every ball advances at once
        a1 = acceleration(v, w)
        a2 = acceleration(v + 0.5 * dt * a1, w)
        a3 = acceleration(v + 0.5 * dt * a2, w)
        a4 = acceleration(v + dt * a3, w)
        p = p + dt * v + dt * dt / 6.0 * (a1 + a2 + a3)
        v = v + dt / 6.0 * (a1 + 2 * a2 + 2 * a3 + a4)
        positions[k + 1], velocities[k + 1] = p, v
    return np.arange(steps + 1) * dt, positions, velocities


# --- launching a ball at a bounce target -----------------------------------------------

@dataclass(frozen=True)
class Launch:
    """How to hit a ball so that it lands at a target: one entry per requested shot.

    ``feasible`` is False (and the numbers NaN) where no flat trajectory reaches the
    target at that speed and spin (too slow to get there, or too fast to come down).
    """

    velocity: np.ndarray
    """Launch velocity (..., 3) [m/s]."""
    spin: np.ndarray
    """Spin vector (..., 3) [rad/s]."""
    elevation: np.ndarray
    """Elevation of the launch above the horizontal [rad]."""
    flight_time: np.ndarray
    """Time from the hit to the bounce [s]."""
    landing_velocity: np.ndarray
    """Velocity (..., 3) just before the bounce [m/s]."""
    net_clearance: np.ndarray
    """Height [m] of the ball's bottom above the net's top where it crosses x = 0 (< 0: into the net)."""
    feasible: np.ndarray
    """A trajectory reaches the target (it may still hit the net: see ``net_clearance``)."""


TABLE_VERSION = 1
"""Version of the launch table's grids and method (part of its cache key)."""


@dataclass(frozen=True)
class LaunchTable:
    """Elevation, flight time and landing velocity of flat shots on a grid (speed, distance, drop, topspin).

    Built once per process by integrating the flight model in the vertical plane of
    travel; ``drop`` is the height of the hit above the height of the ball's centre at
    the bounce (z_hit − r).
    """

    speeds: np.ndarray
    distances: np.ndarray
    drops: np.ndarray
    topspins: np.ndarray
    elevation: np.ndarray
    flight_time: np.ndarray
    landing_along: np.ndarray
    landing_vertical: np.ndarray
    elevations: np.ndarray
    """Grid of the forward table (speed, elevation, drop, topspin) → landing."""
    forward: np.ndarray
    """Distance, time and landing velocity (along, vertical) of each forward flight; NaN: never lands."""


def launch(hit: np.ndarray, bounce_xy: np.ndarray, speed: np.ndarray, topspin: np.ndarray | float = 0.0) -> Launch:
    """Give the launch that sends balls from ``hit`` (..., 3) to bounce at ``bounce_xy`` (..., 2).

    The flat solution (the lower of the two elevations that reach the target) at the
    given ``speed`` [m/s] and ``topspin`` [rad/s, backspin < 0]; vectorised over any shape.
    """
    hit = np.asarray(hit, dtype=float)
    target = np.asarray(bounce_xy, dtype=float)
    return launch_between(hit[..., 0], hit[..., 1], hit[..., 2], target[..., 0], target[..., 1], speed, topspin)


def launch_between(hit_x: np.ndarray, hit_y: np.ndarray, hit_z: np.ndarray, target_x: np.ndarray,
                   target_y: np.ndarray, speed: np.ndarray, topspin: np.ndarray | float = 0.0) -> Launch:
    """Give :func:`launch` for coordinates passed one by one, all broadcasting against each other.

    The planner holds hit points per situation and targets per candidate: passing them
    apart saves stacking them into (..., 3) and (..., 2) arrays first.
    """
    dx, dy = np.subtract(target_x, hit_x), np.subtract(target_y, hit_y)
    distance = np.hypot(dx, dy)
    values = _interpolator()(speed, distance, np.subtract(hit_z, BALL_RADIUS), topspin)
    elevation, flight_time, along, vertical = (values[..., k] for k in range(4))
    norm = np.where(distance > 0, distance, 1.0)
    ux, uy = dx / norm, dy / norm
    cos, sin = np.cos(elevation), np.sin(elevation)
    forward = speed * cos
    velocity = _vectors(forward * ux, forward * uy, speed * sin)
    landing = _vectors(along * ux, along * uy, vertical)
    spin = _topspin_along(ux, uy, topspin, elevation.shape)
    clearance = _net_clearance(hit_x, hit_z, target_x, distance, elevation, along, vertical)
    return Launch(velocity, spin, elevation, flight_time, landing, clearance, np.isfinite(elevation))


def _vectors(x: np.ndarray, y: np.ndarray, z: np.ndarray) -> np.ndarray:
    """Give components that broadcast against each other as one array of vectors (..., 3)."""
    out = np.empty((*np.broadcast_shapes(np.shape(x), np.shape(y), np.shape(z)), 3))
    out[..., 0], out[..., 1], out[..., 2] = x, y, z
    return out


def _topspin_along(ux: np.ndarray, uy: np.ndarray, topspin: np.ndarray | float, shape: tuple[int, ...]
                   ) -> np.ndarray:
    """Give :func:`topspin_vector` of directions (ux, uy) as arrays of ``shape`` (..., 3), without stacking."""
    norm = np.sqrt(ux * ux + uy * uy)  # the same rounding as topspin_vector's sum over the two components
    safe = np.where(norm > 0, norm, 1.0)
    spin = np.zeros((*shape, 3))
    spin[..., 0], spin[..., 1] = -(uy / safe) * topspin, ux / safe * topspin
    return spin


def landing(position: np.ndarray, velocity: np.ndarray, topspin: np.ndarray | float = 0.0
            ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Predict where balls launched from ``position`` with ``velocity`` (..., 3) come down on the table plane.

    ``topspin`` [rad/s] turns about the horizontal axis across the direction of travel
    (no sidespin). Gives (bounce point (..., 2), flight time, velocity just before the
    bounce (..., 3)); NaN where the flight leaves the table's range.
    """
    position = np.asarray(position, dtype=float)
    velocity = np.asarray(velocity, dtype=float)
    horizontal = np.hypot(velocity[..., 0], velocity[..., 1])
    speed = np.sqrt(horizontal**2 + velocity[..., 2] ** 2)
    elevation = np.arctan2(velocity[..., 2], horizontal)
    values = _forward_interpolator()(speed, elevation, position[..., 2] - BALL_RADIUS,
                                     np.asarray(topspin, dtype=float))
    direction = velocity[..., :2] / np.where(horizontal > 0, horizontal, 1.0)[..., None]
    bounce = position[..., :2] + values[..., 0:1] * direction
    landing_velocity = np.concatenate([values[..., 2:3] * direction, values[..., 3:4]], axis=-1)
    return bounce, values[..., 1], landing_velocity


def table_bounce(velocity: np.ndarray, spin: np.ndarray, restitution: float = TABLE_RESTITUTION,
                 friction: float = TABLE_FRICTION) -> tuple[np.ndarray, np.ndarray]:
    """Give (velocity, spin) just after balls bounce on the table: the rigid-ball Coulomb model.

    The normal speed is reversed and scaled by ``restitution``; friction at the contact
    point opposes its slip with an impulse of at most ``friction`` × the normal impulse,
    and stops the slip (rolling) when that suffices. Spin about z is untouched.
    """
    v = np.array(velocity, dtype=float)
    w = np.array(spin, dtype=float)
    # Velocity of the contact point (the ball's bottom, −r ẑ from its centre): v + ω × (−r ẑ).
    slip_x, slip_y = v[..., 0] + BALL_RADIUS * -w[..., 1], v[..., 1] + BALL_RADIUS * w[..., 0]
    slip_speed = np.hypot(slip_x, slip_y)
    normal = (1.0 + restitution) * np.abs(v[..., 2])
    ratio = 1.0 + 1.0 / MOMENT_OF_INERTIA_FACTOR
    impulse = np.minimum(slip_speed / ratio, friction * normal)
    safe = np.where(slip_speed > 0, slip_speed, 1.0)
    unit_x, unit_y = slip_x / safe, slip_y / safe
    v[..., 0] -= impulse * unit_x
    v[..., 1] -= impulse * unit_y
    v[..., 2] = restitution * np.abs(v[..., 2])
    # Δω = (r_b × P)/I with r_b = −r ẑ and P = −impulse · unit: (impulse / (k r)) ẑ × unit.
    turn = impulse / (MOMENT_OF_INERTIA_FACTOR * BALL_RADIUS)
    w[..., 0] += turn * -unit_y
    w[..., 1] += turn * unit_x
    return v, w


def launch_velocity(hit: np.ndarray, bounce_xy: np.ndarray, speed: np.ndarray,
                    topspin: np.ndarray | float = 0.0) -> np.ndarray:
    """Give the launch velocity (..., 3) that lands balls at ``bounce_xy``; NaN where infeasible."""
    return launch(hit, bounce_xy, speed, topspin).velocity


def _net_clearance(x0: np.ndarray, z0: np.ndarray, x1: np.ndarray, distance: np.ndarray, elevation: np.ndarray,
                   along: np.ndarray, vertical: np.ndarray) -> np.ndarray:
    """Give the ball's clearance over the net from a cubic Hermite path between hit and bounce.

    The path's height over the horizontal distance s has the launch slope at the hit and
    the landing slope at the bounce; it crosses the net where x = 0. Shots that do not
    cross the net (both ends on one side) get +inf. ``x0``, ``z0`` (hit) and ``x1``
    (bounce) broadcast against the other arrays.
    """
    with np.errstate(invalid="ignore", divide="ignore"):
        u = np.where((np.less(x0, 0) != np.less(x1, 0)), -x0 / np.subtract(x1, x0), np.nan)
        slope0 = np.tan(elevation) * distance
        slope1 = vertical / along * distance
    u2, u3 = u**2, u**3
    h00, h10 = 2 * u3 - 3 * u2 + 1, u3 - 2 * u2 + u
    h01, h11 = -2 * u3 + 3 * u2, u3 - u2
    height = h00 * z0 + h10 * slope0 + h01 * BALL_RADIUS + h11 * slope1
    return np.where(np.isnan(u), np.inf, height - BALL_RADIUS - NET_HEIGHT)


@lru_cache(maxsize=1)
def launch_table() -> LaunchTable:
    """Give the launch table: built on first use (about 3 s) and kept on disk for later processes.

    The disk cache (``joblib.Memory`` in ``$PINGPONG_IRL_CACHE``, default
    ``~/.cache/pingpong-irl``) is keyed on this module's constants, so changing one
    rebuilds it; parallel workers of a simulation then load it in milliseconds.
    """
    constants = (DRAG_FACTOR, MAGNUS_FACTOR, GRAVITY, BALL_RADIUS, TABLE_VERSION)
    return _table_memory().cache(_build_launch_table)(constants)


def _table_memory():
    """Give the disk cache of the launch table (no caching where the directory cannot be made)."""
    import os
    from pathlib import Path

    from joblib import Memory

    location = Path(os.environ.get("PINGPONG_IRL_CACHE", Path.home() / ".cache" / "pingpong-irl"))
    try:
        location.mkdir(parents=True, exist_ok=True)
    except OSError:
        return Memory(location=None, verbose=0)
    return Memory(location=location, verbose=0)


def _build_launch_table(constants: tuple) -> LaunchTable:
    """Build the launch table by integrating the flight model (``constants`` only key the cache)."""
    speeds = np.arange(1.0, 41.0, 1.0)
    elevations = np.linspace(-1.45, 1.3, 111)
    topspins = np.arange(-200.0, 301.0, 50.0)
    drops = np.round(np.arange(-0.3, 1.51, 0.1), 10)
    distances = np.round(np.arange(0.1, 5.81, 0.1), 10)
    levels = -drops  # heights (relative to the hit) at which the ball's centre meets the table plane
    crossings = _descending_crossings(speeds, elevations, topspins, levels)
    shape = (len(speeds), len(distances), len(drops), len(topspins))
    tables = {name: np.full(shape, np.nan) for name in ("elevation", "flight_time", "along", "vertical")}
    for i, j, k in np.ndindex(len(speeds), len(topspins), len(drops)):  # 9k tiny inversions, once
        reach = crossings["s"][i, :, k, j]
        ok = np.isfinite(reach)
        if ok.sum() < 2:
            continue
        first = int(np.argmax(ok))
        last = first + int(np.argmin(ok[first:])) if not ok[first:].all() else len(ok)
        branch = reach[first:last]
        top = first + int(np.nanargmax(branch)) + 1  # the rising part: distance grows with elevation
        rising = slice(first, top)
        s_rise = reach[rising]
        keep = np.concatenate([[True], np.diff(s_rise) > 0])
        if keep.sum() < 2:
            continue
        s_rise = s_rise[keep]
        inside = (distances >= s_rise[0]) & (distances <= s_rise[-1])
        for name, source in (("elevation", np.broadcast_to(elevations[:, None], crossings["t"].shape[1:3])[:, k]),
                             ("flight_time", crossings["t"][i, :, k, j]),
                             ("along", crossings["vs"][i, :, k, j]),
                             ("vertical", crossings["vz"][i, :, k, j])):
            values = np.asarray(source)[rising][keep]
            tables[name][i, inside, k, j] = np.interp(distances[inside], s_rise, values)
    forward = np.stack([crossings[key] for key in ("s", "t", "vs", "vz")], axis=-1)
    return LaunchTable(speeds, distances, drops, topspins, tables["elevation"], tables["flight_time"],
                       tables["along"], tables["vertical"], elevations, forward)


class GridLookup:
    """Multilinear interpolation of vector values on a rectilinear grid; NaN outside it.

    The same arithmetic as scipy's ``RegularGridInterpolator(method="linear",
    bounds_error=False, fill_value=nan)`` (cell search, normalised distances, corner
    weights multiplied and summed in the same order, so the values are the same), in a
    few whole-array operations: the planner calls it thousands of times on small arrays,
    where scipy's per-call and per-corner overhead dominated.
    """

    def __init__(self, grid: tuple[np.ndarray, ...], values: np.ndarray):
        self.grid = tuple(np.asarray(axis, dtype=float) for axis in grid)
        self.interior = tuple(axis[1:-1] for axis in self.grid)
        """Inner nodes: searching them gives the cell index clipped to the grid's cells in one call."""
        shape = tuple(len(axis) for axis in self.grid)
        self.flat = np.ascontiguousarray(values, dtype=float).reshape(math.prod(shape), -1)
        self.strides = [math.prod(shape[k + 1:]) for k in range(len(shape))]
        corners = np.array(list(itertools.product((0, 1), repeat=len(shape))))
        self.offsets = corners @ np.array(self.strides)
        """Flat-index offset of every cell corner, in scipy's order (last axis fastest)."""
        self.expand = [(slice(None),) * k + (None,) for k in range(len(shape))]
        """Index that opens a new corner axis after the first k (for the outer product of the weights)."""

    def __call__(self, *coordinates: np.ndarray) -> np.ndarray:
        """Give the interpolated values (*broadcast shape, m) at the points given axis by axis."""
        shape = np.broadcast(*coordinates).shape
        base = 0
        weights = None
        outside = False
        for axis, inner, x, stride, expand in zip(self.grid, self.interior, coordinates, self.strides, self.expand):
            index = np.searchsorted(inner, x, side="right")  # lower node of the cell, 0 … n − 2
            low = axis[index]
            pair = np.empty((2, *shape))  # weights of the cell's lower and upper corner on this axis
            np.divide(np.subtract(x, low), axis[index + 1] - low, out=pair[1, ...])
            np.subtract(1, pair[1], out=pair[0, ...])
            weights = pair if weights is None else weights[expand] * pair
            base = base + index * stride
            outside = outside | (np.less(x, axis[0]) | np.greater(x, axis[-1]))  # NaN comes out NaN by itself
        corners = np.take(self.flat, base + self.offsets.reshape(-1, *(1,) * len(shape)), axis=0)
        corners *= weights.reshape(len(self.offsets), *shape, 1)
        value = np.add.reduce(corners, axis=0, initial=0.0)
        return np.where(np.asarray(outside)[..., None], np.nan, value)


@lru_cache(maxsize=1)
def _interpolator() -> GridLookup:
    """Give one linear interpolator of the four launch-table quantities (NaN outside the table)."""
    table = launch_table()
    values = np.stack([table.elevation, table.flight_time, table.landing_along, table.landing_vertical], axis=-1)
    return GridLookup((table.speeds, table.distances, table.drops, table.topspins), values)


@lru_cache(maxsize=1)
def _forward_interpolator() -> GridLookup:
    """Give a linear interpolator of the forward flights (distance, time, landing velocity)."""
    table = launch_table()
    return GridLookup((table.speeds, table.elevations, table.drops, table.topspins), table.forward)


def _descending_crossings(speeds: np.ndarray, elevations: np.ndarray, topspins: np.ndarray,
                          levels: np.ndarray, dt: float = 0.002, duration: float = 2.0) -> dict[str, np.ndarray]:
    """Integrate every (speed, elevation, topspin) flight in its vertical plane and record, for
    each level (descending, evenly spaced), where it crosses: distance s, time t, velocity (vs, vz).

    Arrays have shape (speeds, elevations, levels, topspins); NaN where a level is never crossed.
    """
    V, E, W = np.meshgrid(speeds, elevations, topspins, indexing="ij")
    vs, vz, spin = (V * np.cos(E)).ravel(), (V * np.sin(E)).ravel(), W.ravel()
    n, m = vs.size, levels.size
    s = np.zeros(n)
    z = np.zeros(n)
    step = levels[0] - levels[1]  # levels run from highest to lowest
    top = levels[0]
    out = {key: np.full((n, m), np.nan) for key in ("s", "t", "vs", "vz")}
    rows = np.arange(n)

    def accel(a_vs: np.ndarray, a_vz: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        speed = np.sqrt(a_vs * a_vs + a_vz * a_vz)
        return (-DRAG_FACTOR * speed * a_vs + MAGNUS_FACTOR * spin * a_vz,
                -GRAVITY - DRAG_FACTOR * speed * a_vz - MAGNUS_FACTOR * spin * a_vs)

    def band(height: np.ndarray) -> np.ndarray:  # index of the lowest level at or above each height
        return np.floor((top - height) / step).astype(np.int64)

    previous_band = band(z)
    for k in range(int(round(duration / dt))):  # a loop over time steps; all flights advance at once
        a1 = accel(vs, vz)
        a2 = accel(vs + 0.5 * dt * a1[0], vz + 0.5 * dt * a1[1])
        a3 = accel(vs + 0.5 * dt * a2[0], vz + 0.5 * dt * a2[1])
        a4 = accel(vs + dt * a3[0], vz + dt * a3[1])
        s_new = s + dt * vs + dt * dt / 6.0 * (a1[0] + a2[0] + a3[0])
        z_new = z + dt * vz + dt * dt / 6.0 * (a1[1] + a2[1] + a3[1])
        vs_new = vs + dt / 6.0 * (a1[0] + 2 * a2[0] + 2 * a3[0] + a4[0])
        vz_new = vz + dt / 6.0 * (a1[1] + 2 * a2[1] + 2 * a3[1] + a4[1])
        new_band = band(z_new)
        for extra in range(4):  # levels crossed in this step (at most a few at 2 ms)
            level_index = previous_band + 1 + extra
            crossed = (new_band >= level_index) & (vz_new < 0) & (level_index >= 0) & (level_index < m)
            if not crossed.any():
                break
            r, j = rows[crossed], level_index[crossed]
            fresh = np.isnan(out["s"][r, j])
            r, j = r[fresh], j[fresh]
            fraction = (z[r] - levels[j]) / (z[r] - z_new[r])
            out["s"][r, j] = s[r] + fraction * (s_new[r] - s[r])
            out["t"][r, j] = (k + fraction) * dt
            out["vs"][r, j] = vs[r] + fraction * (vs_new[r] - vs[r])
            out["vz"][r, j] = vz[r] + fraction * (vz_new[r] - vz[r])
        previous_band = new_band
        s, z, vs, vz = s_new, z_new, vs_new, vz_new
        if (z < levels[-1] - step).all():
            break
    shape = (*V.shape[:2], V.shape[2], m)
    return {key: value.reshape(shape).transpose(0, 1, 3, 2) for key, value in out.items()}

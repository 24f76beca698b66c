"""The launch table: flat shots integrated once on a grid, kept on disk, checked before use.

:func:`launch_table` gives, for every (speed, distance, drop, topspin) on a grid, the
elevation, flight time and landing velocity of the flat shot that covers the distance,
and the forward flights (speed, elevation, drop, topspin) → landing that it is inverted
from. Building it integrates every flight of the grid (about 3 s); the result is kept in
a ``joblib.Memory`` disk cache and checked (version, grids, shapes, finite values) each
time it is loaded: a damaged or stale entry is rebuilt.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

from ..table import BALL_RADIUS, GRAVITY
from .flight import DRAG_FACTOR, MAGNUS_FACTOR

TABLE_VERSION = 2
"""Version of the launch table's grids, method and layout (part of its cache key, checked on loading)."""
SPEEDS = np.arange(1.0, 41.0, 1.0)
"""Launch speeds of the grid [m/s]."""
ELEVATIONS = np.linspace(-1.45, 1.3, 111)
"""Launch elevations of the forward flights [rad]."""
TOPSPINS = np.arange(-200.0, 301.0, 50.0)
"""Topspins of the grid [rad/s] (backspin < 0)."""
DROPS = np.round(np.arange(-0.3, 1.51, 0.1), 10)
"""Heights of the hit above the ball's centre at the bounce [m]."""
DISTANCES = np.round(np.arange(0.1, 5.81, 0.1), 10)
"""Horizontal distances from the hit to the bounce [m]."""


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
    version: int = TABLE_VERSION
    """:data:`TABLE_VERSION` of the code that built it."""


@lru_cache(maxsize=1)
def launch_table() -> LaunchTable:
    """Give the launch table: built on first use (about 3 s) and kept on disk for later processes.

    The disk cache (``joblib.Memory`` in ``$PINGPONG_IRL_CACHE``, default
    ``~/.cache/pingpong-irl``) is keyed on the flight constants and :data:`TABLE_VERSION`,
    so changing one rebuilds it; parallel workers of a simulation then load it in
    milliseconds. See :func:`load_launch_table`.
    """
    return load_launch_table()


def load_launch_table() -> LaunchTable:
    """Give the launch table from the disk cache, building it when it is missing and rebuilding it when invalid.

    A cached table is used only when :func:`launch_table_problem` finds nothing wrong
    with it (a damaged file, or one written by other code, is rebuilt and replaced).
    """
    constants = (DRAG_FACTOR, MAGNUS_FACTOR, GRAVITY, BALL_RADIUS, TABLE_VERSION)
    build = _table_memory().cache(_build_launch_table)
    table = build(constants)
    if launch_table_problem(table) is None:
        return table
    table = build.call(constants)[0]
    problem = launch_table_problem(table)
    if problem is not None:  # a freshly built table must pass: the build itself is wrong
        raise RuntimeError(f"launch table: {problem} in a freshly built table; expected a valid table.")
    return table


def launch_table_problem(table) -> str | None:
    """Give what is wrong with a (cached) launch table, or None when it is fit for use.

    Checked: the type and :data:`TABLE_VERSION`, the grids (the module's own), the shape
    of every value array, finite values wherever a value is present (NaN marks an
    unreachable target or a flight that never lands), and that some targets are reachable.
    """
    if not isinstance(table, LaunchTable):
        return f"expected a LaunchTable, got {type(table).__name__}"
    if table.version != TABLE_VERSION:
        return f"version {table.version!r}, expected {TABLE_VERSION}"
    for name, expected in (("speeds", SPEEDS), ("distances", DISTANCES), ("drops", DROPS), ("topspins", TOPSPINS),
                           ("elevations", ELEVATIONS)):
        grid = getattr(table, name)
        if not (isinstance(grid, np.ndarray) and grid.shape == expected.shape and np.array_equal(grid, expected)):
            return f"grid '{name}' differs from the module's grid"
    launch_shape = (len(SPEEDS), len(DISTANCES), len(DROPS), len(TOPSPINS))
    forward_shape = (len(SPEEDS), len(ELEVATIONS), len(DROPS), len(TOPSPINS), 4)
    for name in ("elevation", "flight_time", "landing_along", "landing_vertical", "forward"):
        values = getattr(table, name)
        shape = forward_shape if name == "forward" else launch_shape
        if not (isinstance(values, np.ndarray) and values.shape == shape and values.dtype == np.float64):
            return f"'{name}' has shape {getattr(values, 'shape', None)}, expected float values of shape {shape}"
        if np.isinf(values).any():
            return f"'{name}' holds infinite values"
    if not np.isfinite(table.elevation).any():
        return "no target is reachable"
    return None


def _table_memory():
    """Give the disk cache of the launch table (no caching where the directory cannot be made)."""
    from joblib import Memory

    location = Path(os.environ.get("PINGPONG_IRL_CACHE", Path.home() / ".cache" / "pingpong-irl"))
    try:
        location.mkdir(parents=True, exist_ok=True)
    except OSError:
        return Memory(location=None, verbose=0)
    return Memory(location=location, verbose=0)


def _build_launch_table(constants: tuple) -> LaunchTable:
    """Build the launch table by integrating the flight model (``constants`` only key the cache)."""
    speeds, elevations, topspins, drops, distances = (grid.copy() for grid in (SPEEDS, ELEVATIONS, TOPSPINS, DROPS,
                                                                                DISTANCES))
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
                       tables["along"], tables["vertical"], elevations, forward, TABLE_VERSION)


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

"""Aiming a ball: the launch that lands it on a target, and where a launched ball comes down.

Both read the launch table (:mod:`.tables`) through linear interpolation
(:class:`.grid.GridLookup`), vectorised over any number of shots: the planner asks for
thousands at once.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ..table import BALL_RADIUS, NET_HEIGHT
from .grid import GridLookup
from .tables import launch_table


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

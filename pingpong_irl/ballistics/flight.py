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

import math

import numpy as np

from ..table import BALL_MASS, BALL_RADIUS, GRAVITY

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

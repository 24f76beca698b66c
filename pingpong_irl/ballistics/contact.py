"""The ball's contacts with the table and the net: their constants and the rigid-ball bounce.

The pymunk engine (:mod:`pingpong_irl.sim.contacts`) gives its table and net these
constants; :func:`table_bounce` is the same contact model, vectorised, for the planner
and the test helpers.
"""

from __future__ import annotations

import numpy as np

from ..table import BALL_RADIUS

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

"""One ball in air, scalar: its velocity and displacement over a time step of free flight.

This is the engine's counterpart of :func:`pingpong_irl.ballistics.integrate` for a single
ball inside a pymunk ``velocity_func``: the same acceleration

    a = −g ẑ − k_D |v| v + k_M (ω × v)

in the full 3D velocity and spin, with the constants of :mod:`pingpong_irl.ballistics`,
written out in plain floats because a numpy call per physics step costs more than the step.
The air acceleration depends on the velocity and spin only, never on the position, so the
velocity can be advanced on its own (forwards or backwards in time) and the position
follows from it (see :mod:`pingpong_irl.sim.physics`).
"""

from __future__ import annotations

import math

from ..ballistics import DRAG_FACTOR, MAGNUS_FACTOR
from ..table import GRAVITY

_sqrt = math.sqrt


def advance(vx: float, vy: float, vz: float, wx: float, wy: float, wz: float,
            h: float) -> tuple[float, float, float, float, float, float]:
    """Give the velocity after ``h`` seconds of free flight and the mean velocity over them [m/s].

    One classical RK4 step of the flight x'' = a(x') with the spin (wx, wy, wz) [rad/s]
    constant: the first three values are the velocity at the end, the last three the
    displacement divided by ``h`` (the chord velocity that moves the ball to its exact
    end position in one straight step). ``h`` may be negative (the velocity some time
    earlier). The local errors are O(h⁵): below a micrometre for h ≤ 10 ms at
    table-tennis speeds.
    """
    kd = DRAG_FACTOR
    mx, my, mz = MAGNUS_FACTOR * wx, MAGNUS_FACTOR * wy, MAGNUS_FACTOR * wz
    g = GRAVITY
    half = 0.5 * h

    s = _sqrt(vx * vx + vy * vy + vz * vz)
    ax1 = my * vz - mz * vy - kd * s * vx
    ay1 = mz * vx - mx * vz - kd * s * vy
    az1 = mx * vy - my * vx - kd * s * vz - g

    ux, uy, uz = vx + half * ax1, vy + half * ay1, vz + half * az1
    s = _sqrt(ux * ux + uy * uy + uz * uz)
    ax2 = my * uz - mz * uy - kd * s * ux
    ay2 = mz * ux - mx * uz - kd * s * uy
    az2 = mx * uy - my * ux - kd * s * uz - g

    ux, uy, uz = vx + half * ax2, vy + half * ay2, vz + half * az2
    s = _sqrt(ux * ux + uy * uy + uz * uz)
    ax3 = my * uz - mz * uy - kd * s * ux
    ay3 = mz * ux - mx * uz - kd * s * uy
    az3 = mx * uy - my * ux - kd * s * uz - g

    ux, uy, uz = vx + h * ax3, vy + h * ay3, vz + h * az3
    s = _sqrt(ux * ux + uy * uy + uz * uz)
    ax4 = my * uz - mz * uy - kd * s * ux
    ay4 = mz * ux - mx * uz - kd * s * uy
    az4 = mx * uy - my * ux - kd * s * uz - g

    sixth = h / 6.0
    return (vx + sixth * (ax1 + 2.0 * (ax2 + ax3) + ax4),
            vy + sixth * (ay1 + 2.0 * (ay2 + ay3) + ay4),
            vz + sixth * (az1 + 2.0 * (az2 + az3) + az4),
            vx + sixth * (ax1 + ax2 + ax3),
            vy + sixth * (ay1 + ay2 + ay3),
            vz + sixth * (az1 + az2 + az3))


def acceleration_bound(speed: float, spin: float) -> float:
    """Give an upper bound [m/s²] on the air acceleration of a ball at ``speed`` [m/s] with ``spin`` [rad/s].

    g + k_D |v|² + k_M |ω||v|, with 10 % to spare for the change of speed within a step.
    """
    return 1.1 * (GRAVITY + DRAG_FACTOR * speed * speed + MAGNUS_FACTOR * spin * speed)

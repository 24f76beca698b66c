"""What the engine's parts share: the ball's state and the engine's settings.

:mod:`.contacts` (the pymunk space and its collision callbacks) and :mod:`.physics` (the
flight loop) both use these types; keeping them here lets each import them without
importing the other.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..ballistics import NET_FRICTION, NET_RESTITUTION, TABLE_FRICTION, TABLE_RESTITUTION
from ..errors import ScenarioError
from ..table import BALL_RADIUS

__all__ = ["BallState", "PhysicsSettings"]


@dataclass(frozen=True)
class BallState:
    """The ball at one moment: time [s], centre [m], velocity [m/s] and spin [rad/s], project frame."""

    t: float
    x: float
    y: float
    z: float
    vx: float
    vy: float
    vz: float
    wx: float = 0.0
    wy: float = 0.0
    wz: float = 0.0

    def __post_init__(self) -> None:
        for name in ("t", "x", "y", "z", "vx", "vy", "vz", "wx", "wy", "wz"):
            if not math.isfinite(getattr(self, name)):
                raise ScenarioError(f"BallState field {name!r} is {getattr(self, name)!r}; expected a finite number.")


@dataclass(frozen=True)
class PhysicsSettings:
    """Step sizes, limits and contact constants of the engine; validated on construction."""

    dt: float = 0.0005
    """Fine step [s], used wherever the ball could touch the table or the net within a step."""
    coarse_dt: float = 0.005
    """Longest step [s] in open air. Accuracy allows 0.02 s (RK4 chords); 0.005 keeps recorded
    tracks at 200 Hz or more, like the TT3D recordings (~180 Hz)."""
    max_travel: float = BALL_RADIUS / 2
    """Longest distance [m] the ball may move in a fine step: fast balls get shorter steps."""
    max_time: float = 3.0
    """Longest flight [s] before it ends as "timeout"."""
    collision_slop: float = 1e-4
    """pymunk's allowed overlap [m] (its default 0.1 is meant for pixels)."""
    table_restitution: float = TABLE_RESTITUTION
    table_friction: float = TABLE_FRICTION
    net_restitution: float = NET_RESTITUTION
    net_friction: float = NET_FRICTION
    table_thickness: float = 0.05
    """Depth [m] of the table's box: thick, so that no ball passes through it."""
    net_thickness: float = 0.004
    """Depth [m] of the net's box along x: its top cord and binding are a few millimetres."""

    def __post_init__(self) -> None:
        def need(ok: bool, name: str, expected: str) -> None:
            if not ok:
                raise ScenarioError(f"PhysicsSettings field {name!r} is {getattr(self, name)!r}; expected {expected}.")

        for name in ("dt", "coarse_dt", "max_travel", "max_time", "collision_slop", "table_restitution",
                     "table_friction", "net_restitution", "net_friction", "table_thickness", "net_thickness"):
            value = getattr(self, name)
            need(isinstance(value, (int, float)) and math.isfinite(value), name, "a finite number")
        need(0.0 < self.dt <= 0.001, "dt", "a step in (0, 0.001] s")
        need(self.dt <= self.coarse_dt <= 0.02, "coarse_dt", "a step in [dt, 0.02] s")
        need(0.0 < self.max_travel <= BALL_RADIUS, "max_travel", f"a distance in (0, {BALL_RADIUS}] m")
        need(self.max_time > 0.0, "max_time", "a positive time in s")
        need(0.0 <= self.collision_slop <= 0.001, "collision_slop", "an overlap in [0, 0.001] m")
        for name in ("table_restitution", "net_restitution"):
            need(0.0 <= getattr(self, name) <= 1.0, name, "a restitution in [0, 1]")
        for name in ("table_friction", "net_friction"):
            need(getattr(self, name) >= 0.0, name, "a friction coefficient ≥ 0")
        need(self.table_thickness >= BALL_RADIUS, "table_thickness", f"a depth ≥ {BALL_RADIUS} m")
        need(0.0 < self.net_thickness <= 0.05, "net_thickness", "a depth in (0, 0.05] m")

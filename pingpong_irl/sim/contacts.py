"""The ball's contacts with the table and the net: the pymunk space, its collision callbacks,
and the state of a flight that they share with the engine's ``velocity_func``.

The side view (x along the table, z up) is the pymunk plane: pymunk x = project x, pymunk
y = project z. The table is a thick static box whose top is the playing surface; the net a
thin static box standing on it at x = 0. Contact restitution and friction in pymunk are the
product of both shapes' values, so the ball's shape has 1.0 for both and the table and net
carry the constants of :mod:`pingpong_irl.ballistics`.

A contact is found after the ball has penetrated. ``begin`` therefore moves the start of the
collision back to the moment of touching (depth / normal speed earlier) and gives the ball
the velocity it had then, so that pymunk's impulses act on the velocity at the touch;
:func:`settle` then records the contact and places the ball where it would be had it
bounced at that moment. Contacts are ignored where the ball is beside the surface
(|y| > W for the table, |y| > W + NET_OVERHANG for the net) at that moment.

Friction is isotropic Coulomb friction on the slip of the contact point, shared between
the two tangent directions: pymunk resolves the in-plane part (vx with the spin wy) with
its friction set to μ·|u_t|/|u| in ``pre_solve``, and ``post_solve`` resolves the lateral
part (vy with wx, and wz on a tilted normal) with μ·|u_y|/|u| and the same normal
impulse, u = (u_t, u_y) being the slip. As the slip of a sphere keeps its direction while
friction acts, this is the rigid-ball Coulomb model exactly (see :mod:`.physics`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pymunk
from pymunk._chipmunk import lib as _cp

from ..ballistics import MOMENT_OF_INERTIA_FACTOR
from ..table import BALL_MASS, BALL_RADIUS, GRAVITY, HALF_LENGTH, HALF_WIDTH, NET_HEIGHT, NET_OVERHANG, TABLE_HEIGHT
from .air import advance
from .state import BallState, PhysicsSettings

BALL, TABLE, NET = 1, 2, 3
"""pymunk collision types of the ball, the table and the net."""
MOMENT = MOMENT_OF_INERTIA_FACTOR * BALL_MASS * BALL_RADIUS**2
"""Moment of inertia of the ball about its centre [kg m²]."""
EFFECTIVE_MASS = 1.0 / (1.0 / BALL_MASS + BALL_RADIUS**2 / MOMENT)
"""Mass [kg] that a tangential impulse at the contact point sees: slip changes by J / this."""
INDEX_FATTENING = float(np.float32(0.1))
"""chipmunk's ``0.1f``: how much its shape index fattens a moving body's box (see :func:`leaf_box`)."""
FAR_MARGIN = 0.001
"""Clearance [m] beyond touching in the plane at which a ball is certainly not in contact for the engine."""


@dataclass(frozen=True)
class Surface:
    """What the collision callbacks need to know of a surface (passed as the handler's data)."""

    kind: str
    """"table" or "net"."""
    friction: float
    """Coulomb friction ball–surface."""
    half_width: float
    """The surface exists for |y| up to this [m]."""


class FlightState:
    """Everything a flight carries beside the pymunk body (one per flight; no globals).

    Times [s], lengths [m], speeds [m/s], spins [rad/s]. Between steps: ``t`` is the time
    of the body's position and ``y``; ``dt`` the coming step; ``cx, cy, cz`` its chord
    velocity (the body's velocity is (cx, cz)); ``ux, uy, uz`` the ball's true velocity at
    the end of that step; ``wy`` mirrors the body's spin. Also the step limits, the
    surfaces, the contacts and the outcome.
    """

    __slots__ = ("t", "y", "ux", "uy", "uz", "cx", "cy", "cz", "wx", "wy", "wz", "dt", "steps", "pending",
                 "lateral_share", "contacts", "track", "reason", "end", "armed", "stop_x", "stop_sign", "meet", "t_max",
                 "floor_z", "fine", "coarse", "max_travel", "table_box", "net_box", "x", "z", "clear", "coast",
                 "persistence", "far_box", "leaf", "index", "solved")

    def __init__(self, settings: PhysicsSettings, start: BallState, stop_x: float | None, record: bool,
                 meet: Callable | None = None) -> None:
        self.t, self.y = start.t, start.y
        self.ux, self.uy, self.uz = start.vx, start.vy, start.vz
        self.cx, self.cy, self.cz = start.vx, start.vy, start.vz
        self.wx, self.wy, self.wz = start.wx, start.wy, start.wz
        self.dt = settings.dt
        self.steps = 0
        self.pending: list[tuple[str, float, float, float, float]] = []
        self.lateral_share: dict[str, float] = {}
        self.contacts: list[tuple] = []
        self.track: list[tuple[float, float, float, float]] | None = [] if record else None
        self.reason: str | None = None
        self.end: tuple | None = None
        self.armed = False
        self.stop_x = 0.0 if stop_x is None else float(stop_x)
        self.stop_sign = 0.0 if stop_x is None else math.copysign(1.0, stop_x)
        self.meet = meet
        self.t_max = start.t + settings.max_time
        self.floor_z = -TABLE_HEIGHT + BALL_RADIUS
        self.fine, self.coarse, self.max_travel = settings.dt, settings.coarse_dt, settings.max_travel
        r, half_net = BALL_RADIUS, 0.5 * settings.net_thickness
        # The surfaces grown by the ball's radius: the ball's centre must enter one to touch.
        self.table_box = (-HALF_LENGTH - r, HALF_LENGTH + r, -settings.table_thickness - r, r, HALF_WIDTH)
        self.net_box = (-half_net - r, half_net + r, -r, NET_HEIGHT + r, HALF_WIDTH + NET_OVERHANG)
        # Coasting (see :mod:`.physics`): the ball's plane position at the start of a coasting step; how many
        # steps in a row have ended clear of both surfaces in the plane, whatever y; the engine's arbiter
        # persistence in steps (set by the flight from its space); and the plane boxes, grown by a
        # millimetre more, outside which the engine cannot find a contact.
        self.x, self.z = start.x, start.z
        self.coast = False
        self.persistence = self.clear = 3
        m = FAR_MARGIN
        self.far_box = (self.table_box[0] - m, self.table_box[1] + m, self.table_box[2] - m, self.table_box[3] + m,
                        self.net_box[0] - m, self.net_box[1] + m, self.net_box[2] - m, self.net_box[3] + m)
        self.leaf = (0.0, 0.0, 0.0, 0.0)  # the engine's box for the ball in its shape index (leaf_box); set by fly()
        self.index: tuple = ()  # chipmunk's space and ball shape, to re-file the ball in the index; set by fly()
        self.solved: list[tuple] = []  # (arbiter, surface) solved in this engine step, for lateral_friction after it

    def far(self, x: float, z: float) -> bool:
        """Tell whether a ball centred at (x, z) in the plane is clear of the table and the net, whatever its y."""
        tx0, tx1, tz0, tz1, nx0, nx1, nz0, nz1 = self.far_box
        return (x < tx0 or x > tx1 or z < tz0 or z > tz1) and (x < nx0 or x > nx1 or z < nz0 or z > nz1)


def build_space(settings: PhysicsSettings, velocity_func: Callable | None = None) -> tuple[pymunk.Space, pymunk.Body]:
    """Give a fresh pymunk space with the table, the net and the ball, and the ball's body.

    With a ``velocity_func`` the ball gets it and the contact callbacks are installed;
    without, the space is bare (pymunk's own gravity, no callbacks), the ceiling of what a
    step can cost. Every callback is a module-level function, so the space pickles.
    """
    space = pymunk.Space()
    space.gravity = (0.0, -GRAVITY)  # used by the bare space; the engine's velocity_func applies its own
    space.collision_slop = settings.collision_slop
    # No push-out of overlaps: settle() puts the ball where its bounce would have put it, and
    # pymunk's push-out velocity, applied over the next (possibly long) step, would move it again.
    space.collision_bias = 1.0
    static = space.static_body
    top, half_net = settings.table_thickness, 0.5 * settings.net_thickness
    table = pymunk.Poly(static, [(-HALF_LENGTH, -top), (HALF_LENGTH, -top), (HALF_LENGTH, 0.0), (-HALF_LENGTH, 0.0)])
    net = pymunk.Poly(static, [(-half_net, 0.0), (half_net, 0.0), (half_net, NET_HEIGHT), (-half_net, NET_HEIGHT)])
    table.elasticity, table.friction, table.collision_type = settings.table_restitution, settings.table_friction, TABLE
    net.elasticity, net.friction, net.collision_type = settings.net_restitution, settings.net_friction, NET
    body = pymunk.Body(BALL_MASS, MOMENT)
    ball = pymunk.Circle(body, BALL_RADIUS)
    ball.elasticity, ball.friction, ball.collision_type = 1.0, 1.0, BALL
    space.add(table, net, body, ball)
    if velocity_func is not None:
        body.velocity_func = velocity_func
        for kind, shape_type, friction, half_width in (
                ("table", TABLE, settings.table_friction, HALF_WIDTH),
                ("net", NET, settings.net_friction, HALF_WIDTH + NET_OVERHANG)):
            space.on_collision(BALL, shape_type, begin=_touch, pre_solve=_share_friction,
                               post_solve=_lateral_friction, data=Surface(kind, friction, half_width))
    return space, body


def leaf_box(x: float, z: float, vx: float, vz: float) -> tuple[float, float, float, float]:
    """Give the box (left, bottom, right, top) [m] chipmunk's shape index files a ball at (x, z) moving at (vx, vz) in.

    The index (a bounding-box tree) re-files the ball only when its own box leaves this
    one, fattened by a tenth of its size and a tenth of a second of travel; which static
    shapes it pairs the ball with, and so the order of two simultaneous contacts, date
    from that moment. These are chipmunk's float operations (its ``0.1f`` is a float32).
    """
    r, coef = BALL_RADIUS, INDEX_FATTENING
    left, bottom, right, top = x - r, z - r, x + r, z + r
    ex, ez = (right - left) * coef, (top - bottom) * coef
    wx, wz = vx * coef, vz * coef
    return (left + (-ex if -ex < wx else wx), bottom + (-ez if -ez < wz else wz),
            right + (ex if ex > wx else wx), top + (ez if ez > wz else wz))


def time_to_contact(s: FlightState, x: float, y: float, z: float, vx: float, vy: float, vz: float,
                    slack: float) -> float:
    """Give a lower bound [s] on the time before the ball at (x, y, z) can touch the table or the net.

    Per surface, the ball must close every gap between its centre and the grown box: along
    each axis the gap is covered no faster than the approach speed plus ``slack`` (a bound
    on how much the velocity can change within a step), so the slowest axis bounds the time.
    """
    # Approach speeds toward +x, −x, +z, −z and toward the centre line, each with the slack.
    right, left = (vx if vx > 0.0 else 0.0) + slack, (-vx if vx < 0.0 else 0.0) + slack
    up, down = (vz if vz > 0.0 else 0.0) + slack, (-vz if vz < 0.0 else 0.0) + slack
    inward = (-vy if y > 0.0 else vy)
    inward = (inward if inward > 0.0 else 0.0) + slack
    ay = abs(y)
    best = math.inf
    for x0, x1, z0, z1, half_width in (s.table_box, s.net_box):
        t = (x0 - x) / right if x < x0 else (x - x1) / left if x > x1 else 0.0
        tz = (z0 - z) / up if z < z0 else (z - z1) / down if z > z1 else 0.0
        if tz > t:
            t = tz
        if ay > half_width and (ay - half_width) / inward > t:
            t = (ay - half_width) / inward
        if t < best:
            best = t
    return best


def overlaps(s: FlightState, x: float, y: float, z: float) -> bool:
    """Tell whether a ball centred at (x, y, z) is inside the table or the net."""
    r = BALL_RADIUS
    for x0, x1, z0, z1, half_width in (s.table_box, s.net_box):
        dx = max(x0 + r - x, 0.0, x - x1 + r)
        dz = max(z0 + r - z, 0.0, z - z1 + r)
        if abs(y) <= half_width and dx * dx + dz * dz < r * r:
            return True
    return False


def settle(s: FlightState, body: pymunk.Body) -> tuple[float, ...]:
    """Finish the contacts begun in the last step; give the ball's (x, y, z, vx, vy, vz) at its end.

    pymunk's impulses (and :func:`_lateral_friction`) have acted on the velocity at the
    moment of touching, so the body's velocity is the velocity just after the contact.
    The contacts are recorded with it, and the ball is put where it would be at the end of
    the step had it bounced at the touch (instead of rebounding from deep in the surface).
    """
    vx, vz = body.velocity
    vy = s.cy
    after = (vx, vy, vz, s.wx, s.wy, s.wz)
    for kind, t, x, y, z in s.pending:
        s.contacts.append((kind, t, x, y, z, after))
        if kind == "table" and s.stop_sign * x > 0.0 and not s.armed:
            s.armed = True
            if s.meet is not None:  # the hitting line, decided from the actual bounce
                line = float(s.meet(x, y, t, after))
                if math.isfinite(line) and line * s.stop_sign > 0.0:
                    s.stop_x = line
    _, t_touch, x, y, z = s.pending[0]
    s.pending.clear()
    since = s.t - t_touch
    vx, vy, vz, mx, my, mz = advance(vx, vy, vz, s.wx, s.wy, s.wz, since)
    x, y, z = x + mx * since, y + my * since, z + mz * since
    body.position = (x, z)
    s.y = y
    if s.track is not None:
        s.track.append((s.t, x, y, z))
    return x, y, z, vx, vy, vz


# --- collision callbacks (module level, so that spaces pickle) -------------------------------

def _touch(arbiter: pymunk.Arbiter, space: pymunk.Space, surface: Surface) -> None:
    """Begin a contact at the moment of touching, or ignore it where the ball is beside the surface."""
    body = arbiter.shapes[0].body
    s: FlightState = body.flight
    points = arbiter.contact_point_set
    nx, nz = points.normal  # from the ball into the surface
    depth = -points.points[0].distance
    cx, cz = s.cx, s.cz  # the velocity of the step that penetrated
    approach = cx * nx + cz * nz
    since = min(depth / approach, s.dt) if approach > 0.0 and depth > 0.0 else 0.0
    y = s.y + s.cy * (s.dt - since)  # s.t and s.y are still those of the step's start
    if abs(y) > surface.half_width:
        arbiter.process_collision = False
        return
    x, z = body.position
    s.pending.append((surface.kind, s.t + s.dt - since, x - cx * since, y, z - cz * since))
    if len(s.pending) == 1:  # pymunk's impulses will act on the velocity of the touch
        vx, vy, vz, _, _, _ = advance(s.ux, s.uy, s.uz, s.wx, s.wy, s.wz, -since)
        body.velocity = (vx, vz)
        s.cx, s.cy, s.cz = s.ux, s.uy, s.uz = vx, vy, vz


def _share_friction(arbiter: pymunk.Arbiter, space: pymunk.Space, surface: Surface) -> None:
    """pymunk pre_solve callback: :func:`share_friction` (the engine installs that one directly)."""
    body = arbiter.shapes[0].body
    share_friction(arbiter._arbiter, body._body, body.flight, surface)


def _lateral_friction(arbiter: pymunk.Arbiter, space: pymunk.Space, surface: Surface) -> None:
    """pymunk post_solve callback: :func:`lateral_friction` (the engine installs that one directly)."""
    body = arbiter.shapes[0].body
    lateral_friction(arbiter._arbiter, body._body, body.flight, surface)


# --- the same on chipmunk's own objects: they run at every step of a contact ----------------------

def share_friction(arbiter, ball, s: FlightState, surface: Surface) -> None:
    """Give pymunk the in-plane share of the friction, μ·|u_t|/|u|, and keep the lateral share.

    ``arbiter`` and ``ball`` are chipmunk's (cffi pointers to the arbiter and the ball's body).
    """
    normal = _cp.cpArbiterGetNormal(arbiter)
    nx, nz = normal.x, normal.y
    velocity = _cp.cpBodyGetVelocity(ball)
    vx, vz = velocity.x, velocity.y
    w, r = _cp.cpBodyGetAngularVelocity(ball), BALL_RADIUS
    # Velocity of the contact point r·n in the plane, and its component across the normal.
    cx, cz = vx - w * r * nz, vz + w * r * nx
    in_plane = abs(cx * nz - cz * nx)
    lateral = abs(s.cy + r * (s.wz * nx - s.wx * nz))
    slip = math.hypot(in_plane, lateral)
    if slip > 0.0:
        _cp.cpArbiterSetFriction(arbiter, surface.friction * in_plane / slip)
        s.lateral_share[surface.kind] = lateral / slip
    else:
        s.lateral_share[surface.kind] = 0.0


def lateral_friction(arbiter, ball, s: FlightState, surface: Surface) -> None:
    """Apply Coulomb friction across the plane (vy, wx, wz) with pymunk's normal impulse; sync the state."""
    normal = _cp.cpArbiterGetNormal(arbiter)
    nx, nz = normal.x, normal.y
    impulse = _cp.cpArbiterTotalImpulse(arbiter)
    normal_impulse = abs(impulse.x * nx + impulse.y * nz)
    r = BALL_RADIUS
    slip = s.cy + r * (s.wz * nx - s.wx * nz)
    limit = surface.friction * s.lateral_share.get(surface.kind, 1.0) * normal_impulse
    j = -math.copysign(min(EFFECTIVE_MASS * abs(slip), limit), slip)  # lateral impulse on the ball
    # The contact point is at r·n from the centre: torque (r·n) × (j ŷ) in the project frame.
    s.cy += j / BALL_MASS
    s.uy += j / BALL_MASS
    s.wx -= r * nz * j / MOMENT
    s.wz += r * nx * j / MOMENT
    s.wy = -_cp.cpBodyGetAngularVelocity(ball)
    if not s.pending:  # a lasting contact: carry pymunk's change of the chord over to the true velocity
        velocity = _cp.cpBodyGetVelocity(ball)
        vx, vz = velocity.x, velocity.y
        s.ux += vx - s.cx
        s.uz += vz - s.cz
        s.cx, s.cz = vx, vz

"""Ball flight in the side view: a pymunk engine for one ball over the table, with the net.

Frame and units are the project's (docs/design.md §2): x along the table, y across, z up from the
playing surface, SI. The vertical plane x–z is a pymunk space (pymunk x = x, pymunk y = z,
gravity (0, −g)); the ball's body carries x, z, vx, vz and the spin wy (pymunk's
counter-clockwise angular velocity is rotation about −y, so ``angular_velocity = −wy``),
and y, vy, wx, wz are carried beside it and advanced in the same step.

**Air.** The ``velocity_func`` advances the full 3D velocity under
a = −g ẑ − k_D |v| v + k_M ω × v (constants from :mod:`pingpong_irl.ballistics`; spin is
constant in flight) with one RK4 step (:func:`.air.advance`), not with pymunk's Euler
update and not with ``space.damping``, which is not drag.

**Stepping.** pymunk moves the ball by x += v·dt with the velocity in the body. Before each
step the engine puts there the step's chord velocity (displacement / dt, from the same RK4
step as the new velocity), so that pymunk's straight drift lands on the integrated position,
and keeps the true velocity at the step's end beside the body. The step size is chosen
before each step: a coarse step (``coarse_dt``) in open air, shortened to the time before
the ball could possibly touch the table or the net (a bound from the gaps to both surfaces,
the approach speeds and the largest acceleration), and the fine step ``dt`` where a touch
is possible within it, itself shortened for fast balls so that no step moves the ball more
than ``max_travel`` (half a radius: the ball's centre never reaches the middle of the
net, so it cannot tunnel). Every contact therefore begins in a fine step, and open-air steps
can be long because their accuracy is RK4's, not pymunk's first-order update. A typical
stroke takes about 80 steps instead of the ~750 of a fixed 0.5 ms step, and its bounce and
end lie within a few micrometres of both that fixed-step flight and an exact integration
(``benchmarks/physics.py``, ``tests/test_physics.py``).

**Contacts** (:mod:`.contacts`). The table is a thick static box (``table_thickness``),
the net a static box ``net_thickness`` deep at x = 0 from the surface to NET_HEIGHT. A
contact is found after penetration; it is moved back to the moment of touching (depth /
normal speed) and pymunk's impulse acts on the velocity of that moment. The contact is
the rigid-ball model with Coulomb friction: with n the normal, v_n the normal speed at the
touch and u the slip of the contact point (for the table u = (vx − r wy, vy + r wx)), the
normal impulse is J_n = m (1 + e) v_n and the tangential impulse
J_t = −min(m* |u|, μ J_n) u/|u|, m* = m I / (I + m r²) with I = (2/3) m r² (hollow
sphere): the ball rolls off (u = 0 after) when m* |u| ≤ μ J_n and slides otherwise; the
spin changes by (r n × J_t) / I, so that topspin and backspin couple with the velocity
and wz is untouched by the table. pymunk resolves the in-plane part; the lateral part is
applied with the same normal impulse in a post-solve callback. Table contacts count only
for |y| ≤ W at the touch and net contacts for |y| ≤ W + NET_OVERHANG; elsewhere the ball
passes beside. Balls clipping the top of the net are deflected by its corner and may go on.

After the contact the ball is placed where a bounce at the touch would have put it
(pymunk's own push-out of overlaps is off, as it would move the ball again over the next
step).

The step loop calls chipmunk's ``cpSpaceStep``, ``cpBodyGetPosition`` and ``cpBodySetVelocity``
through pymunk's own cffi library instead of ``Space.step`` and the body's properties: the
same C calls on the same values, without pymunk's per-step Python bookkeeping (locking for
callbacks that add or remove objects, which these never do), which cost a quarter of a step.

**Coasting** (:mod:`.coasting`). Open-air steps in which nothing the engine does could
show later (no contact possible in the plane, no arbiter held, the ball still inside its
box in chipmunk's shape index) are flown in Python alone with the same float operations,
so about four steps in five never enter the engine and the flight stays bit-identical.
The step loop keeps track of that box (:func:`.contacts.leaf_box`) as chipmunk does.

Each thread keeps an idle space per settings and resets it after every flight (the ball's
shape is taken out and put back, which drops every arbiter and cached impulse): about 5 µs
instead of 60–100 µs for a fresh space with its callbacks. A flight depends only on its
inputs: the same start gives a bit-identical flight in a fresh space, after other flights,
or in another order (tested).
"""

from __future__ import annotations

import atexit
import math
import threading
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pymunk
from pymunk._chipmunk import ffi as _ffi
from pymunk._chipmunk import lib as _cp  # the C engine pymunk wraps (see "Stepping" above)

from ..ballistics import DRAG_FACTOR, MAGNUS_FACTOR
from ..errors import ScenarioError
from ..table import BALL_RADIUS, GRAVITY
from .air import advance
from .coasting import coast, finish
from .contacts import (
    FlightState,
    build_space,
    lateral_friction,
    leaf_box,
    overlaps,
    settle,
    share_friction,
    time_to_contact,
)
from .state import BallState, PhysicsSettings

_sqrt = math.sqrt
_cp_set_velocity = _cp.cpBodySetVelocity
_cp_get_position, _cp_get_velocity = _cp.cpBodyGetPosition, _cp.cpBodyGetVelocity
_R = BALL_RADIUS
COASTING = True
"""Let the steps that nothing in the engine would notice be flown in Python alone (see "Coasting"); off to compare."""

__all__ = ["BallState", "Contact", "Flight", "PhysicsSettings", "fly", "build_space"]


@dataclass(frozen=True)
class Contact:
    """A touch of the table or the net, at the moment of touching (corrected for penetration)."""

    kind: str
    """"table" or "net"."""
    t: float
    x: float
    y: float
    z: float
    """Ball centre at the touch [m] (z = BALL_RADIUS on the table's top)."""
    after: BallState
    """The ball just after the contact."""


@dataclass(frozen=True, eq=False)
class Flight:
    """What became of a ball: its contacts in order, its final state and why the flight ended.

    Two flights are equal when everything, the recorded track included, is identical.
    """

    contacts: tuple[Contact, ...]
    end: BallState
    reason: str
    """"hit_line": crossed stop_x after touching the table on stop_x's half; "floor": reached the
    floor (z ≤ −TABLE_HEIGHT + r); "timeout": still flying after ``max_time``."""
    track: np.ndarray | None
    """(n, 4) rows t, x, y, z: the start, every physics step, and the end (the last step cut back
    to the end state); None unless recorded. Steps are adaptive, so the rate varies."""
    steps: int = 0
    """Number of physics steps taken."""

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Flight):
            return NotImplemented
        same_track = (self.track is None and other.track is None) or (
            self.track is not None and other.track is not None and np.array_equal(self.track, other.track))
        return (self.contacts, self.end, self.reason, self.steps) == (
            other.contacts, other.end, other.reason, other.steps) and same_track

    __hash__ = None  # type: ignore[assignment]  # holds an array


def fly(start: BallState, stop_x: float | None = None, *, settings: PhysicsSettings = PhysicsSettings(),
        record: bool = False, meet: Callable[[float, float, float, tuple], float] | None = None) -> Flight:
    """Fly a ball from `start` until it crosses the receiver's hitting line x = stop_x (moving away from the
    net, after a table contact on that half), reaches the floor, or times out.

    Contacts with the table and the net are reported in order; a ball that bounces twice
    on the receiver's half before the line has both bounces reported. Raises
    :class:`~pingpong_irl.errors.ScenarioError` for a start inside the table or the net or
    below the floor.

    ``meet``, when given, moves the hitting line when the ball first touches the table on
    ``stop_x``'s half: it is called with the bounce's (x, y, t) and the ball's
    (vx, vy, vz, wx, wy, wz) just after it, and gives the new x of the line (same sign).
    """
    if stop_x is not None and not (math.isfinite(stop_x) and stop_x != 0.0):
        raise ScenarioError(f"fly() argument stop_x is {stop_x!r}; expected a nonzero finite x in m or None.")
    s = FlightState(settings, start, stop_x, record, meet)
    if overlaps(s, start.x, start.y, start.z):
        raise ScenarioError(f"fly() start ball at ({start.x}, {start.y}, {start.z}) m is inside the table or the net.")
    if start.z <= s.floor_z:
        raise ScenarioError(f"fly() start ball height z = {start.z} m is at or below the floor; "
                            f"expected > {s.floor_z}.")
    space, body, hook = _space(settings)
    s.persistence = s.clear = space.collision_persistence  # a fresh or reset space holds no arbiter
    s.leaf = body.leaf
    s.index = (space._space, next(iter(body.shapes))._shape)
    body.flight = s
    body.position = (start.x, start.z)
    body.angular_velocity = -start.wy
    if s.track is not None:
        s.track.append((start.t, start.x, start.y, start.z))
    _launch(s, body, start.x, start.y, start.z, start.vx, start.vy, start.vz)
    step, handle, handle_body = _cp.cpSpaceStep, space._space, body._body
    try:
        space._locked = True  # as pymunk's Space.step does around each engine step
        while s.reason is None:
            if s.coast:
                coast(s, body)
                continue
            h = s.dt
            position, velocity = _cp_get_position(handle_body), _cp_get_velocity(handle_body)
            vx, vz = velocity.x, velocity.y
            x, z = position.x + (vx + 0.0) * h, position.y + (vz + 0.0) * h  # where the engine's drift puts it
            left, bottom, right, top = s.leaf
            if not (left <= x - _R and right >= x + _R and bottom <= z - _R and top >= z + _R):
                s.leaf = leaf_box(x, z, vx, vz)  # the engine re-files the ball in its shape index this step
            step(handle, h)
            if _raised:  # an exception inside the C callback (Ctrl-C, a bug) is raised here, where Python runs
                raise _raised.pop()
            if s.solved:  # the contacts chipmunk solved in this step, as its post-solve callback would have
                for arbiter, surface in s.solved:
                    lateral_friction(arbiter, handle_body, s, surface)
                s.solved.clear()
            if s.pending:
                x, y, z, vx, vy, vz = settle(s, body)
                if s.t >= s.t_max:
                    if s.track is not None:
                        s.track.pop()  # the end takes the place of this step's row
                    finish(s, "timeout", 0.0, s.t, x, y, z, 0.0, 0.0, 0.0, vx, vy, vz)
                else:
                    _launch(s, body, x, y, z, vx, vy, vz)
    finally:
        space._locked = False
        _release(settings, space, body, hook)
    return Flight(contacts=tuple(Contact(kind, t, x, y, z, BallState(t, x, y, z, *after))
                                 for kind, t, x, y, z, after in s.contacts),
                  end=BallState(*s.end), reason=s.reason,
                  track=None if s.track is None else np.array(s.track, dtype=float), steps=s.steps)


_raised: list[BaseException] = []
"""An exception raised inside the ball's C velocity callback, for the step loop to raise (e.g. KeyboardInterrupt)."""

_spare = threading.local()
"""Each thread's idle engine spaces by settings, reset after every flight."""
atexit.register(lambda: vars(_spare).clear())  # free them while pymunk's callbacks still exist


def _space(settings: PhysicsSettings) -> tuple[pymunk.Space, pymunk.Body, object]:
    """Give a clean engine space for ``settings``: this thread's idle one, or a new one.

    The third value holds the C callbacks chipmunk calls directly: the ball's velocity
    callback (:func:`_air_step` bound to that body) and the pre- and post-solve friction
    callbacks of every contact step (pymunk's own dispatch, which looks the body up and
    wraps every vector in a new object, costs a tenth of an air step and a third of a
    contact step).
    """
    spare = getattr(_spare, "spaces", None)
    found = spare.pop(settings, None) if spare else None  # taken out: a flight never shares its space
    if found is not None:
        return found
    space, body = build_space(settings, velocity_func=_air_step)
    body.leaf = leaf_box(0.0, 0.0, 0.0, 0.0)  # filed when added, at rest at the origin

    def step(_body, _gravity, _damping, dt, body=body):
        try:
            _air_step(body, None, 0.0, dt)
        except BaseException as exc:  # cffi cannot pass it on through chipmunk: the step loop raises it
            _raised.append(exc)

    hooks = [_ffi.callback("cpBodyVelocityFunc", step)]
    _cp.cpBodySetVelocityUpdateFunc(body._body, hooks[0])
    for handler in space._handlers.values():  # the friction callbacks of every contact step, likewise
        hooks.append(_ffi.callback("cpCollisionPreSolveFunc", _pre_solve_hook(body, handler.data["pre_solve"])))
        handler._handler.preSolveFunc = hooks[-1]
        handler._handler.postSolveFunc = _ffi.addressof(_cp, "DoNothing")  # fly() runs it after the step
    return space, body, hooks


def _pre_solve_hook(body: pymunk.Body, surface: object) -> Callable:
    """Give the chipmunk pre-solve callback of the ball ``body`` on ``surface``: :func:`.contacts.share_friction`.

    It files the arbiters chipmunk goes on to solve (those it processes; it pre-solves the
    ignored ones too, and post-solves only these), so that the step loop applies
    :func:`.contacts.lateral_friction` to them, in the same order, once the step is over:
    nothing runs between chipmunk's post-solve and the end of its step, so the values are
    those a post-solve callback would see, without a third callback into Python per step.
    """
    ball = body._body

    def hook(arbiter, _space, _data):
        try:
            s = body.flight
            share_friction(arbiter, ball, s, surface)
            if _cp.cpArbiterGetProcessCollision(arbiter):
                s.solved.append((arbiter, surface))
        except BaseException as exc:  # as in the velocity callback: the step loop raises it
            _raised.append(exc)

    return hook


def _release(settings: PhysicsSettings, space: pymunk.Space, body: pymunk.Body, hook: object) -> None:
    """Reset a space after a flight (no arbiter, angle or state survives) and keep it for the next."""
    for shape in list(body.shapes):  # removing the ball's shape drops its arbiters and cached impulses
        space.remove(shape)
        space.add(shape)
    position, velocity = _cp.cpBodyGetPosition(body._body), _cp.cpBodyGetVelocity(body._body)
    body.leaf = leaf_box(position.x, position.y, velocity.x, velocity.y)  # as the shape index files it again
    body.angle = 0.0
    body.flight = None
    spare = getattr(_spare, "spaces", None)
    if spare is None:
        spare = _spare.spaces = {}
    if len(spare) >= 8:
        spare.pop(next(iter(spare)))
    spare[settings] = (space, body, hook)


# --- the step ------------------------------------------------------------------------------

def _air_step(body: pymunk.Body, gravity: pymunk.Vec2d, damping: float, dt: float) -> None:
    """pymunk velocity_func: end the flight if it is over, else choose the next step and set its chord.

    On entry pymunk has drifted the body through this step with its chord velocity; y is
    drifted the same way here, and the true velocity at the step's end is in the state.
    """
    s: FlightState = body.flight
    t = s.t + dt
    s.t = t
    s.steps += 1
    if s.pending:  # a contact began in this step; fly() settles it after the step
        s.clear = 0
        return
    position = _cp.cpBodyGetPosition(body._body)
    x, z = position.x, position.y
    s.clear = s.clear + 1 if s.far(x, z) else 0
    y = s.y + s.cy * dt
    s.y = y
    cx, cz = s.cx, s.cz
    reason, back = None, -1.0  # back: how long before t the flight ended
    if t >= s.t_max:
        reason, back = "timeout", t - s.t_max
    if s.armed and (x - s.stop_x) * s.stop_sign >= 0.0 and cx * s.stop_sign > 0.0 and (x - s.stop_x) / cx > back:
        reason, back = "hit_line", (x - s.stop_x) / cx
    if z <= s.floor_z and cz < 0.0 and (z - s.floor_z) / cz > back:
        reason, back = "floor", (z - s.floor_z) / cz
    if reason is not None:
        finish(s, reason, min(back, dt), t, x, y, z, cx, s.cy, cz, s.ux, s.uy, s.uz)
        return
    if s.track is not None:
        s.track.append((t, x, y, z))
    _launch(s, body, x, y, z, s.ux, s.uy, s.uz)


def _launch(s: FlightState, body: pymunk.Body, x: float, y: float, z: float, vx: float, vy: float,
            vz: float) -> None:
    """Set up the next step from the ball's position and true velocity now: its size and its chord.

    The step is coarse in open air, the time to a possible touch near it, and fine within
    reach; the bound on the air acceleration is :func:`.air.acceleration_bound`'s, written
    out here (with the step size) because this runs at every step.
    """
    plane = _sqrt(vx * vx + vz * vz)
    speed = _sqrt(plane * plane + vy * vy)
    wx, wy, wz = s.wx, s.wy, s.wz
    spin = _sqrt(wx * wx + wy * wy + wz * wz)
    coarse = s.coarse
    slack = 1.1 * (GRAVITY + DRAG_FACTOR * speed * speed + MAGNUS_FACTOR * spin * speed) * coarse
    fine = s.fine
    if (plane + slack) * fine > s.max_travel:
        fine = s.max_travel / (plane + slack)
    reach = time_to_contact(s, x, y, z, vx, vy, vz, slack)
    h = fine if reach <= fine else reach if reach < coarse else coarse
    s.ux, s.uy, s.uz, cx, s.cy, cz = advance(vx, vy, vz, wx, wy, wz, h)
    s.cx, s.cz = cx, cz
    s.dt = h
    xe, ze = x + (cx + 0.0) * h, z + (cz + 0.0) * h  # where the engine's drift will put the ball
    if COASTING and s.clear >= s.persistence and s.far(xe, ze):
        s.coast, s.x, s.z = True, x, z  # nothing the engine would do in this step matters: fly() coasts it
    else:
        _cp_set_velocity(body._body, (cx, cz))

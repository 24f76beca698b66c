"""Coasting: the ball's steps in open air flown in Python alone, bit-identical to the engine's.

Most steps of a flight (about five in six of a stroke's) are open air, where the engine
only drifts the body by x += (v + 0)·dt and calls the ball's velocity callback; its
C step and the round trips into Python cost more than the flight arithmetic. A step is
*coasted* (done here, without the engine) when nothing the engine does in it can show
later:

* its end is clear of the table and the net in the plane by a millimetre, whatever y,
  so chipmunk would find no contact, not even one it is told to ignore;
* chipmunk holds no arbiter: the last ``persistence`` steps (its
  ``collision_persistence``, 3) ended clear, so every cached arbiter and impulse is gone;
* the ball's box in chipmunk's shape index (:func:`.contacts.leaf_box`) is kept as the
  engine keeps it: the index re-files a ball whose own box leaves it, and the moment of
  re-filing decides in which order two contacts of one step (the net's foot and the
  table) are handled later. A coasted step that leaves the box re-files the ball itself
  (``cpSpaceReindexShape`` with the step's end and chord, the same update the engine's
  step makes).

The body's angle, which the engine also advances, is not kept: no contact of a round ball
centred on its body uses it. The float operations are those of ``physics._air_step``,
``physics._launch``, :func:`.air.advance` and :func:`.contacts.time_to_contact`, in the
same order (the flight's constants hoisted, which does not change a result), so a
coasted flight equals the engine's flight bit for bit, track and step count included
(``tests/test_sim_coasting.py``). These rules follow chipmunk as pymunk 7 builds it; an
engine that kept arbiters or filed shapes otherwise would fail those tests, and
``physics.COASTING = False`` gives every step back to the engine.
"""

from __future__ import annotations

import math

import pymunk
from pymunk._chipmunk import lib as _cp

from ..ballistics import DRAG_FACTOR, MAGNUS_FACTOR
from ..table import BALL_RADIUS, GRAVITY
from .air import advance
from .contacts import FlightState, leaf_box

__all__ = ["coast", "finish"]

_sqrt = math.sqrt
_cp_set_position, _cp_set_velocity = _cp.cpBodySetPosition, _cp.cpBodySetVelocity
_cp_reindex = _cp.cpSpaceReindexShape


def coast(s: FlightState, body: pymunk.Body) -> None:
    """Take the coming steps in Python alone while they may coast; then hand the body to the engine.

    Leaves the flight ended, or the engine's body at the start of the next engine step
    with that step's chord, as the engine would have had it.
    """
    g, kd, coarse, max_travel, fine_dt = GRAVITY, DRAG_FACTOR, s.coarse, s.max_travel, s.fine
    wx, wy, wz = s.wx, s.wy, s.wz
    mx, my, mz = MAGNUS_FACTOR * wx, MAGNUS_FACTOR * wy, MAGNUS_FACTOR * wz
    magnus_spin = MAGNUS_FACTOR * _sqrt(wx * wx + wy * wy + wz * wz)
    tx0, tx1, tz0, tz1, t_half = s.table_box
    nx0, nx1, nz0, nz1, n_half = s.net_box
    fx0, fx1, fz0, fz1, gx0, gx1, gz0, gz1 = s.far_box
    leaf_left, leaf_bottom, leaf_right, leaf_top = s.leaf
    handle, (space, shape) = body._body, s.index
    r = BALL_RADIUS
    armed, stop_x, stop_sign, t_max, floor_z, track = s.armed, s.stop_x, s.stop_sign, s.t_max, s.floor_z, s.track
    t, y, steps, h = s.t, s.y, s.steps, s.dt
    cx, cy, cz, vx, vy, vz = s.cx, s.cy, s.cz, s.ux, s.uy, s.uz
    x, z = s.x + (cx + 0.0) * h, s.z + (cz + 0.0) * h  # the engine's drift
    if not (leaf_left <= x - r and leaf_right >= x + r and leaf_bottom <= z - r and leaf_top >= z + r):
        leaf_left, leaf_bottom, leaf_right, leaf_top = _refile(s, handle, space, shape, x, z, cx, cz)
    inf = math.inf
    while True:
        # The step's end, as _air_step sees it.
        t = t + h
        steps += 1
        y = y + cy * h
        reason, back = None, -1.0
        if t >= t_max:
            reason, back = "timeout", t - t_max
        if armed and (x - stop_x) * stop_sign >= 0.0 and cx * stop_sign > 0.0 and (x - stop_x) / cx > back:
            reason, back = "hit_line", (x - stop_x) / cx
        if z <= floor_z and cz < 0.0 and (z - floor_z) / cz > back:
            reason, back = "floor", (z - floor_z) / cz
        if reason is not None:
            s.t, s.y, s.steps, s.coast = t, y, steps, False
            finish(s, reason, min(back, h), t, x, y, z, cx, cy, cz, vx, vy, vz)
            _cp_set_position(handle, (x, z))  # the body as the engine would have left it, for the index to file
            _cp_set_velocity(handle, (cx, cz))
            return
        if track is not None:
            track.append((t, x, y, z))
        # The next step, as _launch chooses it.
        plane = _sqrt(vx * vx + vz * vz)
        speed = _sqrt(plane * plane + vy * vy)
        slack = 1.1 * (g + kd * speed * speed + magnus_spin * speed) * coarse
        fine = fine_dt
        if (plane + slack) * fine > max_travel:
            fine = max_travel / (plane + slack)
        # time_to_contact, both boxes written out.
        right, left = (vx if vx > 0.0 else 0.0) + slack, (-vx if vx < 0.0 else 0.0) + slack
        up, down = (vz if vz > 0.0 else 0.0) + slack, (-vz if vz < 0.0 else 0.0) + slack
        inward = (-vy if y > 0.0 else vy)
        inward = (inward if inward > 0.0 else 0.0) + slack
        ay = abs(y)
        reach = (tx0 - x) / right if x < tx0 else (x - tx1) / left if x > tx1 else 0.0
        gap = (tz0 - z) / up if z < tz0 else (z - tz1) / down if z > tz1 else 0.0
        if gap > reach:
            reach = gap
        if ay > t_half and (ay - t_half) / inward > reach:
            reach = (ay - t_half) / inward
        best = reach if reach < inf else inf
        reach = (nx0 - x) / right if x < nx0 else (x - nx1) / left if x > nx1 else 0.0
        gap = (nz0 - z) / up if z < nz0 else (z - nz1) / down if z > nz1 else 0.0
        if gap > reach:
            reach = gap
        if ay > n_half and (ay - n_half) / inward > reach:
            reach = (ay - n_half) / inward
        if reach < best:
            best = reach
        h = fine if best <= fine else best if best < coarse else coarse
        # advance(vx, vy, vz, wx, wy, wz, h), written out.
        half = 0.5 * h
        ks = kd * _sqrt(vx * vx + vy * vy + vz * vz)
        ax1 = my * vz - mz * vy - ks * vx
        ay1 = mz * vx - mx * vz - ks * vy
        az1 = mx * vy - my * vx - ks * vz - g
        ux, uy, uz = vx + half * ax1, vy + half * ay1, vz + half * az1
        ks = kd * _sqrt(ux * ux + uy * uy + uz * uz)
        ax2 = my * uz - mz * uy - ks * ux
        ay2 = mz * ux - mx * uz - ks * uy
        az2 = mx * uy - my * ux - ks * uz - g
        ux, uy, uz = vx + half * ax2, vy + half * ay2, vz + half * az2
        ks = kd * _sqrt(ux * ux + uy * uy + uz * uz)
        ax3 = my * uz - mz * uy - ks * ux
        ay3 = mz * ux - mx * uz - ks * uy
        az3 = mx * uy - my * ux - ks * uz - g
        ux, uy, uz = vx + h * ax3, vy + h * ay3, vz + h * az3
        ks = kd * _sqrt(ux * ux + uy * uy + uz * uz)
        ax4 = my * uz - mz * uy - ks * ux
        ay4 = mz * ux - mx * uz - ks * uy
        az4 = mx * uy - my * ux - ks * uz - g
        sixth = h / 6.0
        cx = vx + sixth * (ax1 + ax2 + ax3)
        cy = vy + sixth * (ay1 + ay2 + ay3)
        cz = vz + sixth * (az1 + az2 + az3)
        vx, vy, vz = (vx + sixth * (ax1 + 2.0 * (ax2 + ax3) + ax4), vy + sixth * (ay1 + 2.0 * (ay2 + ay3) + ay4),
                      vz + sixth * (az1 + 2.0 * (az2 + az3) + az4))
        xe, ze = x + (cx + 0.0) * h, z + (cz + 0.0) * h
        if not ((xe < fx0 or xe > fx1 or ze < fz0 or ze > fz1) and (xe < gx0 or xe > gx1 or ze < gz0 or ze > gz1)):
            break  # this step may touch: the engine takes it
        if not (leaf_left <= xe - r and leaf_right >= xe + r and leaf_bottom <= ze - r and leaf_top >= ze + r):
            leaf_left, leaf_bottom, leaf_right, leaf_top = _refile(s, handle, space, shape, xe, ze, cx, cz)
        x, z = xe, ze
    s.t, s.y, s.steps, s.dt, s.coast = t, y, steps, h, False
    s.cx, s.cy, s.cz, s.ux, s.uy, s.uz = cx, cy, cz, vx, vy, vz
    _cp_set_position(handle, (x, z))
    _cp_set_velocity(handle, (cx, cz))


def _refile(s: FlightState, body, space, shape, x: float, z: float, cx: float, cz: float) -> tuple:
    """Re-file the ball in chipmunk's shape index as an engine step ending at (x, z) with chord (cx, cz) does.

    Gives the ball's new box there; ``body``, ``space`` and ``shape`` are chipmunk's (cffi pointers).
    """
    _cp_set_position(body, (x, z))
    _cp_set_velocity(body, (cx, cz))
    _cp_reindex(space, shape)
    s.leaf = leaf_box(x, z, cx, cz)
    return s.leaf


def finish(s: FlightState, reason: str, back: float, t: float, x: float, y: float, z: float,
            cx: float, cy: float, cz: float, vx: float, vy: float, vz: float) -> None:
    """End the flight ``back`` seconds before t; (x, y, z) and v are the ball at t, c the last step's chord.

    ``back`` comes from the straight chord; one Newton step on the integrated flight puts
    the end on the hitting line or the floor to well below a micrometre.
    """
    for refine in (True, False):
        vxe, vye, vze, mx, my, mz = advance(vx, vy, vz, s.wx, s.wy, s.wz, -back)
        xe, ye, ze = x - mx * back, y - my * back, z - mz * back
        if refine and reason == "hit_line" and vxe != 0.0:
            back += (xe - s.stop_x) / vxe
        elif refine and reason == "floor" and vze != 0.0:
            back += (ze - s.floor_z) / vze
        else:
            break
    s.end = (t - back, xe, ye, ze, vxe, vye, vze, s.wx, s.wy, s.wz)
    s.reason = reason
    if s.track is not None:
        s.track.append((t - back, xe, ye, ze))

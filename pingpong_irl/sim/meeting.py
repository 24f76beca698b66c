"""Where a player meets a ball after its bounce: the hitting point the planner and the rally share.

Coordinates are those of a frame in which the ball travels toward +x (the hitter's
frame). A player standing ``depth`` behind its end line takes a slow, high ball at the
top of its bounce when that comes before its stance, and any ball before it would
bounce a second time.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..ballistics import MAGNUS_FACTOR, table_bounce
from ..table import BALL_RADIUS, GRAVITY, HALF_LENGTH

SHORT_BALL_REACH = 0.9
"""A receiver meets a short ball at most this far [m] beyond its bounce (before a second bounce)."""
EARLIEST_HIT = 0.4
"""A player meets a ball at least this far [m] beyond its bounce."""


@dataclass(frozen=True)
class BallAtLine:
    """A ball after its bounce, where the receiving player meets it."""

    x: np.ndarray
    y: np.ndarray
    z: np.ndarray
    after: np.ndarray
    """Time [s] from the bounce to the meeting point."""
    speed: np.ndarray
    forward: np.ndarray
    """How far [m] in front of the player's stance that point is."""


def hitting_point(bounce_x: np.ndarray, bounce_y: np.ndarray, heading: np.ndarray, landing_velocity: np.ndarray,
                  spin: np.ndarray, depth: float) -> BallAtLine:
    """Give where a player standing ``depth`` behind its end line meets a ball that will bounce.

    Coordinates in the frame where the ball travels toward +x; the bounce follows the
    rigid-ball model (see :func:`meeting_after_bounce` for the rest).
    """
    # NaN (an infeasible shot's flight) counts as 0, as np.nan_to_num gave: the flight tables hold no infinities.
    velocity, spin_after = table_bounce(np.where(np.isnan(landing_velocity), 0.0, landing_velocity),
                                        np.where(np.isnan(spin), 0.0, spin))
    velocity[..., 2] = np.where(np.isfinite(landing_velocity[..., 2]), velocity[..., 2], 2.0)
    return meeting_after_bounce(bounce_x, bounce_y, heading, velocity, spin_after, depth)


def meeting_after_bounce(bounce_x: np.ndarray, bounce_y: np.ndarray, heading: np.ndarray, velocity: np.ndarray,
                         spin: np.ndarray, depth: float) -> BallAtLine:
    """Give where a player standing ``depth`` behind its end line meets a ball just bounced.

    ``velocity`` and ``spin`` are the ball's just after the bounce; topspin's Magnus force
    adds to gravity. The player takes a ball at the top of its bounce when that comes
    before its stance (slow, high balls are attacked early), never closer than
    :data:`EARLIEST_HIT` after the bounce, never more than :data:`SHORT_BALL_REACH` after it
    and never later than most of the way to a second bounce.
    """
    stance = HALF_LENGTH + depth
    along = np.maximum(np.hypot(velocity[..., 0], velocity[..., 1]), 0.5)
    rise = np.maximum(velocity[..., 2], 0.0)
    unit = velocity[..., :2] / along[..., None]
    topspin = spin[..., 1] * unit[..., 0] - spin[..., 0] * unit[..., 1]
    fall = np.maximum(GRAVITY + MAGNUS_FACTOR * topspin * along, 0.3 * GRAVITY)
    cos = np.maximum(np.cos(heading), 0.2)
    apex_x = bounce_x + along * cos * rise / fall
    second = bounce_x + 0.9 * along * cos * 2.0 * rise / fall
    latest = np.minimum(np.minimum(stance, bounce_x + SHORT_BALL_REACH), np.maximum(second, bounce_x + 0.05))
    x = np.minimum(np.maximum(apex_x, bounce_x + EARLIEST_HIT), latest)
    after = (x - bounce_x) / (cos * along)
    z = np.clip(BALL_RADIUS + rise * after - 0.5 * fall * after**2, -0.1, 1.2)
    return BallAtLine(x, bounce_y + np.tan(heading) * (x - bounce_x), z, after,
                      np.hypot(along, rise - fall * after), stance - x)

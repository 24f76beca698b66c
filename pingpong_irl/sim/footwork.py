"""Footwork: can a player get to the ball, and how well placed is it when it does?

One model serves both the executed rally (a real ball at the player's hitting line) and
the planner (predicted balls, vectorised over candidate shots). The player reacts after
its reaction time (continuing its current movement until then), then accelerates toward
the ball up to its top lateral speed; it reaches the ball when the racket, ``reach`` from
its body, gets to the ball's line. The *comfort* q ∈ [0.05, 1] of the stroke it then
plays falls when it is stretched, jammed at the elbow, rushed by a fast ball or caught
moving the wrong way; a low comfort makes fast shots risky (see the planner's noise model).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

JAM_WIDTH = 0.2
"""Ball-to-elbow distance [m] within which a ball jams the player."""
FORWARD_COST = 0.8
"""Cost of stepping toward the net, relative to a lateral step of the same length."""
FORWARD_FREE = 0.3
"""Distance [m] toward the net a player covers by leaning, without stepping."""
MIN_COMFORT = 0.05
OFF_BALANCE = 2.0
"""Seconds [s] a player with comfort 0 needs to regain balance before walking back (× (1 − q))."""
COMFORT_SHARE = 0.45
"""Share of its reach at which a player likes the ball: nearer needs no stretch."""


@dataclass(frozen=True)
class Reception:
    """How a player meets a ball: margin of reach, the probability of reaching it, comfort."""

    margin: np.ndarray
    """Distance [m] the player could still cover when the ball arrives (< 0: out of reach)."""
    reach_probability: np.ndarray
    """Smoothed reachability, for planning under uncertainty."""
    comfort: np.ndarray
    """Quality q of the stroke the player then plays."""
    body_y: np.ndarray
    """Lateral position [m] of the player's body at its hit."""


def covered_distance(duration: np.ndarray, initial_speed: np.ndarray, acceleration: float,
                     top_speed: float) -> np.ndarray:
    """Give the distance [m] covered toward a target in ``duration`` [s], starting at ``initial_speed``.

    Constant ``acceleration`` up to ``top_speed``; a negative initial speed (moving away)
    is first braked by the same acceleration.
    """
    t = np.maximum(np.asarray(duration, dtype=float), 0.0)
    v0 = np.minimum(np.asarray(initial_speed, dtype=float), top_speed)
    to_top = (top_speed - v0) / acceleration
    accelerating = v0 * t + 0.5 * acceleration * t * t
    cruising = v0 * to_top + 0.5 * acceleration * to_top**2 + top_speed * (t - to_top)
    return np.where(t <= to_top, accelerating, cruising)


def receive(ball_y: np.ndarray, time_to_ball: np.ndarray, body_y: np.ndarray, body_vy: np.ndarray,
            elbow_distance: np.ndarray, ball_speed: np.ndarray, forward_distance: np.ndarray,
            *, reaction_time: float, acceleration: float, top_speed: float, reach: float,
            smoothing: float = 0.06) -> Reception:
    """Give how a player at ``body_y`` moving at ``body_vy`` meets a ball arriving at ``ball_y``.

    ``time_to_ball`` runs from the opponent's hit to the ball's arrival at the player's
    hitting line; ``forward_distance`` is how far toward the net that line is from where
    the player stands; ``elbow_distance`` is the ball's lateral distance from the
    player's elbow at the opponent's hit. All arrays broadcast.
    """
    time = np.asarray(time_to_ball, dtype=float)
    body_vy = np.asarray(body_vy, dtype=float)
    # Until it reacts the player keeps its movement; then it heads for the ball.
    drifted = body_y + body_vy * np.minimum(reaction_time, time)
    offset = np.asarray(ball_y, dtype=float) - drifted
    direction = np.where(offset >= 0, 1.0, -1.0)
    toward = body_vy * direction
    covered = covered_distance(time - reaction_time, toward, acceleration, top_speed)
    forward = FORWARD_COST * np.maximum(np.asarray(forward_distance, dtype=float) - FORWARD_FREE, 0.0)
    distance = np.abs(offset)
    comfortable = COMFORT_SHARE * reach
    gap = distance - reach  # < 0: the ball is already within reach (slack)
    margin = covered - np.hypot(np.maximum(gap, 0.0), forward) + np.maximum(-gap, 0.0)
    to_comfort = np.hypot(np.maximum(distance - comfortable, 0.0), forward)
    stretch = np.clip((to_comfort - np.maximum(covered, 0.0)) / (reach - comfortable), 0.0, 1.0)
    jam = np.exp(-(np.asarray(elbow_distance, dtype=float) / JAM_WIDTH) ** 2) * np.clip((0.8 - time) / 0.4, 0, 1)
    rush = np.clip((np.asarray(ball_speed, dtype=float) - 8.0) / 22.0, 0.0, 1.0)
    wrong_way = np.clip(-toward / top_speed, 0.0, 1.0)
    comfort = np.clip(1.0 - 0.8 * stretch - 0.6 * jam - 0.35 * rush - 0.3 * wrong_way, MIN_COMFORT, 1.0)
    with np.errstate(over="ignore"):
        probability = 1.0 / (1.0 + np.exp(-margin / smoothing))
    moved = np.clip(distance - comfortable, 0.0, np.maximum(covered, 0.0))
    return Reception(margin, probability, comfort, drifted + direction * moved)


def recover(position: float, velocity: float, home: float, duration: float, acceleration: float,
            top_speed: float, step: float = 0.01) -> tuple[float, float]:
    """Give (position, velocity) of a player walking back toward ``home`` for ``duration`` seconds.

    Accelerates toward home, cruises at most at ``top_speed`` and brakes to stop there.
    """
    y, v = float(position), float(velocity)
    remaining = max(float(duration), 0.0)
    while remaining > 1e-12:  # a short loop over 10 ms steps of one player, in plain floats (numpy calls cost more)
        dt = min(step, remaining)
        gap = home - y
        direction = 1.0 if gap > 0 else -1.0 if gap < 0 else 0.0
        wanted = direction * min(top_speed, math.sqrt(2.0 * acceleration * abs(gap)))
        limit = acceleration * dt
        change = wanted - v
        change = -limit if change < -limit else limit if change > limit else change  # np.clip's rule, ties kept
        v_new = v + change
        y += 0.5 * (v + v_new) * dt
        v = v_new
        remaining -= dt
    return y, v

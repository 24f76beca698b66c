"""Serves: the ball bounces on the server's own half first, then on the receiver's.

A candidate serve is a first-bounce target on the server's half, a speed and a spin; the
flight model predicts its second bounce (the one the stroke table records) through the
rigid-ball bounce model. Everything is in the server's frame (server at x < 0).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from ..ballistics import landing, launch, table_bounce
from ..table import BALL_RADIUS, HALF_LENGTH, HALF_WIDTH, NET_HEIGHT
from .planning import Shots, Situation
from .profiles import PlayerProfile

SERVE_HEIGHT = 0.3
"""Height [m] above the playing surface at which the server strikes the tossed ball."""
SERVE_DEPTH = 0.1
"""How far behind the end line [m] the ball is struck."""
MAX_SERVE_SPEED = 11.0
POOL_DRAWS = 4000
"""Random serves drawn for a server's pool (about one in five reaches the receiver's half legally)."""
POOL_SEED = 20_14
"""Seed of the stream the serve pools are drawn from (fixed: pools are part of the simulator)."""
SERVE_SPIN = 150.0
"""Largest topspin or backspin [rad/s] of a serve."""


def serve_situation(server: PlayerProfile, receiver_y: float) -> Situation:
    """Give the situation of a server in its backhand corner facing a receiver at ``receiver_y``."""
    backhand_side = 0.3 * server.forehand  # facing +x, a right-hander's backhand is at +y
    return Situation(*(np.asarray(v, dtype=float) for v in
                       (-(HALF_LENGTH + SERVE_DEPTH), backhand_side, SERVE_HEIGHT, 1.0, receiver_y, 0.0)))


def sample_serves(rng: np.random.Generator, server: PlayerProfile, count: int
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Draw candidate serves: (first_x, first_y, speed, topspin), first bounce on the server's half."""
    first_x = rng.uniform(-HALF_LENGTH + 0.2, -0.35, count)
    first_y = rng.uniform(-HALF_WIDTH + 0.1, HALF_WIDTH - 0.1, count)
    speed = rng.uniform(min(server.min_speed, 4.0), min(server.max_speed, MAX_SERVE_SPEED), count)
    topspin = rng.uniform(-SERVE_SPIN, SERVE_SPIN, count)
    return first_x, first_y, speed, topspin


def serve_shots(situation: Situation, first_x: np.ndarray, first_y: np.ndarray, speed: np.ndarray,
                topspin: np.ndarray) -> Shots:
    """Give serves as :class:`Shots` whose targets are their predicted second bounces.

    Infeasible where the first flight cannot reach its target, the second bounce misses
    the receiver's half, or the second flight does not clear the net.
    """
    hit = np.array([situation.hit_x, situation.hit_y, situation.hit_z], dtype=float)
    first = launch(hit, np.stack([first_x, first_y], axis=-1), speed, topspin)
    velocity, spin = table_bounce(first.landing_velocity, first.spin)
    start = np.stack([first_x, first_y, np.full_like(first_x, BALL_RADIUS)], axis=-1)
    horizontal = np.hypot(velocity[..., 0], velocity[..., 1])
    across = (np.stack([-velocity[..., 1], velocity[..., 0]], axis=-1)
              / np.where(horizontal > 0, horizontal, 1)[..., None])
    spin_after = spin[..., 0] * across[..., 0] + spin[..., 1] * across[..., 1]
    bounce, time, landing_velocity = landing(start, velocity, spin_after)
    clearance = _second_flight_clearance(start, velocity, bounce, landing_velocity)
    feasible = (first.feasible & np.isfinite(time) & (bounce[..., 0] > 0.0) & (bounce[..., 0] <= HALF_LENGTH)
                & (np.abs(bounce[..., 1]) <= HALF_WIDTH) & (clearance > 0.0))
    return Shots(bounce[..., 0], bounce[..., 1], speed, topspin, first.velocity, first.spin,
                 first.flight_time + time, landing_velocity, clearance, feasible)


def _second_flight_clearance(start: np.ndarray, velocity: np.ndarray, bounce: np.ndarray,
                             landing_velocity: np.ndarray) -> np.ndarray:
    """Clearance [m] of the ball's bottom over the net on the flight from the first to the second bounce."""
    x0, x1 = start[..., 0], bounce[..., 0]
    with np.errstate(invalid="ignore", divide="ignore"):
        u = np.where((x0 < 0) & (x1 > 0), -x0 / (x1 - x0), np.nan)
        distance = np.hypot(bounce[..., 0] - start[..., 0], bounce[..., 1] - start[..., 1])
        slope0 = velocity[..., 2] / np.hypot(velocity[..., 0], velocity[..., 1]) * distance
        slope1 = landing_velocity[..., 2] / np.hypot(landing_velocity[..., 0], landing_velocity[..., 1]) * distance
    height = ((2 * u**3 - 3 * u**2 + 1) * BALL_RADIUS + (u**3 - 2 * u**2 + u) * slope0
              + (-2 * u**3 + 3 * u**2) * BALL_RADIUS + (u**3 - u**2) * slope1)
    return np.where(np.isnan(u), -np.inf, height - BALL_RADIUS - NET_HEIGHT)


def choose_serve(server: PlayerProfile, receiver: PlayerProfile, receiver_y: float, rng: np.random.Generator,
                 n_candidates: int, n_lookahead: tuple[int, ...]):
    """Decide a serve as any other shot: candidates valued by the server's window, drawn by softmax.

    The candidates are drawn from the server's pool of serves that work (see
    :func:`serve_pool`); their flights do not depend on the rally.
    """
    from .planning import _draw, window_values

    situation, shots, firsts = serve_candidates(server, receiver_y, rng, n_candidates)
    values, outlook = window_values(situation, shots, server, receiver, rng, n_lookahead)
    choice = _draw(situation, shots, values, outlook, server.rationality, rng)
    return choice, serve_first_bounce(firsts, choice.index)


def serve_candidates(server: PlayerProfile, receiver_y: float, rng: np.random.Generator, n_candidates: int
                     ) -> tuple[Situation, Shots, np.ndarray]:
    """Give a serve's situation, its candidates drawn from the server's pool and their first bounces (K, 2)."""
    situation = serve_situation(server, receiver_y)
    pool_first, pool = serve_pool(server.forehand, server.min_speed, server.max_speed)
    keep = rng.choice(len(pool.speed), size=min(n_candidates, len(pool.speed)), replace=False)
    return situation, Shots(*(getattr(pool, f)[keep] for f in Shots.__dataclass_fields__)), pool_first[keep]


def serve_first_bounce(firsts: np.ndarray, index: int) -> tuple[float, float]:
    """Give the first bounce (x, y) of candidate ``index`` of :func:`serve_candidates`."""
    first = firsts[index]
    return first[0], first[1]


@lru_cache(maxsize=32)
def serve_pool(forehand: float, min_speed: float, max_speed: float) -> tuple[np.ndarray, Shots]:
    """Give (first bounces (m, 2), serves) of a pool of serves that reach the receiver's half legally.

    Drawn once per server kind from a fixed stream (:data:`POOL_DRAWS` serves, about one
    in five works); a rally's candidates are drawn from the pool with the rally's stream.
    """
    server = PlayerProfile("server", handedness="right" if forehand > 0 else "left",
                           min_speed=min_speed, max_speed=max_speed)
    situation = serve_situation(server, 0.0)
    first_x, first_y, speed, topspin = sample_serves(np.random.default_rng(POOL_SEED), server, POOL_DRAWS)
    shots = serve_shots(situation, first_x, first_y, speed, topspin)
    keep = np.flatnonzero(shots.feasible)
    return (np.stack([first_x[keep], first_y[keep]], axis=-1),
            Shots(*(getattr(shots, f)[keep] for f in Shots.__dataclass_fields__)))

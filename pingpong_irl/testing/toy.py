"""A Boltzmann toy with a known reward: stroke tables on which IRL recovery can be checked without physics.

Two players alternate in rallies of fixed length. At every stroke the hitter's state
(hit position, receiver position and velocity, receiver's handedness) is drawn at
random, ``n_candidates`` candidate shots are drawn from a uniform proposal (bounce
uniform on the receiver's half, speed and elevation uniform over ranges, lateral
direction from the hit to the bounce: the proposal of docs/design.md §5, written here
independently of the estimators), their features come from
:func:`pingpong_irl.features.shot_features`, and the shot played is drawn by
softmax(β w·f): the ``expert`` with ``beta``, the ``novice`` with ``baseline_beta``
(0: at random). Every shot lands; the last of a rally is a winner. Choices are greedy
(horizon 1).

With ``flight="ballistic"`` the candidates are physically consistent instead: the
elevation is the one that lands the ball at the drawn bounce at the drawn speed
(:func:`pingpong_irl.ballistics.launch`, no spin), and targets that cannot be reached
or would hit the net are drawn again, as a player choosing among real shots would.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from ..features import CELL_FEATURES, shot_features
from ..strokes import validate_strokes
from ..table import HALF_LENGTH, HALF_WIDTH

TOY_FEATURES: tuple[str, ...] = (*CELL_FEATURES, "edge_side", "edge_end", "opp_distance", "opp_motion",
                                 "ball_speed", "angle_lateral", "angle_elevation", "elbow_distance")
"""The 17 documented features the toy's reward and the recovery checks use (no outcome features)."""

TOY_WEIGHTS: dict[str, float] = {
    "cell_long_bh": 0.5, "cell_short_fh": -0.4, "cell_mid_mid": -0.2, "edge_side": -0.15, "opp_distance": 0.35,
    "opp_motion": -0.1, "ball_speed": 0.03, "angle_elevation": -0.8, "elbow_distance": 0.2,
}
"""Raw-unit weights of the toy expert: wide, deep to the backhand, away from the receiver, fast and flat."""


@dataclass(frozen=True)
class BoltzmannToy:
    """A toy stroke table, the expert's true weights and the expert's own candidate shots."""

    strokes: pd.DataFrame
    weights: pd.Series
    """The expert's true raw-unit weights over :data:`TOY_FEATURES` (0 where not given)."""
    expert_candidates: np.ndarray
    """(n, n_candidates, 17) raw features of the expert's candidates, the chosen one first."""


def boltzmann_toy(n_strokes: int = 2000, *, weights: dict[str, float] | None = None, beta: float = 8.0,
                  n_candidates: int = 32, baseline_beta: float = 0.0, rally_length: int = 4,
                  speed_range: tuple[float, float] = (4.0, 20.0), elevation_range: tuple[float, float] = (-0.1, 0.5),
                  baseline_state_shift: float = 0.0, flight: str = "uniform",
                  random_state: int | np.random.Generator | None = 0) -> BoltzmannToy:
    """Give a toy with about ``n_strokes`` expert strokes (and as many novice strokes).

    ``baseline_state_shift`` [m] moves the novice's states: it hits from that much
    deeper and its receiver stands that much toward +y, so that its states differ
    from the expert's.
    """
    if rally_length < 2 or rally_length % 2:
        raise ValueError(f"rally_length: expected an even number ≥ 2, got {rally_length!r}")
    if flight not in ("uniform", "ballistic"):
        raise ValueError(f"flight: expected 'uniform' or 'ballistic', got {flight!r}")
    rng = np.random.default_rng(random_state)
    w = pd.Series(0.0, index=list(TOY_FEATURES))
    w.update(pd.Series(TOY_WEIGHTS if weights is None else weights, dtype=float))
    per_player = rally_length // 2
    n_rallies = -(-int(n_strokes) // per_player)
    n = n_rallies * rally_length
    rally = np.repeat(np.arange(n_rallies), rally_length)
    index = np.tile(np.arange(rally_length), n_rallies)
    expert_serves = (rally % 2 == 0)
    is_expert = (index % 2 == 0) == expert_serves
    beta_of = np.where(is_expert, beta, baseline_beta)
    shift = np.where(is_expert, 0.0, baseline_state_shift)

    # States in the hitter's frame (hitter at x < 0).
    hit = np.stack([rng.uniform(-2.6, -1.4, n) - shift, rng.uniform(-0.6, 0.6, n), rng.uniform(0.1, 0.5, n)], -1)
    receiver = np.stack([rng.uniform(1.8, 3.0, n), rng.uniform(-0.8, 0.8, n) + shift], -1)
    receiver_v = np.stack([rng.normal(0.0, 0.5, n), rng.normal(0.0, 1.0, n)], -1)
    left = rng.random(n) < 0.2
    forehand = np.where(left, -1.0, 1.0)

    k = int(n_candidates)
    bx = rng.uniform(0.0, HALF_LENGTH, (n, k))
    by = rng.uniform(-HALF_WIDTH, HALF_WIDTH, (n, k))
    speed = rng.uniform(*speed_range, (n, k))
    if flight == "uniform":
        elevation = rng.uniform(*elevation_range, (n, k))
        heading = np.arctan2(by - hit[:, 1:2], bx - hit[:, :1])
        vx = speed * np.cos(elevation) * np.cos(heading)
        vy = speed * np.cos(elevation) * np.sin(heading)
        vz = speed * np.sin(elevation)
    else:
        vx, vy, vz = _reachable_shots(hit, bx, by, speed, speed_range, rng)
    columns = {"hit_x": hit[:, :1], "hit_y": hit[:, 1:2], "vx": vx, "vy": vy, "vz": vz, "bounce_x": bx,
               "bounce_y": by, "receiver_x": receiver[:, :1], "receiver_y": receiver[:, 1:2],
               "receiver_vy": receiver_v[:, 1:2]}
    values = shot_features(columns, np.zeros((n, k), dtype=np.int64), forehand[:, None])
    features = np.stack([values[f] for f in TOY_FEATURES], axis=-1)
    logits = beta_of[:, None] * (features @ w.to_numpy())
    logits -= logits.max(axis=1, keepdims=True)
    p = np.exp(logits)
    p /= p.sum(axis=1, keepdims=True)
    chosen = (p.cumsum(axis=1) < rng.random((n, 1))).sum(axis=1).clip(max=k - 1)
    pick = (np.arange(n), chosen)

    # Into the project frame: even strokes of a rally are played from x < 0.
    side = np.where(index % 2 == 0, 1.0, -1.0)
    ids = np.where(is_expert, "expert", "novice")
    other = np.where(is_expert, "novice", "expert")
    last = index == rally_length - 1
    t_hit = rally * 30.0 + index * 0.9
    frame = pd.DataFrame({
        "match_id": "toy", "rally_id": np.char.add("r", rally.astype(str)), "stroke_index": index,
        "hitter": ids, "receiver": other, "t_hit": t_hit,
        "hit_x": side * hit[:, 0], "hit_y": side * hit[:, 1], "hit_z": hit[:, 2],
        "vx": side * vx[pick], "vy": side * vy[pick], "vz": vz[pick],
        "bounce_x": side * bx[pick], "bounce_y": side * by[pick], "t_bounce": t_hit + 0.3,
        "outcome": np.where(last, "winner", "in"), "rally_winner": np.repeat(ids[last], rally_length),
        "hitter_x": side * (hit[:, 0] - 0.3), "hitter_y": side * hit[:, 1],
        "receiver_x": side * receiver[:, 0], "receiver_y": side * receiver[:, 1],
        "receiver_vx": side * receiver_v[:, 0], "receiver_vy": side * receiver_v[:, 1],
        "receiver_handedness": np.where(left, "left", "right"), "hitter_handedness": "right", "source": "toy",
    })
    expert = np.flatnonzero(is_expert)
    order = np.argsort(np.arange(k)[None, :] != chosen[:, None], axis=1, kind="stable")  # chosen first
    candidates = np.take_along_axis(features, order[:, :, None], axis=1)[expert]
    return BoltzmannToy(validate_strokes(frame, "toy strokes"), w, candidates)


def _reachable_shots(hit: np.ndarray, bx: np.ndarray, by: np.ndarray, speed: np.ndarray,
                     speed_range: tuple[float, float], rng: np.random.Generator, rounds: int = 500):
    """Give launch velocities landing at (bx, by), redrawing (in place) targets no flat shot clears the net to."""
    from ..ballistics import launch

    n, k = bx.shape
    velocity = np.full((n, k, 3), np.nan)
    todo = np.ones((n, k), dtype=bool)
    for _ in range(rounds):
        rows, cols = np.nonzero(todo)
        shot = launch(hit[rows], np.stack([bx[rows, cols], by[rows, cols]], -1), speed[rows, cols])
        ok = shot.feasible & (shot.net_clearance > 0)
        velocity[rows[ok], cols[ok]] = shot.velocity[ok]
        todo[rows[ok], cols[ok]] = False
        m = int(todo.sum())
        if m == 0:
            break
        bx[todo] = rng.uniform(0.0, HALF_LENGTH, m)
        by[todo] = rng.uniform(-HALF_WIDTH, HALF_WIDTH, m)
        speed[todo] = rng.uniform(*speed_range, m)
    if todo.any():
        raise ValueError("flight: some candidate shots found no reachable target; widen speed_range")
    return velocity[..., 0], velocity[..., 1], velocity[..., 2]

"""Shot choice with a planning horizon: score candidate shots, look ahead, pick by softmax.

Everything here is in the hitter's frame (hitter at x < 0, playing toward +x) and
vectorised over candidate shots. A candidate is a bounce target on the receiver's half
and a speed (topspin follows from the player's style); the flight model
(:func:`pingpong_irl.ballistics.launch`) gives its launch, flight time and landing.

The player's objective is the window value of docs/design.md §4, J_H = the average of w·f over
its own next H shots that exist: it values a shot by its expected features now (own
error → ``lost``, ball out of the receiver's reach → ``won``) and, for H > 1, by its best
next shots from the situation the receiver's predicted return leaves it in. A shot that
stretches or jams the receiver comes back slow and high, and a high ball from a
comfortable position can be smashed safely: that is what makes planning pay.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.special import ndtr

from ..ballistics import launch_between
from ..features import DEFAULT_ELBOW_OFFSET as ELBOW_OFFSET  # simulated elbows sit where the features assume
from ..features import FEATURE_NAMES, shot_features
from ..table import HALF_LENGTH, HALF_WIDTH
from .footwork import OFF_BALANCE, Reception, receive
from .meeting import BallAtLine, hitting_point
from .profiles import PlayerProfile

"""A receiver meets a short ball at most this far [m] beyond its bounce (before a second bounce)."""
RETURN_TARGET_X = 0.65 * HALF_LENGTH
"""Depth [m] of the return the planner expects from the receiver (on the hitter's half)."""
ACTION_FEATURES = ("ball_speed", "angle_lateral", "angle_elevation", "smash")
"""Features of the stroke itself, kept whether or not the ball lands."""
MAX_TOPSPIN = 300.0
HIGH_BALL = 0.3
"""Height [m] above the table from which a ball can be hit down hard without extra risk."""
SIGMA_POINTS = np.sqrt(2.0) * np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
"""Four sigma points (in units of σ) with the mean and covariance of a round Gaussian target error."""
LATERAL_SIGMA_POINTS = np.array([[0.0, 1.0], [0.0, -1.0]])
"""Two sigma points with the lateral error's variance only: cheaper, for later planned shots."""
RETURN_SPREAD = 0.75
RETURN_FAILURE = 0.09
"""Share of returns a comfortable receiver with 5 cm execution noise puts into the net or out."""
RECOVERY_TIME = 0.7
"""Seconds [s] the planner expects a player to need to walk back home after a shot."""
"""Lateral distance [m] to either side of the middle at which the planner expects returns."""
MODEL_ERROR = 0.03
"""Std [m] of where the physics lands a ball aimed without error, as the planner sees it."""
NET_MARGIN = 0.02
"""Scale [m] of the planner's doubt about a trajectory that clears the net by little."""


@dataclass(frozen=True)
class Situation:
    """What the hitter faces when it strikes (hitter's frame); fields broadcast over candidates."""

    hit_x: np.ndarray
    hit_y: np.ndarray
    hit_z: np.ndarray
    comfort: np.ndarray
    receiver_y: np.ndarray
    receiver_vy: np.ndarray
    receiver_delay: np.ndarray | float = 0.0
    """Time [s] the receiver still needs to regain its balance before it can move (after a stretched stroke)."""


@dataclass(frozen=True)
class Shots:
    """Candidate shots: targets, speeds and their launches (shape (..., K))."""

    target_x: np.ndarray
    target_y: np.ndarray
    speed: np.ndarray
    topspin: np.ndarray
    velocity: np.ndarray
    spin: np.ndarray
    flight_time: np.ndarray
    landing_velocity: np.ndarray
    net_clearance: np.ndarray
    feasible: np.ndarray


@dataclass(frozen=True)
class Outlook:
    """What the hitter expects of each candidate shot."""

    features: dict[str, np.ndarray]
    """Expected features the hitter weighs, and always ``won`` (P(the receiver does not return a good
    ball)) and ``lost`` (P(own error)); placement features are scaled by P(in)."""
    gain: np.ndarray
    """w · expected features: the shot's expected reward."""
    kept: np.ndarray
    """Reward of the shot when the rally goes on (action and placement, no won/lost)."""
    ending: np.ndarray
    """Expected reward of the shot over the outcomes that end the rally, times their probability."""
    p_continue: np.ndarray
    next: Situation | None
    """The hitter's predicted situation at its next own shot (None when not looked ahead)."""


@dataclass(frozen=True)
class Choice:
    """The shot a player decided on, with what it weighed."""

    index: int
    shots: Shots
    values: np.ndarray
    probabilities: np.ndarray
    situation: Situation
    outlook: Outlook


def error_std(player: PlayerProfile, speed: np.ndarray, comfort: np.ndarray, hit_z: np.ndarray) -> np.ndarray:
    """Give the std [m] of the bounce-target error of a shot (per axis).

    An uncomfortable player is less accurate at any speed, and noise grows with the
    square of the speed, faster when the player is uncomfortable and when the ball is
    low: a high ball from a good position is the safe smash.
    """
    awkward = 1.0 - np.asarray(comfort, dtype=float)
    low = np.clip((HIGH_BALL - np.asarray(hit_z, dtype=float)) / 0.15, 0.0, 1.0)
    risk = 0.3 + 5.0 * low + 2.0 * awkward
    return player.execution_noise * (1.0 + 2.5 * awkward) * (1.0 + (np.asarray(speed, dtype=float) / 15.0) ** 2 * risk)


def stroke_topspin(player: PlayerProfile, speed: np.ndarray, comfort: np.ndarray) -> np.ndarray:
    """Give the topspin [rad/s] of a stroke: the player's style, lost with comfort (a stretched or jammed
    player cannot brush the ball, so its lift flies flatter and sits up after the bounce)."""
    return np.minimum(player.topspin_per_speed * np.asarray(speed, dtype=float), MAX_TOPSPIN) * (
        np.asarray(comfort, dtype=float) ** 2)


def speed_cap(player: PlayerProfile, comfort: np.ndarray) -> np.ndarray:
    """Give the fastest shot [m/s] a player can swing at with this comfort: stretched players block."""
    share = np.asarray(comfort, dtype=float) ** 2
    return player.min_speed + (player.max_speed - player.min_speed) * share


def sample_targets(rng: np.random.Generator, player: PlayerProfile, shape: tuple[int, ...],
                   comfort: np.ndarray | float = 1.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Draw candidate (target_x, target_y, speed): uniform on the receiver's half and up to the speed cap.

    ``comfort`` broadcasts against the leading axes of ``shape`` (one value per situation).
    """
    target_x = rng.uniform(0.0, HALF_LENGTH, shape)
    target_y = rng.uniform(-HALF_WIDTH, HALF_WIDTH, shape)
    top = np.asarray(speed_cap(player, comfort))[..., None] if np.ndim(comfort) else speed_cap(player, comfort)
    speed = player.min_speed + rng.random(shape) * (top - player.min_speed)
    return target_x, target_y, speed


LOOKAHEAD_REPERTOIRE = np.array([
    # (depth × L, side × W, share of the speed range up to the cap): safe deep balls first,
    # then corners, then smashes to the corners and the middle.
    (0.75, 0.0, 0.3), (0.8, 0.6, 0.5), (0.8, -0.6, 0.5), (0.85, 0.75, 1.0), (0.85, -0.75, 1.0),
    (0.85, 0.0, 1.0), (0.75, 0.0, 0.6), (0.5, 0.5, 0.4), (0.5, -0.5, 0.4), (0.9, 0.3, 0.8),
    (0.9, -0.3, 0.8), (0.3, 0.0, 0.2),
])
"""Shots a planning player considers for its later shots (the first ``n`` of them)."""


def lookahead_targets(player: PlayerProfile, shape: tuple[int, ...], comfort: np.ndarray
                      ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Give the repertoire of later shots, (target_x, target_y, speed), of shape (*shape, n).

    A fixed repertoire instead of random draws: the best of a few random shots is
    usually a poor shot, which would make a planner think its future worse than it is.
    """
    count = shape[-1]
    rows = LOOKAHEAD_REPERTOIRE[np.arange(count) % len(LOOKAHEAD_REPERTOIRE)]
    top = np.asarray(speed_cap(player, comfort))[..., None]
    speed = player.min_speed + rows[:, 2] * (top - player.min_speed)
    target_x = np.broadcast_to(rows[:, 0] * HALF_LENGTH, shape)
    target_y = np.broadcast_to(rows[:, 1] * HALF_WIDTH, shape)
    return target_x, target_y, np.broadcast_to(speed, shape)


def shots_to(situation: Situation, target_x: np.ndarray, target_y: np.ndarray, speed: np.ndarray,
             player: PlayerProfile) -> Shots:
    """Give the launches of shots from the situation's hit point to the targets."""
    topspin = stroke_topspin(player, speed, np.asarray(situation.comfort)[..., None])
    flight = launch_between(situation.hit_x[..., None], situation.hit_y[..., None], situation.hit_z[..., None],
                            target_x, target_y, speed, topspin)
    feasible = flight.feasible & (flight.net_clearance > 0.0)
    return Shots(target_x, target_y, speed, topspin, flight.velocity, flight.spin, flight.flight_time,
                 flight.landing_velocity, flight.net_clearance, feasible)


def assess(situation: Situation, shots: Shots, hitter: PlayerProfile, receiver: PlayerProfile,
           look_ahead: bool = True, sigma_points: np.ndarray | None = None) -> Outlook:
    """Give the expected features, reward and (with ``look_ahead``) next situation of every candidate shot."""
    sx = lambda a: np.asarray(a)[..., None]  # noqa: E731  (situation fields against candidates)
    hit_x, hit_y, hit_z = sx(situation.hit_x), sx(situation.hit_y), sx(situation.hit_z)
    receiver_y, receiver_vy, comfort = sx(situation.receiver_y), sx(situation.receiver_vy), sx(situation.comfort)
    delay = sx(situation.receiver_delay)[..., None]
    tx, ty = shots.target_x, shots.target_y
    receiver_line = HALF_LENGTH + receiver.depth
    columns = {"hit_x": hit_x, "hit_y": hit_y, "vx": shots.velocity[..., 0], "vy": shots.velocity[..., 1],
               "vz": shots.velocity[..., 2], "bounce_x": tx, "bounce_y": ty, "receiver_x": receiver_line,
               "receiver_y": receiver_y, "receiver_vy": receiver_vy,
               "receiver_elbow_y": receiver_y + receiver.forehand * ELBOW_OFFSET}
    weights = hitter.weights
    weighed = [name for name in FEATURE_NAMES if weights.get(name, 0.0) != 0.0]
    placed = [name for name in weighed if name not in ("won", "lost")]  # won and lost: from the odds below
    planned = shot_features(columns, np.zeros(tx.shape, dtype=np.int8), receiver.forehand, only=placed)

    # Own error: the target error (and the flight model's own small error) spills over a
    # line or into the net.
    sigma = np.hypot(error_std(hitter, shots.speed, comfort, hit_z), MODEL_ERROR)
    p_in = ((ndtr((HALF_LENGTH - tx) / sigma) - ndtr(-tx / sigma))
            * (ndtr((HALF_WIDTH - ty) / sigma) - ndtr((-HALF_WIDTH - ty) / sigma))
            * ndtr(shots.net_clearance / NET_MARGIN))
    p_in = np.where(shots.feasible, p_in, 0.0)

    # The ball where the receiver meets it, and the receiver's footwork, averaged over the
    # hitter's own target error (four sigma points with the error's mean and covariance).
    heading = np.arctan2(ty - hit_y, tx - hit_x)
    points = SIGMA_POINTS if sigma_points is None else sigma_points
    spread = sigma[..., None, None] * points
    px, py = tx[..., None] + spread[..., 0], ty[..., None] + spread[..., 1]
    ball = hitting_point(px, py, heading[..., None], shots.landing_velocity[..., None, :],
                         shots.spin[..., None, :], receiver.depth)
    elbow = receiver_y[..., None] + receiver.forehand * ELBOW_OFFSET
    points = receive(ball.y, shots.flight_time[..., None] + ball.after, receiver_y[..., None],
                     receiver_vy[..., None], np.abs(ball.y - elbow), ball.speed, ball.forward,
                     reaction_time=receiver.reaction_time + delay, acceleration=receiver.max_lateral_acceleration,
                     top_speed=receiver.max_lateral_speed, reach=receiver.reach)
    reception = Reception(*(_mean_last(getattr(points, f)) for f in Reception.__dataclass_fields__))
    ball = BallAtLine(*(_mean_last(getattr(ball, f)) for f in BallAtLine.__dataclass_fields__))
    reached = p_in * reception.reach_probability
    fails = np.clip((RETURN_FAILURE + 0.6 * (1.0 - reception.comfort) ** 2) * receiver.execution_noise / 0.05,
                    0.0, 0.9)
    p_win = p_in - reached
    p_continue = reached * (1.0 - fails)

    # Expected features of the weighed features only (the others do not change a decision).
    expected = {name: planned[name] * (1.0 if name in ACTION_FEATURES else p_in) for name in placed}
    forced = reached * fails  # the receiver gets there but its return fails: a winner too
    expected["won"] = p_win + forced
    expected["lost"] = 1.0 - p_in
    kept = sum((weights[name] * _nan_to_zero(planned[name]) for name in placed), np.zeros(tx.shape))
    action = sum((weights[name] * planned[name] for name in weighed if name in ACTION_FEATURES), np.zeros(tx.shape))
    gain = sum((weights[name] * _nan_to_zero(expected[name]) for name in weighed), np.zeros(tx.shape))
    w_won, w_lost = weights.get("won", 0.0), weights.get("lost", 0.0)
    ending = (1.0 - p_in) * (action + w_lost) + (p_win + forced) * (kept + w_won)
    if not look_ahead:
        return Outlook(expected, gain, kept, ending, p_continue, None)
    nxt, reaches_return = _next_situation(hitter, receiver, reception, ball, hit_y, comfort,
                                          shots.flight_time + ball.after)
    return Outlook(expected, gain, kept, ending, p_continue * reaches_return, nxt)


def choose_shot(situation: Situation, hitter: PlayerProfile, receiver: PlayerProfile,
                rng: np.random.Generator, n_candidates: int, n_lookahead: tuple[int, ...]) -> Choice:
    """Decide the shot to play: sample candidates, value each by its H-window, draw by softmax(β·J)."""
    scalar = Situation(*(np.asarray(getattr(situation, f), dtype=float).reshape(()) for f in
                         Situation.__dataclass_fields__))
    tx, ty, speed = sample_targets(rng, hitter, (n_candidates,), scalar.comfort)
    shots = shots_to(scalar, tx, ty, speed, hitter)
    values, outlook = window_values(scalar, shots, hitter, receiver, rng, n_lookahead)
    return _draw(scalar, shots, values, outlook, hitter.rationality, rng)


def window_values(situation: Situation, shots: Shots, hitter: PlayerProfile, receiver: PlayerProfile,
                  rng: np.random.Generator, n_lookahead: tuple[int, ...]) -> tuple[np.ndarray, Outlook]:
    """Give E[J_H] of each candidate (and its outlook): its expected reward, plus its best next own shots for H > 1.

    With X the reward of a shot when the rally goes on, e its expected reward over the
    endings and c the chance it goes on, the window value of shot k after a sum S of
    earlier rewards is (S(1 − c) + e)/k + c · max over the next shot, and the last shot
    of the window is worth (S + E[w·f])/H; "max" is the softmax expectation of the player's
    own later choice.
    """
    outlook = assess(situation, shots, hitter, receiver, look_ahead=hitter.horizon > 1)
    return _value(outlook, np.zeros(shots.speed.shape), 1, hitter, receiver, rng, n_lookahead), outlook


def _value(outlook: Outlook, earlier: np.ndarray, level: int, hitter: PlayerProfile, receiver: PlayerProfile,
           rng: np.random.Generator, n_lookahead: tuple[int, ...]) -> np.ndarray:
    """Window value of the shots of one planning level (recursive over the hitter's own shots)."""
    if level == hitter.horizon:
        return (earlier + outlook.gain) / level
    carried = earlier + outlook.kept
    expected = carried / (level + 1)  # the window's value when the player gets no next shot
    # Shots after which the rally surely ends (c = 0) weigh their look-ahead by 0: it is not computed.
    live = outlook.p_continue > 0
    if live.any():
        nxt = Situation(*(getattr(outlook.next, f)[live] for f in Situation.__dataclass_fields__))
        expected[live] = _next_shot_value(nxt, carried[live], level, hitter, receiver, rng, n_lookahead)
    return (earlier * (1.0 - outlook.p_continue) + outlook.ending) / level + outlook.p_continue * expected


def _next_shot_value(nxt: Situation, carried: np.ndarray, level: int, hitter: PlayerProfile,
                     receiver: PlayerProfile, rng: np.random.Generator, n_lookahead: tuple[int, ...]) -> np.ndarray:
    """Give the value the player can expect of its window from its next own shot on, one per situation ``nxt``.

    ``carried`` is the sum of the window's rewards before that shot; the next shot is
    chosen from the look-ahead repertoire by softmax, and a situation with nothing
    playable ends the window there.
    """
    count = n_lookahead[min(level - 1, len(n_lookahead) - 1)]
    tx, ty, speed = lookahead_targets(hitter, (*carried.shape, count), nxt.comfort)
    shots = shots_to(nxt, tx, ty, speed, hitter)
    later = assess(nxt, shots, hitter, receiver, look_ahead=level + 1 < hitter.horizon,
                   sigma_points=LATERAL_SIGMA_POINTS)
    later_values = _value(later, carried[..., None], level + 1, hitter, receiver, rng, n_lookahead)
    expected = _softmax_expectation(np.where(shots.feasible, later_values, -np.inf), hitter.rationality)
    return np.where(np.isfinite(expected), expected, carried / (level + 1))  # nothing playable: it stops


def _softmax_expectation(values: np.ndarray, rationality: float) -> np.ndarray:
    """Give the value a player choosing by softmax(β·v) can expect from options ``values`` (last axis).

    The player will choose its later shots the way it chooses this one, not always the
    best: planning with the maximum would make it over-confident about its future.
    """
    top = np.max(values, axis=-1, keepdims=True)
    safe = np.where(np.isfinite(top), top, 0.0)
    weights = np.exp(rationality * (values - safe))
    total = weights.sum(axis=-1)
    with np.errstate(invalid="ignore"):
        mean = np.where(weights > 0, weights * np.where(np.isfinite(values), values, 0.0), 0.0).sum(axis=-1) / total
    return np.where(np.isfinite(top[..., 0]), mean, -np.inf)


def _draw(situation: Situation, shots: Shots, values: np.ndarray, outlook: Outlook, rationality: float,
          rng: np.random.Generator) -> Choice:
    """Draw one feasible candidate with probability ∝ exp(β · value)."""
    usable = shots.feasible & np.isfinite(values)
    if not usable.any():  # a hopeless ball: the player goes for the least bad shot it can think of
        clearance = np.where(np.isfinite(shots.flight_time), shots.net_clearance, -np.inf)
        index = int(np.argmax(clearance))
        probabilities = np.zeros(len(values))
        probabilities[index] = 1.0
        return Choice(index, shots, values, probabilities, situation, outlook)
    logits = np.where(usable, rationality * np.where(usable, values, 0.0), -np.inf)
    logits -= logits.max()
    probabilities = np.exp(logits)
    probabilities /= probabilities.sum()
    index = int(rng.choice(len(probabilities), p=probabilities))
    return Choice(index, shots, values, probabilities, situation, outlook)


def _next_situation(hitter: PlayerProfile, receiver: PlayerProfile, reception, ball: BallAtLine,
                    hit_y: np.ndarray, comfort: np.ndarray, time_to_ball: np.ndarray
                    ) -> tuple[Situation, np.ndarray]:
    """Predict the hitter's next own shot: the receiver's return is slower the less comfortable it was.

    The planner expects a return at half the receiver's speed range for its comfort
    to the middle of the hitter's half, met by the same rules as any ball; a receiver that
    was stretched stays off balance, and out of position, for a while. The hitter walks
    back from where it hit toward home meanwhile (after regaining balance itself), and the
    return may come to either side of the middle.
    """
    speed = receiver.min_speed + (speed_cap(receiver, reception.comfort) - receiver.min_speed) / 2.0
    start_x, start_y = -ball.x, -ball.y  # the receiver's frame
    back = launch_between(start_x, start_y, ball.z, RETURN_TARGET_X, 0.0, speed,
                          stroke_topspin(receiver, speed, reception.comfort))
    heading = np.arctan2(-start_y, RETURN_TARGET_X - start_x)
    meet = hitting_point(RETURN_TARGET_X, 0.0, heading, back.landing_velocity, back.spin, hitter.depth)
    time = np.where(np.isfinite(back.flight_time), back.flight_time, 0.6) + meet.after
    hitter_home = hitter.home_y  # in the receiver's frame the hitter's right-hand side is +y
    walked = np.clip((time_to_ball - OFF_BALANCE * (1.0 - comfort)) / RECOVERY_TIME, 0.0, 1.0)
    hitter_body = -hit_y + (hitter_home + hit_y) * walked
    side_y = meet.y[..., None] + np.array([-RETURN_SPREAD, RETURN_SPREAD])
    hitter_meets = receive(side_y, time[..., None], hitter_body[..., None], 0.0,
                           np.abs(side_y - (hitter_body[..., None] + hitter.forehand * ELBOW_OFFSET)),
                           meet.speed[..., None],
                           meet.forward[..., None], reaction_time=hitter.reaction_time,
                           acceleration=hitter.max_lateral_acceleration, top_speed=hitter.max_lateral_speed,
                           reach=hitter.reach)
    receiver_home = receiver.home_y  # the receiver faces −x: its right-hand side is +y
    share = np.clip((time - OFF_BALANCE * (1.0 - reception.comfort)) / RECOVERY_TIME, 0.0, 1.0)
    receiver_y = reception.body_y + (receiver_home - reception.body_y) * share
    receiver_vy = np.clip((receiver_home - reception.body_y) / RECOVERY_TIME, -receiver.max_lateral_speed,
                          receiver.max_lateral_speed) * (share < 1.0)
    # Back to the hitter's frame (turn the receiver's frame by 180°).
    delay = np.maximum(OFF_BALANCE * (1.0 - reception.comfort) - time, 0.0)
    situation = Situation(-meet.x, -meet.y, meet.z, _mean_last(hitter_meets.comfort), receiver_y, receiver_vy,
                          delay)
    return situation, _mean_last(hitter_meets.reach_probability)


def _mean_last(values: np.ndarray) -> np.ndarray:
    """Give ``values.mean(axis=-1)`` (the same sum and division) without ``ndarray.mean``'s overhead on small arrays."""
    return np.add.reduce(values, axis=-1) / values.shape[-1]


def _nan_to_zero(values: np.ndarray) -> np.ndarray:
    """Give ``values`` with NaN as 0: ``np.nan_to_num`` for the planner's arrays, which hold no infinities, cheaper."""
    return np.where(np.isnan(values), 0.0, values)

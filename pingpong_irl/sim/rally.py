"""One rally, stroke by stroke: decide (planner), execute with noise (pymunk), meet the ball (footwork).

Positions here are in the project frame; each decision is taken in the hitter's frame
(``side`` = +1 for a hitter at x < 0, −1 at x > 0: multiply x and y by it). A rally ends
when a ball fails (``net``/``out``: no legal bounce on the receiver's half) or when the
receiver cannot get to it (``winner``); a receiver who gets to the ball returns it, and a
bad return is that return's own failure (``net``/``out``) and makes the ball it failed to
return a ``winner``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..features import DEFAULT_ELBOW_OFFSET
from ..table import HALF_LENGTH
from .deciding import Aim, Decision, Line, Reach, answer
from .footwork import OFF_BALANCE, recover
from .meeting import meeting_after_bounce
from .physics import BallState, Flight, PhysicsSettings, fly
from .planning import Choice, Situation, error_std, sample_targets, stroke_topspin
from .profiles import PlayerProfile
from .serves import serve_candidates, serve_first_bounce


@dataclass
class Player:
    """A player during a rally: profile, end of the table, and lateral position and velocity at time t."""

    profile: PlayerProfile
    end: float  # −1: plays from x < 0; +1: from x > 0
    y: float
    vy: float
    t: float
    steady: float = 0.0
    """Time from which the player, off balance after a stretched stroke, can walk back."""

    @property
    def side(self) -> float:
        """+1 when the player's hitter's frame is the project frame, −1 when it is turned."""
        return -self.end

    @property
    def home(self) -> float:
        """Home lateral position in the project frame (own right-hand side is +y·end)."""
        return self.end * self.profile.home_y

    @property
    def elbow(self) -> float:
        """Lateral position of the playing elbow (right-handed: toward the player's right)."""
        return self.y + self.end * self.profile.forehand * DEFAULT_ELBOW_OFFSET

    def advance(self, t: float) -> None:
        """Walk back toward home until time ``t``."""
        p = self.profile
        start = max(self.t, min(self.steady, t))
        self.y, self.vy = recover(self.y, self.vy, self.home, t - start, p.max_lateral_acceleration,
                                  p.max_lateral_speed)
        self.t = t


@dataclass(frozen=True)
class RallyResult:
    """The strokes of a rally (stroke-table rows) and, when recorded, its ball track."""

    rows: list[dict]
    track: np.ndarray | None


def play_rally(server: PlayerProfile, receiver: PlayerProfile, server_end: float, rng: np.random.Generator,
               *, start_time: float, n_candidates: int, n_lookahead: tuple[int, ...], max_strokes: int,
               physics: PhysicsSettings, record: bool = False) -> RallyResult:
    """Play one rally from the serve to its end and give its strokes (its decisions taken one by one)."""
    game = rally_game(server, receiver, server_end, rng, start_time=start_time, n_candidates=n_candidates,
                      max_strokes=max_strokes, physics=physics, record=record)
    try:
        decision = next(game)
        while True:
            decision = game.send(answer([decision], n_lookahead)[0])
    except StopIteration as stop:
        return stop.value


def rally_game(server: PlayerProfile, receiver: PlayerProfile, server_end: float, rng: np.random.Generator,
               *, start_time: float, n_candidates: int, max_strokes: int, physics: PhysicsSettings,
               record: bool = False):
    """Play one rally as a generator: it yields a :class:`Decision` per shot and is sent the chosen
    :class:`Choice`, yields the :class:`Aim` of the executed shot and is sent its launch, yields the
    receiver's planned meeting :class:`Line` and is sent its x, yields the receiver's :class:`Reach`
    of the flown ball and is sent its reception, and returns
    the :class:`RallyResult`; many rallies can so be decided together (:mod:`.deciding`)."""
    hitter = Player(server, server_end, 0.0, 0.0, start_time)
    other = Player(receiver, -server_end, -server_end * receiver.home_y, 0.0, start_time)
    rows: list[dict] = []
    tracks: list[np.ndarray] = []
    comfort = 1.0
    ball: BallState | None = None
    t = start_time
    for index in range(max_strokes):
        other.advance(t)
        side = hitter.side
        if index == 0:
            situation, shots, firsts = serve_candidates(hitter.profile, side * other.y, rng, n_candidates)
            choice = yield Decision(situation, hitter.profile, other.profile, rng, shots=shots)
            first = serve_first_bounce(firsts, choice.index)
            hit = choice.situation
            hitter.y = side * float(hit.hit_y)
        else:
            hit = Situation(*(np.asarray(v, dtype=float) for v in (
                side * ball.x, side * ball.y, ball.z, comfort, side * other.y, side * other.vy,
                max(other.steady - t, 0.0))))
            scalar = Situation(*(np.asarray(getattr(hit, f), dtype=float).reshape(()) for f in
                                 Situation.__dataclass_fields__))
            targets = sample_targets(rng, hitter.profile, (n_candidates,), scalar.comfort)
            choice = yield Decision(scalar, hitter.profile, other.profile, rng, targets=targets)
            first = None
        start = yield from _execute(choice, first, hitter.profile, t, side, rng)
        line_x = yield _meeting_line(choice, other.profile)
        last_allowed = index == max_strokes - 1
        meet = _meeting_rule(side, other.profile)
        flight = fly(start, stop_x=None if last_allowed else side * line_x, settings=physics, record=record,
                     meet=None if last_allowed else meet)
        if record and flight.track is not None:
            tracks.append(flight.track if not tracks else flight.track[1:])
        row = _stroke_row(index, hitter, other, start, choice, comfort)
        bounce = _legal_bounce(flight, side, serve=index == 0)
        if bounce is None:
            row.update(outcome="net" if any(c.kind == "net" for c in flight.contacts) else "out")
            if rows:  # a failed return: the ball it failed to return won the rally
                rows[-1]["outcome"] = "winner"
            rows.append(row)
            break
        row.update(bounce_x=bounce.x, bounce_y=bounce.y, t_bounce=bounce.t)
        met = (yield from _meet(flight, other, start, side)) if flight.reason == "hit_line" else None
        if met is None or last_allowed:
            row.update(outcome="winner")
            rows.append(row)
            break
        row.update(outcome="in")
        rows.append(row)
        comfort, other.y = float(met.comfort), float(met.body_y)
        other.vy, other.t = 0.0, flight.end.t
        other.steady = flight.end.t + OFF_BALANCE * (1.0 - comfort)
        hitter.vy, hitter.t = 0.0, t
        ball, t = flight.end, flight.end.t
        hitter, other = other, hitter
    winner_id = rows[-1]["hitter"] if rows[-1]["outcome"] == "winner" else rows[-1]["receiver"]
    for row in rows:
        row["rally_winner"] = winner_id
    track = np.concatenate(tracks) if record and tracks else None
    return RallyResult(rows, track)


def _execute(choice: Choice, first: tuple[float, float] | None, player: PlayerProfile, t: float, side: float,
             rng: np.random.Generator):
    """Give the ball just after the hit: the chosen shot with the player's execution noise.

    A generator step of the rally: it yields the :class:`Aim` whose launch it needs and is
    sent that launch (the launches of many rallies are computed together).
    """
    shots, k, hit = choice.shots, choice.index, choice.situation
    speed = float(shots.speed[k])
    sigma = float(error_std(player, speed, hit.comfort, hit.hit_z))
    actual_speed = max(speed * (1.0 + player.speed_noise * rng.standard_normal()), 1.0)
    aim = np.array(first if first is not None else (shots.target_x[k], shots.target_y[k]), dtype=float)
    scale = 0.5 if first is not None else 1.0  # a serve's error at its first bounce grows by the second
    aim = aim + scale * sigma * rng.standard_normal(2)
    topspin = float(shots.topspin[k]) if first is not None else float(stroke_topspin(player, actual_speed,
                                                                                     hit.comfort))
    position = np.array([hit.hit_x, hit.hit_y, hit.hit_z], dtype=float)
    shot = yield Aim(position, aim, actual_speed, topspin)
    if shot.feasible:
        velocity, spin = shot.velocity, shot.spin
    elif not np.isfinite(shots.velocity[k]).all():  # nothing was playable: a flat swing at the aim
        heading = np.arctan2(aim[1] - position[1], aim[0] - position[0])
        velocity = actual_speed * np.array([np.cos(0.1) * np.cos(heading), np.cos(0.1) * np.sin(heading),
                                            np.sin(0.1)])
        spin = np.zeros(3)
    else:  # the aim cannot be reached at this speed: the planned launch, mis-hit by the same error
        velocity = shots.velocity[k] * (actual_speed / speed)
        tilt = sigma / max(float(np.hypot(*(aim - position[:2]))), 0.5)
        velocity = _tilt(velocity, tilt * rng.standard_normal())
        spin = shots.spin[k]
    return BallState(t=t, x=side * position[0], y=side * position[1], z=float(position[2]),
                     vx=side * float(velocity[0]), vy=side * float(velocity[1]), vz=float(velocity[2]),
                     wx=side * float(spin[0]), wy=side * float(spin[1]), wz=float(spin[2]))


def _meeting_rule(side: float, receiver: PlayerProfile):
    """Give the callback that places the receiver's hitting line from the ball's actual bounce."""

    def line(x: float, y: float, t: float, after: tuple) -> float:
        vx, vy, vz, wx, wy, wz = after
        velocity = np.array([side * vx, side * vy, vz])
        spin = np.array([side * wx, side * wy, wz])
        ball = meeting_after_bounce(side * x, side * y, np.arctan2(velocity[1], velocity[0]), velocity, spin,
                                    receiver.depth)
        return side * float(ball.x)

    return line


def _meeting_line(choice: Choice, receiver: PlayerProfile) -> Line:
    """Give the request for x (hitter's frame) of the line where the receiver means to meet the planned ball."""
    shots, k, hit = choice.shots, choice.index, choice.situation
    heading = np.arctan2(shots.target_y[k] - hit.hit_y, shots.target_x[k] - hit.hit_x)
    return Line(shots.target_x[k], shots.target_y[k], heading, shots.landing_velocity[k], shots.spin[k],
                receiver.depth)


def _tilt(velocity: np.ndarray, angle: float) -> np.ndarray:
    """Turn a velocity up (angle > 0) or down about the horizontal axis across it."""
    horizontal = float(np.hypot(velocity[0], velocity[1]))
    speed = float(np.linalg.norm(velocity))
    elevation = np.arctan2(velocity[2], horizontal) + angle
    scale = speed * np.cos(elevation) / max(horizontal, 1e-9)
    return np.array([velocity[0] * scale, velocity[1] * scale, speed * np.sin(elevation)])


def _legal_bounce(flight: Flight, side: float, serve: bool):
    """Give the bounce on the receiver's half if the ball got there legally, else None."""
    tables = [c for c in flight.contacts if c.kind == "table"]
    receiver_half = [c for c in tables if side * c.x > 0]
    if not receiver_half:
        return None
    first = receiver_half[0]
    before = [c for c in tables if c.t < first.t]
    if serve:
        return first if len(before) == 1 and side * before[0].x < 0 else None
    return first if not before else None


def _meet(flight: Flight, receiver: Player, start: BallState, side: float):
    """Give the receiver's reception of a ball at its hitting line, or None when out of reach.

    A generator step of the rally: it yields the :class:`Reach` it needs and is sent the reception.
    """
    second = [c for c in flight.contacts if c.kind == "table" and side * c.x > 0][1:]
    if second:  # bounced twice before the receiver's line
        return None
    end = flight.end
    p = receiver.profile
    speed = float(np.sqrt(end.vx**2 + end.vy**2 + end.vz**2))
    off_balance = max(receiver.steady - start.t, 0.0)  # a receiver still off balance reacts late
    met = yield Reach(end.y, end.t - start.t, receiver.y, receiver.vy, abs(end.y - receiver.elbow), speed,
                      HALF_LENGTH + p.depth - side * end.x, p.reaction_time + off_balance,
                      p.max_lateral_acceleration, p.max_lateral_speed, p.reach)
    return met if float(met.margin) >= 0.0 else None


def _stroke_row(index: int, hitter: Player, receiver: Player, start: BallState, choice: Choice,
                comfort: float) -> dict:
    """Give the stroke-table row of a stroke (outcome and bounce are filled in by the caller)."""
    side, k = hitter.side, choice.index
    return {
        "stroke_index": index, "hitter": hitter.profile.id, "receiver": receiver.profile.id,
        "t_hit": start.t, "hit_x": start.x, "hit_y": start.y, "hit_z": start.z,
        "vx": start.vx, "vy": start.vy, "vz": start.vz,
        "bounce_x": np.nan, "bounce_y": np.nan, "t_bounce": np.nan,
        "spin_x": start.wx, "spin_y": start.wy, "spin_z": start.wz,
        "hitter_x": hitter.end * (HALF_LENGTH + hitter.profile.depth), "hitter_y": hitter.y,
        "receiver_x": receiver.end * (HALF_LENGTH + receiver.profile.depth),
        "receiver_y": receiver.y, "receiver_vx": 0.0, "receiver_vy": receiver.vy,
        "receiver_elbow_y": receiver.elbow,
        "hitter_handedness": hitter.profile.handedness, "receiver_handedness": receiver.profile.handedness,
        "technique": "serve" if index == 0 else ("smash" if choice.shots.speed[k] >= 20 else "drive"),
        "target_x": side * float(choice.shots.target_x[k]), "target_y": side * float(choice.shots.target_y[k]),
        "comfort": comfort,
        "planned_p_error": float(choice.outlook.features["lost"][k]),
        "planned_p_winner": float(choice.outlook.features["won"][k]),
        "planned_value": float(choice.values[k]),
    }

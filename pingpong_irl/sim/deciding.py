"""Deciding the shots of many rallies together: one vectorised planner call per kind of decision.

A rally (:func:`pingpong_irl.sim.rally.rally_game`) stops at each shot with a
:class:`Decision` whose random draws are already made from the rally's own stream. The
planner values the candidates of every waiting rally with the same hitter, receiver and
candidate count in one call on (rallies, candidates) arrays (players count as the same when
all the planner reads of them, everything but the id, is equal), then draws each rally's shot
from that rally's stream. Every planner operation is elementwise along the rallies or a
reduction along the candidates, so each rally's values are the same as when it is decided
alone, bit for bit, and the strokes do not depend on which rallies are decided together;
numpy's per-call cost, which dominates on a few dozen candidates, is paid once per group.
"""

from __future__ import annotations

from collections.abc import Generator
from dataclasses import dataclass

import numpy as np

from ..ballistics import launch
from .footwork import Reception, receive
from .meeting import hitting_point
from .planning import Choice, Outlook, Shots, Situation, _draw, shots_to, window_values
from .profiles import PlayerProfile


@dataclass(frozen=True)
class Decision:
    """A shot a rally waits for: the hitter's situation (scalar fields), its candidates and its stream.

    A serve comes with its candidate ``shots``; any other shot with its candidate
    ``targets`` (target_x, target_y, speed), whose launches the planner computes.
    """

    situation: Situation
    hitter: PlayerProfile
    receiver: PlayerProfile
    rng: np.random.Generator
    shots: Shots | None = None
    targets: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None


@dataclass(frozen=True)
class Aim:
    """A shot a rally executes: hit point (3,), aim (2,), speed and topspin, whose launch it waits for."""

    position: np.ndarray
    aim: np.ndarray
    speed: float
    topspin: float


@dataclass(frozen=True)
class ShotLaunch:
    """The launch of one :class:`Aim` (a row of :class:`pingpong_irl.ballistics.Launch`)."""

    velocity: np.ndarray
    spin: np.ndarray
    feasible: np.bool_


@dataclass(frozen=True)
class Line:
    """Where a receiver means to meet a planned ball: its bounce, heading, landing velocity (3,), spin (3,)
    and the receiver's depth (the arguments of :func:`pingpong_irl.sim.meeting.hitting_point`)."""

    bounce_x: float
    bounce_y: float
    heading: float
    landing_velocity: np.ndarray
    spin: np.ndarray
    depth: float


def meeting_lines(lines: list[Line]) -> list[float]:
    """Give x of every receiver's meeting line in one call (the same values as one call each)."""
    ball = hitting_point(np.array([a.bounce_x for a in lines]), np.array([a.bounce_y for a in lines]),
                         np.array([a.heading for a in lines]), np.stack([a.landing_velocity for a in lines]),
                         np.stack([a.spin for a in lines]), np.array([a.depth for a in lines]))
    return [float(x) for x in ball.x]


@dataclass(frozen=True)
class Reach:
    """A receiver meeting a flown ball: the arguments of :func:`pingpong_irl.sim.footwork.receive`, one each."""

    ball_y: float
    time_to_ball: float
    body_y: float
    body_vy: float
    elbow_distance: float
    ball_speed: float
    forward_distance: float
    reaction_time: float
    acceleration: float
    top_speed: float
    reach: float


def receptions(reaches: list[Reach]) -> list[Reception]:
    """Give every receiver's reception in one call (the same values as one call each)."""
    column = {f: np.array([getattr(r, f) for r in reaches]) for f in Reach.__dataclass_fields__}
    ball = [column.pop(f) for f in ("ball_y", "time_to_ball", "body_y", "body_vy", "elbow_distance", "ball_speed",
                                    "forward_distance")]
    met = receive(*ball, **column)
    return [Reception(*(getattr(met, f)[r] for f in Reception.__dataclass_fields__)) for r in range(len(reaches))]


def answer(requests: list, n_lookahead: tuple[int, ...]) -> list:
    """Give the answer to every request of waiting rallies, in order: a choice per decision, a launch per aim,
    an x per meeting line, a reception per reach."""
    out: list = [None] * len(requests)
    for kind, solve in ((Decision, lambda rs: decide(rs, n_lookahead)), (Aim, launch_aims), (Line, meeting_lines),
                        (Reach, receptions)):
        members = [i for i, r in enumerate(requests) if isinstance(r, kind)]
        if members:
            for i, result in zip(members, solve([requests[i] for i in members]), strict=True):
                out[i] = result
    return out


def launch_aims(aims: list[Aim]) -> list[ShotLaunch]:
    """Give the launches of many aims in one call (the same values as one call each)."""
    shot = launch(np.stack([a.position for a in aims]), np.stack([a.aim for a in aims]),
                  np.array([a.speed for a in aims]), np.array([a.topspin for a in aims]))
    return [ShotLaunch(shot.velocity[r], shot.spin[r], shot.feasible[r]) for r in range(len(aims))]


def decide(decisions: list[Decision], n_lookahead: tuple[int, ...]) -> list[Choice]:
    """Give the chosen shot of every decision, in order, valuing alike decisions in one call each."""
    groups: dict[tuple, list[int]] = {}
    keys: dict[int, tuple] = {}
    for i, d in enumerate(decisions):
        count = len(d.shots.speed) if d.shots is not None else len(d.targets[0])
        hitter, receiver = (keys.setdefault(id(p), _planning_key(p)) for p in (d.hitter, d.receiver))
        groups.setdefault((hitter, receiver, d.shots is None, count), []).append(i)
    choices: list[Choice | None] = [None] * len(decisions)
    for members in groups.values():
        group = [decisions[i] for i in members]
        for i, choice in zip(members, _decide_group(group, n_lookahead), strict=True):
            choices[i] = choice
    return choices


def _planning_key(profile: PlayerProfile) -> tuple:
    """Give what the planner reads of a profile (all but its id): players alike in it are decided together."""
    return tuple((name, tuple(sorted(value.items())) if name == "weights" else value)
                 for name, value in vars(profile).items() if name != "id")


def _decide_group(group: list[Decision], n_lookahead: tuple[int, ...]) -> list[Choice]:
    """Value the candidates of decisions with one hitter, receiver and candidate count together; draw each."""
    hitter, receiver = group[0].hitter, group[0].receiver
    fields = Situation.__dataclass_fields__
    situation = Situation(*(np.array([float(getattr(d.situation, f)) for d in group]) for f in fields))
    if group[0].shots is None:
        tx, ty, speed = (np.stack([d.targets[k] for d in group]) for k in range(3))
        shots = shots_to(situation, tx, ty, speed, hitter)
    else:
        shots = Shots(*(np.stack([getattr(d.shots, f) for d in group]) for f in Shots.__dataclass_fields__))
    values, outlook = window_values(situation, shots, hitter, receiver, None, n_lookahead)
    out = []
    for r, d in enumerate(group):
        own_shots = Shots(*(getattr(shots, f)[r] for f in Shots.__dataclass_fields__))
        own = Outlook({name: v[r] for name, v in outlook.features.items()}, outlook.gain[r], outlook.kept[r],
                      outlook.ending[r], outlook.p_continue[r], None)
        out.append(_draw(d.situation, own_shots, values[r], own, hitter.rationality, d.rng))
    return out


def play_together(games: list[Generator], n_lookahead: tuple[int, ...]) -> list:
    """Run rally generators side by side, deciding their waiting shots together; give their results in order."""
    results: list = [None] * len(games)
    waiting: dict[int, Decision | Aim | Line | Reach] = {}
    for i in range(len(games)):
        _advance(games, i, None, waiting, results)
    while waiting:
        order = list(waiting)
        for i, reply in zip(order, answer([waiting.pop(i) for i in order], n_lookahead), strict=True):
            _advance(games, i, reply, waiting, results)
    return results


def _advance(games: list[Generator], i: int, reply, waiting: dict, results: list) -> None:
    """Send game ``i`` its answer (None to start it) and file its next request or its result."""
    try:
        waiting[i] = games[i].send(reply)
    except StopIteration as stop:
        results[i] = stop.value

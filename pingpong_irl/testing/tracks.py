"""Ball tracks with known truth, and the metric that scores a hit-and-bounce detector on them.

:func:`synthetic_tracks` flies rallies with the project's drag + Magnus model
(:func:`pingpong_irl.ballistics.integrate`) and simple table bounces (restitution
:data:`~pingpong_irl.ballistics.TABLE_RESTITUTION`, Coulomb friction
:data:`~pingpong_irl.ballistics.TABLE_FRICTION`), samples them like a camera (rate, noise)
and gives the tracks in the simulator's TT3D layout with the true strokes.
:func:`degrade_tracks` turns any dense track (the simulator's, at its physics rate) into
camera-like samples, and :func:`score_detection` compares detected strokes with the truth:
hit precision and recall, and the bounce-position error.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..ballistics import TABLE_FRICTION, TABLE_RESTITUTION, integrate, topspin_vector
from ..loaders.tt3d import DEFAULT_PLAYERS
from ..rallies import credit_forced_errors
from ..strokes import validate_strokes
from ..table import BALL_RADIUS, HALF_LENGTH, HALF_WIDTH, NET_HEIGHT

TRACK_COLUMNS = ("match_id", "rally_id", "Timestamp", "X", "Y", "Z")
"""The simulator's ball-track layout: TT3D axes (X = −y, Y = x, Z = z), one row per sample."""
PLAYERS = DEFAULT_PLAYERS
"""Player ids: the one at the x < 0 end, the one at the x > 0 end (the tt3d loader's default)."""


def synthetic_tracks(n_rallies: int = 20, *, rate_hz: float = 180.0, noise_m: float = 0.002,
                     random_state: int | np.random.Generator | None = 0, max_strokes: int = 6,
                     physics_dt: float = 2e-3, match_id: str = "synthetic",
                     rally_spacing_s: float = 10.0, untracked_s: float = 0.0) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Give (tracks, truth): sampled ball tracks of ``n_rallies`` rallies and their true strokes.

    Every rally starts with a serve (own-half bounce, then the receiver's half), has 1 to
    ``max_strokes`` strokes, and ends with a winner or (one rally in four) a ball long
    past the end line. Tracks are sampled at ``rate_hz`` [Hz] with Gaussian noise
    ``noise_m`` [m] per axis; rallies start ``rally_spacing_s`` apart on one clock.
    ``untracked_s`` hides the samples that close to every return's hit, as in the TT3D
    recordings, where the ball is not tracked near the racket. All
    rallies fly in lockstep, stroke by stroke, so each flight phase is one vectorised
    integration of every candidate shot.
    """
    rng = np.random.default_rng(random_state)
    n_strokes = rng.integers(1, max_strokes + 1, n_rallies)
    ends_long = rng.random(n_rallies) < 0.25
    direction = rng.choice([-1.0, 1.0], n_rallies)  # +1: the server stands at x < 0
    p = np.column_stack([-direction * rng.uniform(1.45, 1.65, n_rallies), rng.uniform(-0.5, 0.5, n_rallies),
                         rng.uniform(0.25, 0.35, n_rallies)])
    clock = np.arange(n_rallies) * float(rally_spacing_s)
    truth, dense = [], [[] for _ in range(n_rallies)]
    for k in range(int(n_strokes.max())):  # a loop over stroke numbers; rallies advance together
        active = np.flatnonzero(n_strokes > k)
        last = n_strokes[active] == k + 1
        shot = _draw(rng, p[active], direction[active], serve=k == 0, long=last & ends_long[active] & (k > 0),
                     last=last, dt=physics_dt)
        for row, r in enumerate(active):  # gather each rally's chosen flight (rallies are few)
            flight = shot["flights"][row]
            hitter, receiver = PLAYERS if direction[r] > 0 else PLAYERS[::-1]
            bounce = flight["bounce"]
            truth.append({"rally_id": f"r{r:03d}", "stroke_index": k, "hitter": hitter, "receiver": receiver,
                          "t_hit": clock[r], "hit_x": p[r, 0], "hit_y": p[r, 1], "hit_z": p[r, 2],
                          "vx": shot["v"][row, 0], "vy": shot["v"][row, 1], "vz": shot["v"][row, 2],
                          "bounce_x": bounce[1], "bounce_y": bounce[2], "t_bounce": clock[r] + bounce[0],
                          "spin_x": shot["w"][row, 0], "spin_y": shot["w"][row, 1], "spin_z": shot["w"][row, 2],
                          "outcome": "in" if not last[row] else ("winner" if np.isfinite(bounce[1]) else "out")})
            dense[r].append(np.column_stack([clock[r] + flight["t"], flight["p"]])[(1 if k else 0):])
            clock[r] += flight["t"][-1]
            p[r] = flight["p"][-1]
        direction[active] = -direction[active]
    frame = pd.DataFrame(truth)
    last_rows = frame.groupby("rally_id").tail(1).set_index("rally_id")
    winner = np.where(last_rows["outcome"] == "winner", last_rows["hitter"], last_rows["receiver"])
    frame["rally_winner"] = frame["rally_id"].map(dict(zip(last_rows.index, winner, strict=True)))
    frame.insert(0, "match_id", match_id)
    frame["source"] = "synthetic-tracks"
    frame = frame.sort_values(["rally_id", "stroke_index"]).reset_index(drop=True)
    frame, _ = credit_forced_errors(frame)
    samples = [pd.DataFrame(np.concatenate(d), columns=["Timestamp", "x", "y", "z"]).assign(rally_id=f"r{r:03d}")
               for r, d in enumerate(dense)]
    tracks = pd.concat(samples, ignore_index=True)
    exact = pd.DataFrame({"match_id": match_id, "rally_id": tracks["rally_id"], "Timestamp": tracks["Timestamp"],
                          "X": -tracks["y"], "Y": tracks["x"], "Z": tracks["z"]})
    sampled = degrade_tracks(exact, rate_hz=rate_hz, noise_m=noise_m, random_state=rng)
    if untracked_s > 0:
        returns = np.sort(frame.loc[frame["stroke_index"] > 0, "t_hit"].to_numpy())
        at = np.clip(np.searchsorted(returns, sampled["Timestamp"].to_numpy()), 1, max(len(returns) - 1, 1))
        near = np.minimum(np.abs(sampled["Timestamp"].to_numpy() - returns[at - 1]),
                          np.abs(sampled["Timestamp"].to_numpy() - returns[np.minimum(at, len(returns) - 1)]))
        sampled = sampled[near >= untracked_s].reset_index(drop=True) if len(returns) else sampled
    return sampled, validate_strokes(frame)


def degrade_tracks(tracks: pd.DataFrame, *, rate_hz: float = 180.0, noise_m: float = 0.002,
                   random_state: int | np.random.Generator | None = 0) -> pd.DataFrame:
    """Give dense tracks (TT3D layout) resampled at ``rate_hz`` with Gaussian noise ``noise_m`` [m].

    Each rally is sampled on its own uniform clock by linear interpolation of the dense
    samples, as a camera would see it; ``rate_hz=None`` keeps the original samples.
    """
    rng = np.random.default_rng(random_state)
    parts = []
    for keys, track in tracks.groupby(["match_id", "rally_id"], sort=False):  # a loop over rallies
        t = track["Timestamp"].to_numpy(dtype=float)
        if rate_hz:
            grid = np.arange(t[0], t[-1], 1.0 / rate_hz)
            values = {c: np.interp(grid, t, track[c].to_numpy(dtype=float)) for c in ("X", "Y", "Z")}
        else:
            grid, values = t, {c: track[c].to_numpy(dtype=float) for c in ("X", "Y", "Z")}
        noisy = {c: v + rng.normal(0.0, noise_m, v.shape) if noise_m else v for c, v in values.items()}
        parts.append(pd.DataFrame({"match_id": keys[0], "rally_id": keys[1], "Timestamp": grid, **noisy}))
    return pd.concat(parts, ignore_index=True)


def score_detection(detected: pd.DataFrame, truth: pd.DataFrame, *, tolerance_s: float = 0.03,
                    by: tuple[str, ...] = ("match_id", "rally_id")) -> dict[str, float]:
    """Score detected strokes against true ones: hit precision, recall, bounce errors [m].

    A detected hit matches the nearest unmatched true hit of the same group (``by``;
    empty: the whole table on one clock) within ``tolerance_s``. The bounce error is the
    distance between matched strokes' receiver-half bounces, where both have one.
    """
    matched_truth, errors, hits = 0, [], 0
    groups = truth.groupby(list(by), sort=False) if by else [((), truth)]
    found = dict(iter(detected.groupby(list(by), sort=False))) if by else {(): detected}
    for key, true in groups:  # a loop over rallies; matching inside is vectorised
        mine = found.get(key if not isinstance(key, tuple) or len(key) != 1 else key[0])
        if mine is None:
            mine = found.get(key)
        if mine is None or len(mine) == 0:
            continue
        hits += 0
        gap = np.abs(mine["t_hit"].to_numpy()[:, None] - true["t_hit"].to_numpy()[None, :])
        used_rows, used_cols = set(), set()
        for flat in np.argsort(gap, axis=None):
            i, j = divmod(int(flat), gap.shape[1])
            if gap[i, j] > tolerance_s:
                break
            if i in used_rows or j in used_cols:
                continue
            used_rows.add(i)
            used_cols.add(j)
            d = np.hypot(mine["bounce_x"].iloc[i] - true["bounce_x"].iloc[j],
                         mine["bounce_y"].iloc[i] - true["bounce_y"].iloc[j])
            if np.isfinite(d):
                errors.append(d)
        matched_truth += len(used_cols)
    n_detected, n_true = len(detected), len(truth)
    errors = np.asarray(errors)
    return {
        "hits_true": float(n_true), "hits_detected": float(n_detected), "hits_matched": float(matched_truth),
        "precision": matched_truth / n_detected if n_detected else float("nan"),
        "recall": matched_truth / n_true if n_true else float("nan"),
        "bounces_compared": float(errors.size),
        "bounce_error_median_m": float(np.median(errors)) if errors.size else float("nan"),
        "bounce_error_p90_m": float(np.quantile(errors, 0.9)) if errors.size else float("nan"),
    }


# --- the physics of the synthetic rallies ----------------------------------------------

_CANDIDATES = 32
"""Shots drawn per rally and stroke; the first valid one is flown."""


def _draw(rng: np.random.Generator, p: np.ndarray, direction: np.ndarray, *, serve: bool, long: np.ndarray,
          last: np.ndarray, dt: float) -> dict:
    """Draw candidate shots for every rally at once and keep each rally's first valid one."""
    n, c = len(p), _CANDIDATES
    start = np.repeat(p, c, axis=0)
    way = np.repeat(direction, c)
    is_long, is_last = np.repeat(long, c), np.repeat(last, c)
    if serve:
        target = np.column_stack([-way * rng.uniform(0.7, 1.1, n * c), start[:, 1] + rng.uniform(-0.2, 0.2, n * c)])
        flight_time = rng.uniform(0.1, 0.14, n * c)
    else:
        depth = np.where(is_long, rng.uniform(1.5, 1.8, n * c), rng.uniform(0.4, 1.2, n * c))
        target = np.column_stack([way * depth, rng.uniform(-0.6, 0.6, n * c)])
        flight_time = rng.uniform(0.3, 0.55, n * c)
    v = np.empty((n * c, 3))
    v[:, :2] = (target - start[:, :2]) / flight_time[:, None]  # drag-free first guess
    v[:, 2] = (BALL_RADIUS - start[:, 2] + 0.5 * 9.81 * flight_time**2) / flight_time
    w = topspin_vector(v[:, :2], rng.uniform(-40.0, 120.0, n * c))
    for _ in range(2):  # rescale the horizontal speed so that each ball lands at its target's distance
        t, pos, _ = integrate(start, v, w, 1.0, dt)
        down = pos[:, :, 2] <= BALL_RADIUS
        k = np.where(down.any(axis=0), down.argmax(axis=0), len(t) - 1)
        reached = np.hypot(*(pos[k, np.arange(n * c), :2] - start[:, :2]).T)
        v[:, :2] *= (np.hypot(*(target - start[:, :2]).T) / np.maximum(reached, 1e-3))[:, None]
    hit_when = np.where(is_last, np.nan, rng.uniform(0.3, 0.9, n * c))
    flights = _fly(start, v, w, serve=serve, direction=way, hit_when=hit_when, dt=dt)
    landed = np.isfinite(flights["bounce"][:, 1])
    good = flights["valid"] & np.where(is_long, ~landed, landed)
    good &= is_last | (flights["end"][:, 0] * way > 0.5)
    good = good.reshape(n, c)
    if not good.any(axis=1).all():  # pragma: no cover - 32 draws always hold a valid shot in practice
        raise RuntimeError("could not draw a valid synthetic shot; raise _CANDIDATES")
    chosen = np.arange(n) * c + good.argmax(axis=1)
    return {"v": v[chosen], "w": w[chosen], "flights": [flights["take"](i) for i in chosen]}


def _fly(p: np.ndarray, v: np.ndarray, w: np.ndarray, *, serve: bool, direction: np.ndarray,
         hit_when: np.ndarray, dt: float) -> dict:
    """Fly every candidate shot with table bounces, phase by phase (one integration per phase).

    Gives ``valid`` (a serve lands first on its own half; every ball clears the net and
    does not land on the hitter's half), the receiver-half ``bounce`` (t, x, y relative to
    the hit; NaN when the ball missed the table), the ``end`` position and ``take(i)``,
    which gathers ball i's samples (t, x, y, z) from every phase. The receiver hits the
    ball after its bounce at the fraction ``hit_when`` of the time it stays 12 cm or more
    above the surface (NaN: nobody hits it, and it flies on until it lands or drops).
    """
    n = len(p)
    balls = np.arange(n)
    valid = np.ones(n, dtype=bool)
    clock = np.zeros(n)
    bounce = np.full((n, 3), np.nan)
    phases = []
    if serve:  # to the serve's own-half bounce
        t, pos, vel = integrate(p, v, w, 0.8, dt)
        k, tc, pc, vc = _contacts(t, pos, vel, len(t))
        valid &= (k > 0) & (np.sign(pc[:, 0]) == -direction)
        phases.append((clock.copy(), t, pos, np.maximum(k, 1), tc, pc))
        clock, p, v = clock + np.nan_to_num(tc), np.where(valid[:, None], pc, p), _bounce(vc)
    t, pos, vel = integrate(p, v, w, 0.9, dt)
    floor = pos[:, :, 2] < -0.6
    stop = np.where(floor.any(axis=0), floor.argmax(axis=0) + 1, len(t))
    k, tc, pc, vc = _contacts(t, pos, vel, stop)
    landed = k > 0
    valid &= ~landed | (np.sign(pc[:, 0]) == direction)
    valid &= ~_into_net(pos, np.where(landed, k, stop))
    phases.append((clock.copy(), t, pos, np.where(landed, k, stop), np.where(landed, tc, np.nan), pc))
    bounce[landed] = np.column_stack([clock + tc, pc[:, 0], pc[:, 1]])[landed]
    clock = clock + np.where(landed, tc, 0.0)
    t, pos, vel = integrate(np.where(landed[:, None], pc, p), _bounce(vc), w, 0.6, dt)
    high = pos[:, :, 2] >= 0.12
    rose = np.maximum.accumulate(high, axis=0)
    fallen = rose & ~high
    first_low = np.where(fallen.any(axis=0), fallen.argmax(axis=0), len(t) - 1)
    first_low = np.where(high.any(axis=0), first_low, 1)  # balls that never rise keep one sample
    again, _, _, _ = _contacts(t, pos, vel, len(t))
    hit = np.round(np.nan_to_num(hit_when, nan=1.0) * first_low).astype(int).clip(1, len(t) - 1)
    valid &= ~np.isfinite(hit_when) | (first_low * dt >= 0.08)
    end = np.where(np.isfinite(hit_when), hit, np.where(again > 0, again, len(t) - 1))
    phases.append((clock.copy(), t, pos, np.where(landed, end + 1, 1), np.full(n, np.nan), pc))
    last_phase = np.where(landed, end, phases[-2][3] - 1)
    end_pos = np.where(landed[:, None], pos[end, balls], phases[-2][2][last_phase, balls])

    def take(i: int) -> dict:
        times, points = [], []
        for start, t, pos, stop, tc, pc in phases:
            times.append(start[i] + t[: stop[i]])
            points.append(pos[: stop[i], i])
            if np.isfinite(tc[i]):
                times.append([start[i] + tc[i]])
                points.append(pc[i][None, :])
        out_t, out_p = np.concatenate(times), np.concatenate(points)
        keep = np.r_[True, np.diff(out_t) > 1e-9]  # each phase restarts at the previous contact
        return {"t": out_t[keep], "p": out_p[keep], "bounce": bounce[i]}

    return {"valid": valid, "bounce": bounce, "end": end_pos, "take": take}


def _contacts(t: np.ndarray, pos: np.ndarray, vel: np.ndarray, stop: np.ndarray | int):
    """Give each ball's first table contact before ``stop``: (index, time, position, velocity).

    The index is that of the first sample past the contact (0 when there is none; the
    other values are then NaN); the contact is interpolated linearly between samples.
    """
    z = pos[:, :, 2]
    down = (z[1:] <= BALL_RADIUS) & (z[:-1] > BALL_RADIUS) & (vel[1:, :, 2] < 0)
    down &= (np.abs(pos[1:, :, 0]) <= HALF_LENGTH) & (np.abs(pos[1:, :, 1]) <= HALF_WIDTH)
    down &= (np.arange(1, len(t))[:, None] < np.broadcast_to(stop, z.shape[1:])[None, :])
    has = down.any(axis=0)
    k = np.where(has, down.argmax(axis=0) + 1, 0)
    balls = np.arange(z.shape[1])
    before, after = np.maximum(k - 1, 0), np.maximum(k, 1)
    with np.errstate(invalid="ignore", divide="ignore"):
        frac = (z[before, balls] - BALL_RADIUS) / (z[before, balls] - z[after, balls])
    frac = np.where(has, frac, np.nan)
    pc = pos[before, balls] + frac[:, None] * (pos[after, balls] - pos[before, balls])
    pc[:, 2] = BALL_RADIUS
    vc = vel[before, balls] + frac[:, None] * (vel[after, balls] - vel[before, balls])
    return k, t[before] + frac * (t[1] - t[0]), pc, vc


def _bounce(v: np.ndarray) -> np.ndarray:
    """Give velocities after a table bounce: restitution on vz, Coulomb friction on the slide."""
    out = np.array(v, dtype=float)
    out[:, 2] = -TABLE_RESTITUTION * v[:, 2]
    tangential = np.hypot(v[:, 0], v[:, 1])
    with np.errstate(invalid="ignore", divide="ignore"):
        keep = 1.0 - TABLE_FRICTION * (1.0 + TABLE_RESTITUTION) * np.abs(v[:, 2]) / tangential
    keep = np.clip(np.nan_to_num(keep, nan=1.0), 0.6, 1.0)  # rolling caps the loss of a hollow ball
    out[:, :2] = v[:, :2] * keep[:, None]
    return out


def _into_net(pos: np.ndarray, stop: np.ndarray) -> np.ndarray:
    """Tell which balls cross x = 0 (before ``stop``) with their bottom below the net's top."""
    x = pos[:, :, 0]
    cross = np.sign(x[1:]) != np.sign(x[:-1])
    cross &= np.arange(1, len(x))[:, None] < stop[None, :]
    has = cross.any(axis=0)
    k = cross.argmax(axis=0)
    z = pos[k, np.arange(x.shape[1]), 2]
    return has & (z - BALL_RADIUS < NET_HEIGHT)

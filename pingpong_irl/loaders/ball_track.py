"""Hits and table bounces found in 3D ball tracks (project frame), vectorised over all rallies.

A *hit* reverses the ball's travel along the table (x): the track's x has a turning point
there, away from the net (a turning point at the net is the ball bouncing off the net).
A *bounce* is a local minimum of the ball's height near the surface, over the table,
where the ball goes from falling to rising. Both are refined by local polynomial fits
(quadratic in time, over a few tens of milliseconds on each side), never by differences
of two samples: a hit's time is where the incoming and outgoing fits of x meet, a
bounce's time where the falling and rising fits of z meet, and the outgoing velocity is
the derivative of the outgoing fits at the hit.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from ..table import BALL_RADIUS, HALF_LENGTH, HALF_WIDTH, NET_HEIGHT, NET_OVERHANG


@dataclass(frozen=True)
class TrackSettings:
    """Tuning of the detector; the defaults suit 100–2000 Hz tracks with mm–cm noise."""

    slope_window_s: float = 0.02
    """Half-width [s] of the local line fit whose slope tells the direction of travel."""
    fit_window_s: float = 0.08
    """Span [s] of samples on each side of an event used by its polynomial fits."""
    velocity_window_s: float = 0.08
    """Span [s] after a hit used to fit the outgoing position and velocity."""
    min_run_m: float = 0.25
    """A stretch of one direction covering less than this [m] along x is noise (or a toss), not a flight."""
    net_zone_m: float = 0.2
    """A turning point this close to the net (|x|) is the net, not a racket."""
    bounce_height_m: float = 0.08
    """A height minimum above this [m] (ball centre over the surface) is not a table bounce."""
    table_margin_m: float = 0.15
    """How far outside the surface a bounce may be found (measurement error)."""
    segment_gap_s: float = 0.03
    """A pause between samples longer than this splits the track (fits never span it)."""
    min_speed_along_mps: float = 1.0
    """A rally's first flight starts where the ball first travels this fast along x (not a toss)."""


def find_events(rally: np.ndarray, t: np.ndarray, pos: np.ndarray,
                settings: TrackSettings = TrackSettings()) -> tuple[pd.DataFrame, np.ndarray]:
    """Find the hits and receiver-half bounces of tracks sorted by (rally, time).

    ``rally`` holds integer rally codes, ``pos`` (n, 3) positions in the project frame.
    Gives one row per hit, in order (rally, sample index, direction of travel ±1, serve,
    t_hit, hit position, velocity just after it, the flight's first bounce on the
    receiver's half, ``own_bounce`` = it bounced on the hitter's half before (a serve),
    ``reach`` = the farthest the ball got toward the receiver, ``ended_at_net``, and
    ``cut_short``: the receiver turned the ball back but the track ends too soon to fit it), and a
    mask of the samples that belong to no flight (after the ball met the net, or a turning
    point too close to the end of the track).
    """
    n = len(t)
    x = pos[:, 0]
    gaps = np.diff(t) > settings.segment_gap_s
    segment = np.cumsum(np.r_[True, (rally[1:] != rally[:-1]) | gaps])
    steps = np.diff(t)[(np.diff(t) > 0) & ~gaps] if n > 1 else np.array([])
    step = float(np.median(steps)) if steps.size else 1.0
    half = max(1, int(round(settings.slope_window_s / step)))
    direction, slope = _direction(t, x, segment, rally, half, settings)

    # Runs of one direction within a rally: each run after the first starts at a turning point.
    start = np.r_[True, (rally[1:] != rally[:-1]) | (direction[1:] != direction[:-1])]
    run_first = np.flatnonzero(start)
    first_of_rally = np.r_[True, rally[run_first[1:]] != rally[run_first[1:] - 1]]
    turning = run_first.copy()
    # A rally's first flight starts where the ball first moves fast along x (after any toss):
    # the first sample whose step from the previous one is that fast, found by the local slope.
    speed_step = np.r_[0.0, np.abs(np.diff(x)) / np.maximum(np.diff(t), 1e-9)]
    speed_step[start | np.r_[True, segment[1:] != segment[:-1]]] = 0.0
    fast = (np.abs(slope) >= settings.min_speed_along_mps) & (speed_step >= settings.min_speed_along_mps)
    run_id = np.cumsum(start)
    first_fast = pd.Series(np.flatnonzero(fast)).groupby(run_id[fast]).min()
    serve_start = first_fast.reindex(np.arange(1, len(run_first) + 1)).to_numpy()
    resting = np.abs(slope[run_first]) < settings.min_speed_along_mps
    tossed = first_of_rally & resting & np.isfinite(serve_start) & (serve_start > run_first)
    turning[tossed] = serve_start[tossed].astype(int)
    later = np.flatnonzero(~first_of_rally)
    if later.size:  # the turning sample is the extreme x (toward the hitter) near the change of direction
        anchor = run_first[later]
        idx = np.clip(anchor[:, None] + np.arange(-half - 2, half + 3)[None, :], 0, n - 1)
        ok = rally[idx] == rally[anchor][:, None]
        score = np.where(ok, -direction[anchor][:, None] * x[idx], -np.inf)
        turning[later] = idx[np.arange(later.size), score.argmax(axis=1)]
    at_net = ~first_of_rally & (np.abs(x[turning]) < settings.net_zone_m)
    # A tossed serve is a turn like any other (from rest along x); an untossed one starts the track.
    t_hit, state, enough = _hit_states(t, pos, rally, turning, first_of_rally & ~tossed, step, settings)
    # A run after the net, one too short to fit, or one that hardly travels ends the rally's flights.
    extent = pd.Series(x).groupby(np.cumsum(start)).agg(np.ptp).to_numpy()
    stops = at_net | ~enough | (extent < settings.min_run_m)
    run_rally = rally[run_first]
    stopped = pd.Series(stops).groupby(run_rally).cummax().to_numpy()
    is_hit = ~stopped
    next_stops = np.r_[stops[1:] & (run_rally[1:] == run_rally[:-1]), False]
    ended_at_net = np.r_[at_net[1:] & (run_rally[1:] == run_rally[:-1]), False] & is_hit

    run_of_sample = np.cumsum(start) - 1
    before_serve = np.arange(n) < turning[run_of_sample]
    before_serve &= first_of_rally[run_of_sample]
    orphan = stopped[run_of_sample] | before_serve
    hits = np.flatnonzero(is_hit)
    table = pd.DataFrame({
        "rally": run_rally[hits], "sample": turning[hits], "direction": direction[run_first[hits]],
        "serve": first_of_rally[hits], "t_hit": t_hit[hits],
        "hit_x": state[hits, 0], "hit_y": state[hits, 1], "hit_z": state[hits, 2],
        "vx": state[hits, 3], "vy": state[hits, 4], "vz": state[hits, 5],
        "ended_at_net": ended_at_net[hits], "cut_short": next_stops[hits] & ~ended_at_net[hits],
    })
    flight = np.where(orphan, -1, np.cumsum(is_hit)[run_of_sample] - 1)
    table["bounce_x"], table["bounce_y"], table["t_bounce"] = np.nan, np.nan, np.nan
    table["own_bounce"] = False
    # Bounce fits stay within one stretch of travel of one uninterrupted segment.
    stretch = np.cumsum(np.r_[True, (segment[1:] != segment[:-1]) | start[1:]])
    bounces = _bounces(t, pos, rally, stretch, step, settings)
    if len(bounces):
        owner = flight[bounces["sample"].to_numpy()]
        bounces = bounces.assign(flight=owner)[owner >= 0]
        way = table["direction"].to_numpy()[bounces["flight"].to_numpy()]
        after_hit = bounces["t"].to_numpy() > table["t_hit"].to_numpy()[bounces["flight"].to_numpy()]
        own_half = (np.sign(bounces["x"].to_numpy()) == -way) & after_hit
        receiver = bounces[(np.sign(bounces["x"].to_numpy()) == way) & after_hit].drop_duplicates("flight")
        first_own = bounces[own_half].drop_duplicates("flight").set_index("flight")["t"]
        before = first_own.reindex(receiver["flight"].to_numpy()).to_numpy() < receiver["t"].to_numpy()
        table.loc[receiver["flight"].to_numpy()[before], "own_bounce"] = True
        rows = receiver["flight"].to_numpy()
        table.loc[rows, "bounce_x"] = receiver["x"].to_numpy()
        table.loc[rows, "bounce_y"] = receiver["y"].to_numpy()
        table.loc[rows, "t_bounce"] = receiver["t"].to_numpy()
    used = flight >= 0
    reach = pd.Series(x[used] * table["direction"].to_numpy()[flight[used]]).groupby(flight[used]).max()
    table["reach"] = reach.reindex(np.arange(len(table))).to_numpy()
    table["met_net"] = _met_net(pos, flight, segment, len(table))
    return table, orphan


# --- helpers -------------------------------------------------------------------------

def _direction(t, x, segment, rally, half: int, settings: TrackSettings) -> tuple[np.ndarray, np.ndarray]:
    """Give every sample's direction of travel along x (±1, noise runs merged away) and local speed along x."""
    slope = _slopes(t, x, segment, half)
    direction = np.sign(slope)
    direction[direction == 0] = np.nan
    # A stretch of one sign that hardly travels along x is noise: take its neighbours' direction.
    for _ in range(2):
        filled = pd.Series(direction).groupby(rally).ffill().groupby(rally).bfill().to_numpy()
        start = np.r_[True, (rally[1:] != rally[:-1]) | (filled[1:] != filled[:-1])]
        run = np.cumsum(start) - 1
        frame = pd.DataFrame({"run": run, "t": t, "x": x})
        span = frame.groupby("run").agg(x0=("x", "min"), x1=("x", "max"))
        short = (span["x1"] - span["x0"]) < settings.min_run_m
        alone = short.to_numpy()[run]
        rally_runs = pd.Series(run).groupby(rally).transform("nunique").to_numpy()
        direction = np.where(alone & (rally_runs > 1), np.nan, filled)
    filled = pd.Series(direction).groupby(rally).ffill().groupby(rally).bfill().fillna(1.0).to_numpy()
    return filled, np.nan_to_num(slope)


def _slopes(t, x, segment, half: int) -> np.ndarray:
    """Give the slope of a line fitted to each sample's neighbours (±half, same segment), by prefix sums."""
    n = len(t)
    index = np.arange(n)
    new = np.r_[True, segment[1:] != segment[:-1]]
    first = np.maximum.accumulate(np.where(new, index, 0))
    last = np.minimum.accumulate(np.where(np.r_[new[1:], True], index, n - 1)[::-1])[::-1]
    lo, hi = np.maximum(index - half, first), np.minimum(index + half, last)
    tau = t - t[first]  # times from the segment's start keep the sums well conditioned

    def window_sum(values: np.ndarray) -> np.ndarray:
        prefix = np.r_[0.0, np.cumsum(values)]
        return prefix[hi + 1] - prefix[lo]

    count, st, sx = (hi - lo + 1).astype(float), window_sum(tau), window_sum(x)
    stt, stx = window_sum(tau * tau), window_sum(tau * x)
    var = count * stt - st * st
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(var > 1e-12 * np.maximum(count * stt, 1e-300), (count * stx - st * sx) / var, np.nan)


def _window(anchor: np.ndarray, side: int, t, group, step: float, span_s: float) -> tuple[np.ndarray, np.ndarray]:
    """Give sample indices (m, k) from each anchor on (side=+1) or back (side=−1), and which are usable.

    Usable samples share the anchor's group (rally or segment) and lie within ``span_s``
    of the anchor's time; the anchor itself is the first.
    """
    n = len(t)
    k = int(span_s / step) + 3
    idx = np.clip(anchor[:, None] + side * np.arange(k)[None, :], 0, n - 1)
    ok = (group[idx] == group[anchor][:, None]) & (np.abs(t[idx] - t[anchor][:, None]) <= span_s + 1e-9)
    ok &= (idx - anchor[:, None]) * side >= 0
    ok[:, 1:] &= idx[:, 1:] != idx[:, :-1]  # clipping at the ends repeats a sample
    return idx, ok


def _fit(t, values, idx, ok, t0) -> np.ndarray:
    """Fit c0 + c1 τ + c2 τ² (τ = t − t0) to each row's usable samples; a line when fewer than 4."""
    scale = 0.05
    tau = np.where(ok, (t[idx] - t0[:, None]) / scale, 0.0)
    w = ok.astype(float)
    design = np.stack([np.ones_like(tau), tau, tau**2], axis=-1) * w[..., None]
    gram = np.einsum("mki,mkj->mij", design, design)
    count = w.sum(axis=1)
    ridge = np.where(count >= 4, 1e-9, 1e6)
    gram[:, 2, 2] += ridge
    gram[:, 1, 1] += np.where(count >= 2, 1e-9, 1e6)
    gram[:, 0, 0] += 1e-12
    rhs = np.einsum("mki,mk->mi", design, np.where(ok, values[idx], 0.0))
    coef = np.linalg.solve(gram, rhs[..., None])[..., 0]
    coef[count == 0] = np.nan
    return coef * np.array([1.0, 1.0 / scale, 1.0 / scale**2])


def _poly(coef: np.ndarray, tau: np.ndarray, derivative: bool = False) -> np.ndarray:
    if derivative:
        return coef[:, 1] + 2.0 * coef[:, 2] * tau
    return coef[:, 0] + coef[:, 1] * tau + coef[:, 2] * tau**2


def _meet(a: np.ndarray, b: np.ndarray, lo: np.ndarray, hi: np.ndarray, guess: np.ndarray) -> np.ndarray:
    """Give the τ in [lo, hi] where two quadratics (coefficients per row) are equal; ``guess`` if none."""
    c = a - b
    with np.errstate(invalid="ignore", divide="ignore"):
        disc = c[:, 1] ** 2 - 4.0 * c[:, 2] * c[:, 0]
        root = np.sqrt(np.maximum(disc, 0.0))
        quad = np.stack([(-c[:, 1] + root) / (2 * c[:, 2]), (-c[:, 1] - root) / (2 * c[:, 2])], axis=1)
        line = -c[:, 0] / c[:, 1]
    small = np.abs(c[:, 2]) < 1e-9 * (np.abs(c[:, 1]) + 1e-12)
    roots = np.where(small[:, None], line[:, None], np.where(disc[:, None] >= 0, quad, np.nan))
    inside = (roots >= lo[:, None] - 1e-9) & (roots <= hi[:, None] + 1e-9)
    distance = np.where(inside, np.abs(roots - guess[:, None]), np.inf)
    best = roots[np.arange(len(roots)), distance.argmin(axis=1)]
    return np.where(np.isfinite(distance.min(axis=1)), best, guess)


def _hit_states(t, pos, rally, anchor, is_serve, step, settings):
    """Give each hit's time and (position, velocity) just after it, from local fits.

    ``anchor`` is the turning sample (a serve's first sample). It is left out of both
    sides' fits, since it may lie on either side of the hit; a serve's is the first
    outgoing sample. The hit is where the incoming and outgoing fits of x meet, between
    the samples around the turning one (across a gap in the track when there is one).
    """
    n = len(t)
    m = len(anchor)
    first_out = np.where(is_serve, anchor, np.minimum(anchor + 1, n - 1))
    last_in = np.maximum(anchor - 1, 0)
    out_idx, out_ok = _window(first_out, +1, t, rally, step, settings.velocity_window_s)
    in_idx, in_ok = _window(last_in, -1, t, rally, step, settings.fit_window_s)
    in_ok &= ~is_serve[:, None]
    # Outgoing fits stop where the ball comes down to the table (a ball hit low may rise first).
    height = np.where(out_ok, pos[out_idx, 2], -np.inf)
    came_down = (height < settings.bounce_height_m) & (height < np.maximum.accumulate(height, axis=1) - 0.01)
    out_ok &= ~np.maximum.accumulate(came_down & out_ok, axis=1)
    t_ref = t[first_out]
    fits_out = [_fit(t, pos[:, k], out_idx, out_ok, t_ref) for k in range(3)]
    fit_in = _fit(t, pos[:, 0], in_idx, in_ok, t_ref)
    lo = np.where(is_serve, 0.0, t[last_in] - t_ref)
    tau = _meet(fit_in, fits_out[0], lo, np.zeros(m), np.where(is_serve, 0.0, 0.5 * lo))
    tau = np.where(is_serve, 0.0, tau)
    state = np.column_stack([_poly(f, tau) for f in fits_out] + [_poly(f, tau, True) for f in fits_out])
    enough = out_ok.sum(axis=1) >= 3
    return t_ref + tau, state, enough


def _met_net(pos: np.ndarray, flight: np.ndarray, segment: np.ndarray, n_flights: int) -> np.ndarray:
    """Tell which flights reach the net's plane (x = 0) within the net: above the surface, below its top."""
    x, y, z = pos[:, 0], pos[:, 1], pos[:, 2]
    pair = (flight[1:] == flight[:-1]) & (flight[1:] >= 0) & (segment[1:] == segment[:-1])
    crosses = pair & (np.sign(x[1:]) != np.sign(x[:-1]))
    with np.errstate(invalid="ignore", divide="ignore"):
        w = np.clip(x[:-1] / (x[:-1] - x[1:]), 0.0, 1.0)
    z_at, y_at = z[:-1] + w * (z[1:] - z[:-1]), y[:-1] + w * (y[1:] - y[:-1])
    touches = (flight >= 0) & (np.abs(x) < 2.5 * BALL_RADIUS)  # turned back at the net without crossing
    low = NET_HEIGHT + BALL_RADIUS
    inside = HALF_WIDTH + NET_OVERHANG
    hit_crossing = crosses & (z_at < low) & (z_at > -BALL_RADIUS) & (np.abs(y_at) <= inside)
    hit_touch = touches & (z < low) & (z > -BALL_RADIUS) & (np.abs(y) <= inside)
    met = np.zeros(n_flights, dtype=bool)
    met[np.unique(flight[1:][hit_crossing])] = True
    met[np.unique(flight[hit_touch])] = True
    return met


def _bounces(t, pos, rally, segment, step, settings) -> pd.DataFrame:
    """Give the table bounces of every track: sample index, time and (x, y) of the contact."""
    z = pos[:, 2]
    n = len(z)
    if n < 3:
        return pd.DataFrame(columns=["sample", "t", "x", "y"])
    # Minima of the height smoothed over ±1 sample (noise makes raw minima wander), near the surface.
    same = np.zeros(n, dtype=bool)
    same[1:-1] = (segment[1:-1] == segment[:-2]) & (segment[1:-1] == segment[2:])
    smooth = z.copy()
    smooth[same] = (z[:-2][same[1:-1]] + z[1:-1][same[1:-1]] + z[2:][same[1:-1]]) / 3.0
    inner = np.zeros(n, dtype=bool)
    inner[1:-1] = same[1:-1] & (smooth[1:-1] <= smooth[:-2]) & (smooth[1:-1] <= smooth[2:])
    inner &= smooth < settings.bounce_height_m
    inner &= (np.abs(pos[:, 0]) <= HALF_LENGTH + settings.table_margin_m)
    inner &= (np.abs(pos[:, 1]) <= HALF_WIDTH + settings.table_margin_m)
    anchor = np.flatnonzero(inner)
    if not anchor.size:
        return pd.DataFrame(columns=["sample", "t", "x", "y"])
    pre_idx, pre_ok = _window(anchor - 1, -1, t, segment, step, settings.fit_window_s)
    post_idx, post_ok = _window(anchor + 1, +1, t, segment, step, settings.fit_window_s)
    t0 = t[anchor]
    fits = {k: (_fit(t, pos[:, i], pre_idx, pre_ok, t0), _fit(t, pos[:, i], post_idx, post_ok, t0))
            for i, k in enumerate("xyz")}
    lo = t[np.maximum(anchor - 2, 0)] - t0
    hi = t[np.minimum(anchor + 2, n - 1)] - t0
    tau = _meet(fits["z"][0], fits["z"][1], lo, hi, np.zeros(len(anchor)))
    falling = _poly(fits["z"][0], tau, True) < 0
    rising = _poly(fits["z"][1], tau, True) > 0
    enough = (pre_ok.sum(axis=1) >= 2) & (post_ok.sum(axis=1) >= 2)
    x = 0.5 * (_poly(fits["x"][0], tau) + _poly(fits["x"][1], tau))
    y = 0.5 * (_poly(fits["y"][0], tau) + _poly(fits["y"][1], tau))
    keep = falling & rising & enough & (np.abs(x) <= HALF_LENGTH + settings.table_margin_m)
    keep &= np.abs(y) <= HALF_WIDTH + settings.table_margin_m
    found = pd.DataFrame({"sample": anchor, "t": t0 + tau, "x": x, "y": y, "z": smooth[anchor],
                          "rally": rally[anchor]})[keep]
    # Two minima within one fit window are one bounce: keep the lower.
    found = found.sort_values("sample")
    cluster = np.cumsum(np.r_[True, (np.diff(found["t"].to_numpy()) > settings.fit_window_s)
                              | (np.diff(found["rally"].to_numpy()) != 0)])
    return found.assign(c=cluster).sort_values(["c", "z"]).drop_duplicates("c").sort_values("sample")[
        ["sample", "t", "x", "y"]].reset_index(drop=True)

"""Choice sets of relative-entropy IRL with sampled alternatives: what a player chose, against what it could have.

At each fitted stroke the player chose a shot among the alternatives of the proposal
(:class:`~.shots.ShotProposal`) by its expected window value. What was recorded is not the
aimed shot but where the ball went: the aim plus an execution error. So the observed shot
enters as a distribution of aims (``n_aims`` draws from the error kernel around where it
came down, with the speed's and, without trusted launches, the elevation's errors; uniform
in the source's placement cell where only that is recorded), and the
likelihood of a stroke is

    P(recorded | state) = Σ_aims e^{θ·F} κ / Σ_options w e^{θ·F},

with the options the alternatives and the aims together, each weighted by the uniform
proposal's density over the mixture that drew it (importance weights; the aims keep the
partition's estimate bounded). A failed ball whose landing is unknown enters as the
chance of failing at its recorded launch: its aims are drawn uniformly on the receiver's
half with the latent speeds (and elevations) of its launch and weighted by their chance of
failing (without a recorded launch, the alternatives weighted by theirs). With ``n_aims`` 0 the
observed shot is one candidate scored at where it came down, the classic conditional
model (a failed ball of unknown landing then is the alternatives' expectation weighted by their chances of
failing). Every candidate's features are expected windows (:mod:`.continuation`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.special import log_ndtr, ndtr

from ..features import FEATURES, shot_features
from ..table import HALF_LENGTH, HALF_WIDTH
from .continuation import Continuation
from .outcomes import OutcomeModel
from .shots import AimedShots, ShotProposal, StrokeShots

SPEED_ERROR = 0.05
"""Relative std of a shot's executed speed, the width of the latent speeds around the recorded one."""
ELEVATION_ERROR = 0.05
"""Std [rad] of the latent elevations around the recorded one (proposals without trusted launches)."""
INSET = 0.02
"""Distance [m] inside the lines at which a failed ball is scored when the observed shot is one candidate."""


@dataclass(frozen=True)
class ChoiceSets:
    """Per fitted stroke: the chosen set (n, M, d) and the options (n, C, d), raw window features, log weights."""

    chosen: np.ndarray
    chosen_log_weight: np.ndarray
    """(n, M), −inf where absent."""
    options: np.ndarray
    options_log_weight: np.ndarray
    """(n, C), −inf where absent."""
    rows: np.ndarray
    """The stroke of each set (rows of the stroke table)."""
    info: dict


def build_choice_sets(shots: StrokeShots, rows: np.ndarray, names, proposal: ShotProposal,
                      outcomes: OutcomeModel, continuation: Continuation | None, n_alternatives: int,
                      n_aims: int, rng: np.random.Generator) -> ChoiceSets:
    """Give the choice sets of the strokes on ``rows`` (see the module docstring)."""
    names = tuple(names)
    rows = np.asarray(rows)
    observed = shots.observed(rows)
    known = observed.valid[:, 0]
    censored = ~known & shots.failed[rows]
    usable = known | censored
    rows, observed, known, censored = rows[usable], _take(observed, usable), known[usable], censored[usable]
    n, k, m = len(rows), int(n_alternatives), int(n_aims)
    launches = proposal.has_launch_
    speed = observed.speed[:, 0]
    top = low = None
    elevation_bounds = None
    if launches:
        low = proposal.speed_range_[0]
        top = np.maximum(proposal.top_speed(shots, rows), np.where(np.isfinite(speed), speed * (1 + 2 * SPEED_ERROR),
                                                                   0.0))
        if proposal.elevation == "uniform":
            v = observed.velocity[:, 0]
            seen = np.arctan2(v[:, 2], np.hypot(v[:, 0], v[:, 1]))
            base = np.asarray(proposal.elevation_range_)
            elevation_bounds = np.stack([np.fmin(base[0], seen - 2 * ELEVATION_ERROR),
                                         np.fmax(base[1], seen + 2 * ELEVATION_ERROR)], axis=-1)
    alternatives = proposal.sample(shots, rows, k, rng, top=top, elevation_range=elevation_bounds)
    log_density = -np.log(2 * HALF_LENGTH * HALF_WIDTH) * np.ones(n)  # the proposal's, uniform
    if launches:
        log_density -= np.log(top - low)
        if elevation_bounds is not None:
            log_density -= np.log(elevation_bounds[:, 1] - elevation_bounds[:, 0])
    if m == 0:
        alt_outcomes = outcomes.predict(shots, rows, alternatives)
        alt_features = expected_windows(shots, rows, alternatives, names, outcomes, continuation, alt_outcomes)
        alt_valid = alternatives.valid & np.isfinite(alt_features).all(axis=-1)
        return _single(shots, rows, names, proposal, outcomes, continuation, observed, censored, alt_outcomes[1],
                       alt_features, alt_valid)

    # Latent aims around where the observed ball came down (only strokes whose landing is known).
    sigma = outcomes.sigma(shots, rows, speed[:, None])[:, 0]
    centre_x, centre_y = np.nan_to_num(observed.aim_x[:, 0]), np.nan_to_num(observed.aim_y[:, 0])
    aim_x, log_x = _truncated_normal(rng, centre_x, sigma, 0.0, HALF_LENGTH, m)
    aim_y, log_y = _truncated_normal(rng, centre_y, sigma, -HALF_WIDTH, HALF_WIDTH, m)
    kernel = log_x + log_y
    alt_kernel = (_normal_log_density(alternatives.aim_x, centre_x, sigma, 0.0, HALF_LENGTH)
                  + _normal_log_density(alternatives.aim_y, centre_y, sigma, -HALF_WIDTH, HALF_WIDTH))
    mass = _log_mass(centre_x, sigma, 0.0, HALF_LENGTH) + _log_mass(centre_y, sigma, -HALF_WIDTH, HALF_WIDTH)
    launched = censored & np.isfinite(speed) if launches else np.zeros(n, dtype=bool)
    if launched.any():  # the landing is unknown, the launch is not: aims anywhere on the half, at that launch
        aim_x[launched] = rng.uniform(0.0, HALF_LENGTH, (int(launched.sum()), m))
        aim_y[launched] = rng.uniform(-HALF_WIDTH, HALF_WIDTH, (int(launched.sum()), m))
    box = shots.landing_box[rows]
    boxed = np.isfinite(box).all(axis=1)
    if boxed.any():  # only the source's placement cell is recorded: the aim lies anywhere in it
        low, high = box[boxed][:, [0, 2]], box[boxed][:, [1, 3]]
        aim_x[boxed] = rng.uniform(low[:, :1], high[:, :1], (int(boxed.sum()), m))
        aim_y[boxed] = rng.uniform(low[:, 1:], high[:, 1:], (int(boxed.sum()), m))
        log_area = -np.log(np.prod(high - low, axis=1))[:, None]
        kernel[boxed] = log_area
        inside = ((alternatives.aim_x[boxed] >= low[:, :1]) & (alternatives.aim_x[boxed] <= high[:, :1])
                  & (alternatives.aim_y[boxed] >= low[:, 1:]) & (alternatives.aim_y[boxed] <= high[:, 1:]))
        alt_kernel[boxed] = np.where(inside, log_area, -np.inf)
        mass[boxed] = 0.0
    if launches:
        spread = np.maximum(SPEED_ERROR * speed, 1e-3)
        aim_speed, log_s = _truncated_normal(rng, speed, spread, low, top, m)
        kernel = kernel + log_s
        alt_kernel = alt_kernel + _normal_log_density(alternatives.speed, speed, spread, low, top)
        elevation = None
        if elevation_bounds is not None:
            v = observed.velocity[:, 0]
            seen = np.arctan2(v[:, 2], np.hypot(v[:, 0], v[:, 1]))
            elevation, log_e = _truncated_normal(rng, seen, np.full(n, ELEVATION_ERROR), elevation_bounds[:, 0],
                                                 elevation_bounds[:, 1], m)
            kernel = kernel + log_e
            v_alt = alternatives.velocity
            alt_elevation = np.arctan2(v_alt[..., 2], np.hypot(v_alt[..., 0], v_alt[..., 1]))
            alt_kernel = alt_kernel + _normal_log_density(alt_elevation, seen, np.full(n, ELEVATION_ERROR),
                                                          elevation_bounds[:, 0], elevation_bounds[:, 1])
        aims = proposal.launch(shots, rows, aim_x, aim_y, aim_speed, elevation)
    else:
        aims = AimedShots(aim_x, aim_y, np.full((n, m), np.nan), np.full((n, m, 3), np.nan), np.ones((n, m), bool))
    # The alternatives and the aims scored together: one pass of each model over all the candidates.
    both = _joined(alternatives, aims)
    alt_lost, aim_lost = np.split((predicted := outcomes.predict(shots, rows, both))[1], [k], axis=1)
    features = expected_windows(shots, rows, both, names, outcomes, continuation, predicted)
    alt_features, aim_features = features[:, :k], features[:, k:]
    alt_valid = alternatives.valid & np.isfinite(alt_features).all(axis=-1)
    aim_scored = aims.valid & np.isfinite(aim_features).all(axis=-1)
    aim_valid = aim_scored & known[:, None]

    # Importance weights of the options over the mixture of the proposal (k draws) and the kernel (m draws).
    log_pi = log_density[:, None]
    alt_mix = np.logaddexp(np.log(k) + log_pi, np.log(m) + alt_kernel) - np.log(k + m)
    aim_mix = np.logaddexp(np.log(k) + log_pi, np.log(m) + kernel) - np.log(k + m)
    alt_weight = np.where(alt_valid, np.where(known[:, None], log_pi - alt_mix, 0.0), -np.inf)
    aim_weight = np.where(aim_valid, log_pi - aim_mix, -np.inf)
    options = np.concatenate([aim_features, alt_features], axis=1)
    options_weight = np.concatenate([aim_weight, alt_weight], axis=1)

    # Chosen: the aims (their mean, times the kernel's mass on the table and the proposal's density), or, for a
    # failed ball with no known landing, its aims at its launch weighted by their chance of failing (where the
    # launch is not recorded, the alternatives weighted by theirs). Scored at any launch, a failed smash counted as
    # a failed shot of any speed, and the few alternatives near its launch left the expectation to one or two draws.
    chosen_weight = np.where(aim_valid, (mass + log_density - np.log(m))[:, None], -np.inf)
    lost = alt_lost
    width = max(m, k)
    chosen = np.zeros((n, width, len(names)))
    chosen_w = np.full((n, width), -np.inf)
    chosen[known, :m], chosen_w[known, :m] = aim_features[known], chosen_weight[known]
    at_launch = launched & aim_scored.any(axis=1)
    elsewhere = censored & ~at_launch
    chosen[at_launch, :m] = aim_features[at_launch]
    chosen_w[at_launch, :m] = np.where(aim_scored[at_launch], np.log(np.clip(aim_lost[at_launch], 1e-12, 1.0)),
                                       -np.inf)
    chosen[elsewhere, :k] = alt_features[elsewhere]
    chosen_w[elsewhere, :k] = np.where(alt_valid[elsewhere], np.log(np.clip(lost[elsewhere], 1e-12, 1.0)), -np.inf)
    keep = np.isfinite(chosen_w).any(axis=1) & np.isfinite(options_weight).any(axis=1)
    info = {"sets": int(keep.sum()), "latent_aims": m, "alternatives": k,
            "failed_with_unknown_landing": int(censored[keep].sum()),
            "left_out_no_landing": int((~usable).sum()), "left_out_unusable": int((~keep).sum())}
    return ChoiceSets(chosen[keep], chosen_w[keep], options[keep], options_weight[keep], rows[keep], info)


def expected_windows(shots: StrokeShots, rows: np.ndarray, candidates: AimedShots, names, outcomes: OutcomeModel,
                     continuation: Continuation | None, predicted: tuple | None = None) -> np.ndarray:
    """Give (n, k, d) expected window features of candidate shots (raw units, see :mod:`.continuation`).

    ``predicted``: the candidates' (won, lost) when already predicted by ``outcomes``.
    """
    n, k = candidates.aim_x.shape
    won, lost = outcomes.predict(shots, rows, candidates) if predicted is None else predicted
    sign = shots.sign[rows][:, None]
    v = candidates.velocity
    columns = {**shots.receiver_columns(rows), "vx": sign * v[..., 0], "vy": sign * v[..., 1], "vz": v[..., 2],
               "bounce_x": sign * candidates.aim_x, "bounce_y": sign * candidates.aim_y}
    values = shot_features(columns, np.zeros((n, k), dtype=np.int64), shots.forehand[rows][:, None],
                           only=[nm for nm in names if nm not in ("won", "lost")])
    landed = np.stack([np.zeros((n, k)) if nm in ("won", "lost") else np.broadcast_to(values[nm], (n, k))
                       for nm in names], axis=-1)
    action = np.array([0.0 if nm in ("won", "lost") else float(not FEATURES[nm].needs_landing) for nm in names])
    failed = landed * action + _unit(names, "lost")
    winner = landed + _unit(names, "won")
    returned = 1.0 - won - lost
    after = landed
    if continuation is not None:
        a, b = continuation.predict(shots, rows, candidates)
        after = a[..., None] * landed + b
    return lost[..., None] * failed + won[..., None] * winner + returned[..., None] * after


def _single(shots, rows, names, proposal, outcomes, continuation, observed, censored, alt_lost, alt_features,
            alt_valid) -> ChoiceSets:
    """The classic conditional sets: the observed shot, scored where it came down, against its alternatives."""
    aim_x = np.clip(np.nan_to_num(observed.aim_x, nan=HALF_LENGTH / 2), INSET, HALF_LENGTH - INSET)
    aim_y = np.clip(np.nan_to_num(observed.aim_y), -HALF_WIDTH + INSET, HALF_WIDTH - INSET)
    if proposal.has_launch_:
        v = observed.velocity[:, 0]
        seen = np.arctan2(v[:, 2], np.hypot(v[:, 0], v[:, 1]))[:, None]
        shot = proposal.launch(shots, rows, aim_x, aim_y, observed.speed, seen)
    else:
        shot = AimedShots(aim_x, aim_y, observed.speed, observed.velocity, np.ones_like(aim_x, dtype=bool))
    own = expected_windows(shots, rows, shot, names, outcomes, continuation)
    if censored.any():  # a failed ball of unknown landing: the alternatives' expectation, weighted by failing
        weight = np.where(alt_valid[censored], alt_lost[censored], 0.0)
        total = np.maximum(weight.sum(axis=1, keepdims=True), 1e-12)
        own[censored, 0] = np.einsum("nk,nkd->nd", weight / total, np.nan_to_num(alt_features[censored]))
    options = np.concatenate([own, alt_features], axis=1)
    weight = np.concatenate([np.zeros((len(rows), 1)), np.where(alt_valid, 0.0, -np.inf)], axis=1)
    keep = np.isfinite(own).all(axis=(1, 2))
    info = {"sets": int(keep.sum()), "latent_aims": 0, "alternatives": alt_features.shape[1],
            "failed_with_unknown_landing": int(censored[keep].sum()), "left_out_no_landing": 0,
            "left_out_unusable": int((~keep).sum())}
    return ChoiceSets(own[keep], np.zeros((int(keep.sum()), 1)), options[keep], weight[keep], rows[keep], info)


def _unit(names, name: str) -> np.ndarray:
    return np.array([1.0 if nm == name else 0.0 for nm in names])


def _joined(first: AimedShots, second: AimedShots) -> AimedShots:
    """Give the candidates of ``first`` and then of ``second`` at each stroke, as one (n, k₁ + k₂) set.

    Both come from one proposal's launches, so both have net clearances or neither has.
    """
    clearance = (None if first.net_clearance is None or second.net_clearance is None
                 else np.concatenate([first.net_clearance, second.net_clearance], axis=1))
    return AimedShots(*(np.concatenate([a, b], axis=1) for a, b in zip(
        (first.aim_x, first.aim_y, first.speed, first.velocity, first.valid),
        (second.aim_x, second.aim_y, second.speed, second.velocity, second.valid), strict=True)), clearance)


def _take(shots: AimedShots, keep: np.ndarray) -> AimedShots:
    return AimedShots(shots.aim_x[keep], shots.aim_y[keep], shots.speed[keep], shots.velocity[keep], shots.valid[keep])


def _truncated_normal(rng: np.random.Generator, mean: np.ndarray, std: np.ndarray, low, high, m: int):
    """Draw (n, m) values of N(mean, std²) truncated to [low, high] by inversion; give them and their log density."""
    mean, std = np.asarray(mean, dtype=float), np.maximum(np.asarray(std, dtype=float), 1e-9)
    low = np.broadcast_to(np.asarray(low, dtype=float), mean.shape)
    high = np.broadcast_to(np.asarray(high, dtype=float), mean.shape)
    a, b = ndtr((low - mean) / std), ndtr((high - mean) / std)
    u = a[:, None] + rng.random((len(mean), m)) * np.maximum(b - a, 1e-300)[:, None]
    from scipy.special import ndtri

    z = ndtri(np.clip(u, 1e-300, 1 - 1e-16))
    x = np.clip(mean[:, None] + std[:, None] * z, low[:, None], high[:, None])
    return x, _normal_log_density(x, mean, std, low, high)


def _normal_log_density(x: np.ndarray, mean: np.ndarray, std: np.ndarray, low, high) -> np.ndarray:
    """Give the log density at x (n, k) of N(mean, std²) truncated to [low, high] (−inf outside)."""
    mean, std = np.asarray(mean, dtype=float)[:, None], np.maximum(np.asarray(std, dtype=float), 1e-9)[:, None]
    low = np.broadcast_to(np.asarray(low, dtype=float), mean.shape[:1])[:, None]
    high = np.broadcast_to(np.asarray(high, dtype=float), mean.shape[:1])[:, None]
    z = (x - mean) / std
    mass = _log_mass(mean[:, 0], std[:, 0], low[:, 0], high[:, 0])[:, None]
    out = -0.5 * z * z - np.log(std) - 0.5 * np.log(2 * np.pi) - mass
    return np.where((x >= low) & (x <= high), out, -np.inf)


def _log_mass(mean: np.ndarray, std: np.ndarray, low, high) -> np.ndarray:
    """Give log P(low ≤ X ≤ high) for X ~ N(mean, std²)."""
    std = np.maximum(std, 1e-9)
    upper, lower = log_ndtr((high - mean) / std), log_ndtr((low - mean) / std)
    with np.errstate(divide="ignore"):  # an empty interval has mass 0: log 0 = −inf is the answer
        return upper + np.log1p(-np.exp(np.minimum(lower - upper, -1e-300)))

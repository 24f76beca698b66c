"""The programs and problems of the max-margin estimators: cvxpy with solver fallback, game values, pairs.

Each problem holds standardised features and the rally of each row, so that the bootstrap
resamples whole rallies (:mod:`.bootstrap`).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import cvxpy as cp
import numpy as np
import pandas as pd

from ..errors import FitError, FitWarning
from .bootstrap import resample_groups
from .data import StrokeData

OUTCOME_FEATURES = ("won", "lost")
"""Features the soft margins leave unbounded: winning and not failing are every player's aim (``docs/rewards.md``)."""
WORKING_SET_ROWS = 20000
"""Rows up to which the soft-margin program is solved whole; beyond, on a working set (:func:`soft_margin`) started
from the optimum of an evenly spaced part of about this many rows."""
WORKING_SET_BAND = 0.005
"""Rows whose hinge argument 1 − w·d lies within this of its kink at the current weights stay in the working set."""
WORKING_SET_ROUNDS = 30
"""Most working-set rounds before the whole program is solved."""


def soft_margin(differences: np.ndarray, names, solvers, what: str) -> tuple[np.ndarray, str, str, float]:
    """Minimise the mean hinge max(0, 1 − w·d) over rows d with the style weights' L1 norm at most 1.

    The outcome weights (:data:`OUTCOME_FEATURES`) are free, as the tolerance of RE leaves
    them: bounded like the others, they shrink and the style weights take over their part.
    Gives (w, solver, status, objective).

    Beyond :data:`WORKING_SET_ROWS` rows the same optimum is found on a working set, since a
    conic solver's cost grows faster than its rows: the rows near their kink at the current
    weights (and those that crossed it in the last step) keep their hinge, the rows far on the
    violated side enter as one linear term (their summed 1 − w·d), those far on the satisfied
    side drop out. That objective is a lower bound of the whole one, equal to it where every
    row is on its assumed side. Each step is also kept within a trust region around the
    current weights, since the dropped rows no longer hold the weights back: a box whose
    half-width halves when the whole objective shows under a quarter of the fall the model
    promised and doubles when it binds and shows over three quarters; a step is taken when
    the whole objective falls. A solution inside the trust region at which no row crossed is the
    whole program's optimum (a lower bound met at a local minimum of a convex function);
    after :data:`WORKING_SET_ROUNDS` rounds without one the whole program is solved.
    """
    names = list(names)
    style = np.flatnonzero(~np.isin(np.asarray(names, dtype=object), OUTCOME_FEATURES))
    free = np.flatnonzero(np.isin(np.asarray(names, dtype=object), OUTCOME_FEATURES))
    n = len(differences)
    if n <= WORKING_SET_ROWS:
        return _soft_program(differences, np.zeros(differences.shape[1]), 0.0, n, style, solvers, what)
    step = -(-n // WORKING_SET_ROWS)
    weights = _soft_program(differences[::step], np.zeros(differences.shape[1]), 0.0, len(differences[::step]),
                            style, solvers, what)[0]
    # The free weights are boxed in the parts (a linear term alone would leave them unbounded); an optimum inside
    # the box is the whole program's too (convexity), one on its edge widens it.
    box = 10.0 * (1.0 + np.abs(weights[free]).max(initial=0.0))
    argument = 1.0 - differences @ weights
    value = float(np.maximum(argument, 0.0).sum()) / n
    radius = 2.0 * WORKING_SET_BAND
    crossed_before = np.zeros(n, dtype=bool)
    for _ in range(WORKING_SET_ROUNDS):
        kept = (np.abs(argument) < WORKING_SET_BAND) | crossed_before
        violated = ~kept & (argument > 0)
        candidate, solver, status, objective = _soft_program(
            differences[kept], differences[violated].sum(axis=0), float(violated.sum()), n, style, solvers, what,
            (free, box), (weights, radius))
        moved = 1.0 - differences @ candidate
        crossed = ~kept & ((violated & (moved < 0)) | (~violated & (moved > 0)))
        binding = np.abs(candidate - weights).max(initial=0.0) >= radius * (1.0 - 1e-3)  # solvers stop just inside
        inside = np.abs(candidate[free]).max(initial=0.0) < box * (1.0 - 1e-3)
        if inside and not binding and not crossed.any():
            return candidate, solver, status, objective
        candidate_value = float(np.maximum(moved, 0.0).sum()) / n
        # The model equals the whole objective at the current weights, so value − objective is the fall it promises.
        shown = (value - candidate_value) / max(value - objective, 1e-12 * max(value, 1.0))
        if candidate_value <= value:
            weights, value, argument, crossed_before = candidate, candidate_value, moved, crossed
        else:
            crossed_before = crossed_before | crossed
        if shown < 0.25:
            radius /= 2.0
        elif shown > 0.75 and binding:
            radius *= 2.0
        box = box if inside else 10.0 * box
    return _soft_program(differences, np.zeros(differences.shape[1]), 0.0, n, style, solvers, what)


def _soft_program(rows: np.ndarray, linear: np.ndarray, constant: float, n: int, style: np.ndarray, solvers,
                  what: str, box=None, trust=None) -> tuple[np.ndarray, str, str, float]:
    """Minimise (Σ_rows max(0, 1 − w·d) + constant − linear·w) / n, ‖w_style‖₁ ≤ 1; give (w, solver, status, value).

    ``box`` (columns, bound) bounds those weights' magnitudes too; ``trust`` (centre, half-width) keeps every weight
    within that of the centre.
    """
    w = cp.Variable(rows.shape[1])
    constraints = [cp.norm1(w[style]) <= 1] if len(style) else []
    if box is not None and len(box[0]):
        constraints.append(cp.abs(w[box[0]]) <= box[1])
    if trust is not None:
        constraints.append(cp.abs(w - trust[0]) <= trust[1])
    objective = cp.sum(cp.pos(1 - rows @ w)) if len(rows) else 0
    program = cp.Problem(cp.Minimize((objective + constant - linear @ w) / n), constraints)
    solver, status = solve_program(program, solvers, what)
    return np.asarray(w.value, dtype=float), solver, status, float(program.value)


def solve_program(program: cp.Problem, solvers, what: str) -> tuple[str, str]:
    """Solve a cvxpy ``program`` with the first of ``solvers`` that reports an optimum; give (solver, status).

    An 'optimal_inaccurate' answer is kept (with a warning) only when no solver does
    better; when every solver fails, one :class:`FitError` names them and why.
    """
    failures: list[str] = []
    inaccurate: tuple[str, dict] | None = None
    for solver in tuple(solvers):
        try:
            program.solve(solver=solver)
        except (cp.error.SolverError, ValueError) as exc:
            failures.append(f"{solver} failed ({str(exc).strip().splitlines()[0].rstrip('.')})")
            continue
        if program.status == cp.OPTIMAL:
            return solver, program.status
        if program.status == cp.OPTIMAL_INACCURATE and inaccurate is None:
            inaccurate = (solver, {v.id: v.value for v in program.variables()})
        failures.append(f"{solver} returned '{program.status}'")
    if inaccurate is not None:
        solver, values = inaccurate
        for v in program.variables():
            v.value = values[v.id]
        warnings.warn(f"{what}: {solver} reached only an inaccurate optimum.", FitWarning, stacklevel=3)
        return solver, cp.OPTIMAL_INACCURATE
    raise FitError(f"{what}: no solver found an optimum ({'; '.join(failures) or 'no solver given'}); "
                   f"expected one of the solvers {', '.join(map(str, solvers))} to succeed.")


def rally_returns(data: StrokeData, discount: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Give each (rally, player) pair's game value F(τ) (raw units), its rally code and its player.

    Only the experts' and baseline players' strokes count; a pair with a stroke whose
    features are missing is left out (its sum would be wrong).
    """
    strokes = data.strokes
    rows = np.flatnonzero(np.isin(strokes["hitter"].to_numpy(dtype=object), data.experts + data.baseline))
    hitter = strokes["hitter"].to_numpy(dtype=object)[rows]
    pair = pd.factorize(pd.Series(data.rally[rows]).astype(str) + "\x1f" + pd.Series(hitter).astype(str))[0]
    order = np.lexsort((strokes["stroke_index"].to_numpy()[rows], pair))
    pair_sorted = pair[order]
    starts = np.flatnonzero(np.r_[True, pair_sorted[1:] != pair_sorted[:-1]])
    own_index = np.arange(len(order)) - np.repeat(starts, np.diff(np.r_[starts, len(order)]))
    values = data.values[rows][order]
    complete = np.logical_and.reduceat(np.isfinite(values).all(axis=1), starts)
    weighted = np.nan_to_num(values) * (discount ** own_index)[:, None]
    sums = np.add.reduceat(weighted, starts, axis=0)
    first = rows[order][starts]
    return sums[complete], data.rally[first][complete], strokes["hitter"].to_numpy(dtype=object)[first][complete]


# --- problems ----------------------------------------------------------------------------

@dataclass(frozen=True)
class GameProblem:
    """Game values F(τ) of the experts' and the baseline players' rallies (the players setting of MMG)."""

    expert: np.ndarray
    baseline: np.ndarray
    baseline_players: np.ndarray
    expert_groups: np.ndarray
    baseline_groups: np.ndarray

    def resample(self, rng) -> GameProblem:
        e, b = resample_groups([self.expert_groups, self.baseline_groups], rng)
        return GameProblem(self.expert[e], self.baseline[b], self.baseline_players[b], self.expert_groups[e],
                            self.baseline_groups[b])


@dataclass(frozen=True)
class StateProblem:
    """Expert and baseline windows with their states (the players setting of MMS)."""

    expert: np.ndarray
    expert_states: np.ndarray
    baseline: np.ndarray
    baseline_states: np.ndarray
    expert_groups: np.ndarray
    baseline_groups: np.ndarray

    def resample(self, rng) -> StateProblem:
        e, b = resample_groups([self.expert_groups, self.baseline_groups], rng)
        return StateProblem(self.expert[e], self.expert_states[e], self.baseline[b], self.baseline_states[b],
                             self.expert_groups[e], self.baseline_groups[b])


@dataclass(frozen=True)
class PairProblem:
    """Rows of differences (chosen − alternative) with the rally of each, and the features' names."""

    differences: np.ndarray
    groups: np.ndarray
    names: tuple[str, ...]

    def resample(self, rng) -> PairProblem:
        (rows,) = resample_groups([self.groups], rng)
        return PairProblem(self.differences[rows], self.groups[rows], self.names)


def stroke_pairs(chosen_mean: np.ndarray, alternatives: np.ndarray, valid: np.ndarray, groups: np.ndarray,
                 names) -> PairProblem:
    """Give the (stroke, alternative) differences of choice sets: the chosen expectation minus each alternative."""
    rows, cols = np.nonzero(valid)
    return PairProblem(chosen_mean[rows] - alternatives[rows, cols], np.asarray(groups)[rows], tuple(names))


def rally_pairs(chosen_mean: np.ndarray, alternatives: np.ndarray, valid: np.ndarray, groups: np.ndarray,
                own_index: np.ndarray, discount: float, names) -> PairProblem:
    """Give per rally and alternative player j the game-value difference Σ discountⁱ (chosen − alternative j).

    Alternative player j plays the j-th alternative at every one of the experts' strokes of
    the rally (where it is unusable, the set's own mean stands in).
    """
    codes, first = np.unique(np.asarray(groups), return_index=True)
    position = np.searchsorted(codes, groups)
    weight = (float(discount) ** np.asarray(own_index))[:, None]
    filled = np.where(valid[..., None], alternatives, chosen_mean[:, None, :])
    expert = np.zeros((len(codes), chosen_mean.shape[1]))
    np.add.at(expert, position, weight * chosen_mean)
    others = np.zeros((len(codes), alternatives.shape[1], chosen_mean.shape[1]))
    np.add.at(others, position, weight[..., None] * filled)
    differences = (expert[:, None, :] - others).reshape(-1, chosen_mean.shape[1])
    return PairProblem(differences, np.repeat(codes, alternatives.shape[1]), tuple(names))


def iterations(program: cp.Problem):
    stats = program.solver_stats
    return None if stats is None else stats.num_iters

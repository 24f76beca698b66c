"""Model-free max-margin IRL (Abbeel & Ng 2004; Muelling et al. 2014): on game values and on state values.

:class:`MaxMarginGameIRL` (MMG) compares whole rallies: a player's game value is
V(τ, w) = w·F(τ), F(τ) the sum (discounted by ``discount`` per own shot) of the player's
features over the rally, averaged over rallies into μ; it maximises the margin t with
w·(μ_E − μ_j) ≥ t for every baseline player j (or, with one baseline player, for
``n_groups`` bootstrap groups of that player's rallies) and ‖w‖₂ ≤ 1. The weights
reported are t·w: their direction is the maximiser's, their norm the margin (0 when no
reward lets the experts beat every baseline group, so that experts no better than the
baseline get weights near zero).

:class:`MaxMarginStateIRL` (MMS) compares each expert stroke with the k most similar
baseline states (standardised state vectors, :mod:`pingpong_irl.irl.states`) by their
H-window values J_H. ``variant="source"`` maximises the source study's objective
(1/n) Σₜ [J_H^E(t, w) − mean_k J_H^N(nn_k(t), w)] − λ‖w‖², whose maximiser is
w = d̄/(2λ) with d̄ the mean window difference (the source sums over t; the mean makes
λ independent of the number of strokes and leaves the direction unchanged);
``variant="soft"`` minimises the mean hinge (1/n) Σₜ max(0, 1 − w·dₜ) subject to
‖w‖₂ ≤ 1, which caps the pull of differences already ranked right. Both work on
standardised features; cvxpy programs check the solver's status and fall back to the
next solver in ``solvers``.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import cvxpy as cp
import numpy as np
import pandas as pd
from sklearn.neighbors import NearestNeighbors

from ..errors import FitError, FitWarning
from .base import IRLEstimator, warn_if_indistinguishable
from .bootstrap import resample_groups
from .data import StrokeData, as_window_matrix
from .scaling import select_columns
from .states import stroke_states

DEFAULT_SOLVERS = ("CLARABEL", "SCS")
"""The conic solvers tried in turn (both ship with cvxpy)."""
MARGIN_TOLERANCE = 1e-6
"""An MMG margin up to this (the solvers' accuracy) counts as no margin."""


class MaxMarginGameIRL(IRLEstimator):
    """MMG: the reward under which the experts' rallies beat every baseline player's by the widest margin.

    Learning uses whole-rally game values, which do not depend on the horizon;
    ``horizon`` sets the window of :meth:`reward`. ``discount`` (0, 1] weighs the
    player's i-th shot of a rally by discount**i. Features are divided by their std but
    not centred (a sum over a rally keeps its origin).
    """

    method = "mmg"

    def __init__(self, horizon=3, features=None, discount=1.0, n_groups=10, solvers=DEFAULT_SOLVERS,
                 standardise=True, bootstrap=0, n_jobs=None, random_state=None):
        self.horizon = horizon
        self.features = features
        self.discount = discount
        self.n_groups = n_groups
        self.solvers = solvers
        self.standardise = standardise
        self.bootstrap = bootstrap
        self.n_jobs = n_jobs
        self.random_state = random_state

    def fit_windows(self, expert_returns, baseline_returns, baseline_players=None, feature_names=None):
        """Fit on precomputed game values F(τ) (rows: rallies, raw units); give ``self``.

        ``baseline_players`` labels each baseline rally with its player (default: one player).
        """
        expert, names = as_window_matrix(expert_returns, feature_names, "expert_returns")
        baseline, _ = as_window_matrix(baseline_returns, names, "baseline_returns")
        players = np.zeros(len(baseline), dtype=np.int64) if baseline_players is None else \
            pd.factorize(np.asarray(baseline_players))[0]

        def build(rng):
            scale, keep = self._scale_and_select([expert, baseline], names, centred=False)
            problem = _GameProblem(scale.transform(select_columns(expert, keep)),
                                   scale.transform(select_columns(baseline, keep)), players,
                                   np.arange(len(expert)), len(expert) + np.arange(len(baseline)))
            warn_if_indistinguishable(problem.expert, problem.baseline)
            return problem, scale, {"n_windows": len(expert), "n_baseline": len(baseline)}

        self._fit_arrays(build)
        return self

    def _uses_windows(self) -> bool:
        return False

    def _variant(self) -> str:
        return f"game values, discount {self.discount:g}"

    def _problem_from_strokes(self, data: StrokeData, rng):
        if not 0.0 < float(self.discount) <= 1.0:
            raise FitError(f"discount: expected a number in (0, 1], got {self.discount!r}.")
        rows = np.concatenate([data.expert_rows, data.baseline_rows])
        scale, keep = self._scale_and_select(data.values[rows], data.names, centred=False)
        returns, pair_rally, pair_hitter = rally_returns(data, float(self.discount))
        returns = scale.transform(select_columns(returns, keep))
        is_expert = np.isin(pair_hitter, data.experts)
        is_baseline = np.isin(pair_hitter, data.baseline)
        problem = _GameProblem(returns[is_expert], returns[is_baseline],
                               pd.factorize(pair_hitter[is_baseline])[0], pair_rally[is_expert],
                               pair_rally[is_baseline])
        if len(problem.expert) < 1 or len(problem.baseline) < 2:
            raise FitError(f"strokes: {len(problem.expert)} expert and {len(problem.baseline)} baseline rallies "
                           f"with complete features; expected at least 1 and 2.")
        warn_if_indistinguishable(problem.expert, problem.baseline)
        return problem, scale, {"n_windows": len(problem.expert), "n_baseline": len(problem.baseline)}

    def _solve(self, problem: _GameProblem, rng):
        mu_expert = problem.expert.mean(axis=0)
        codes = problem.baseline_players
        n_players = int(codes.max()) + 1
        if n_players >= 2:
            counts = np.bincount(codes, minlength=n_players).astype(float)
            sums = np.zeros((n_players, problem.baseline.shape[1]))
            np.add.at(sums, codes, problem.baseline)
            mu_other = sums / counts[:, None]
            groups = "players"
        else:
            n = len(problem.baseline)
            draws = rng.multinomial(n, np.full(n, 1.0 / n), size=int(self.n_groups))
            mu_other = draws @ problem.baseline / n
            groups = f"{int(self.n_groups)} bootstrap groups of one player's rallies"
        differences = mu_expert - mu_other
        d = differences.shape[1]
        w, t = cp.Variable(d), cp.Variable()
        program = cp.Problem(cp.Maximize(t), [differences @ w >= t, cp.norm(w, 2) <= 1])
        solver, status = solve_program(program, self.solvers, "MMG margin program")
        margin = float(t.value)
        separated = margin > MARGIN_TOLERANCE
        weights = (margin if separated else 0.0) * np.asarray(w.value, dtype=float)
        if not separated:
            warnings.warn(f"MMG: no reward gives the experts' rallies a higher value than every baseline group's "
                          f"(margin {margin:.3g} ≤ {MARGIN_TOLERANCE:g}): the weights are set to 0.", FitWarning,
                          stacklevel=2)
        return weights, {"solver": solver, "status": status, "iterations": _iterations(program),
                         "objective": margin, "margin": margin, "groups": groups, "n_groups": len(mu_other),
                         "ess": None, "gradient_norm": None}


class MaxMarginStateIRL(IRLEstimator):
    """MMS: the reward under which expert windows beat the windows of the most similar baseline states.

    ``k_neighbors`` baseline states per expert stroke (1: the source's most similar
    state); ``variant`` 'source' (closed form, ``lam`` = λ) or 'soft' (hinge, ‖w‖₂ ≤ 1).
    """

    method = "mms"

    def __init__(self, horizon=3, features=None, k_neighbors=1, lam=1.0, variant="source",
                 solvers=DEFAULT_SOLVERS, standardise=True, bootstrap=0, n_jobs=None, random_state=None):
        self.horizon = horizon
        self.features = features
        self.k_neighbors = k_neighbors
        self.lam = lam
        self.variant = variant
        self.solvers = solvers
        self.standardise = standardise
        self.bootstrap = bootstrap
        self.n_jobs = n_jobs
        self.random_state = random_state

    def fit_windows(self, expert_windows, baseline_windows, expert_states, baseline_states, feature_names=None):
        """Fit on precomputed H-window mean features and state vectors (rows: strokes); give ``self``.

        States are compared as given (standardise them first if their units differ).
        """
        expert, names = as_window_matrix(expert_windows, feature_names, "expert_windows")
        baseline, _ = as_window_matrix(baseline_windows, names, "baseline_windows")
        e_states = np.asarray(expert_states, dtype=float).reshape(len(expert), -1)
        b_states = np.asarray(baseline_states, dtype=float).reshape(len(baseline), -1)

        def build(rng):
            scale, keep = self._scale_and_select([expert, baseline], names)
            problem = _StateProblem(scale.transform(select_columns(expert, keep)), e_states,
                                    scale.transform(select_columns(baseline, keep)), b_states,
                                    np.arange(len(expert)), len(expert) + np.arange(len(baseline)))
            warn_if_indistinguishable(problem.expert, problem.baseline)
            return problem, scale, {"n_windows": len(expert), "n_baseline": len(baseline)}

        self._check_params(len(baseline))
        self._fit_arrays(build)
        return self

    def _variant(self) -> str:
        return f"{self.variant}, k={self.k_neighbors}"

    def _check_params(self, n_baseline: int) -> None:
        if self.variant not in ("source", "soft"):
            raise FitError(f"variant: expected 'source' or 'soft', got {self.variant!r}.")
        k = self.k_neighbors
        if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or k < 1:
            raise FitError(f"k_neighbors: expected a whole number ≥ 1, got {k!r}.")
        if k > n_baseline:
            raise FitError(f"k_neighbors: {k} neighbours asked for but only {n_baseline} baseline windows; "
                           f"expected k_neighbors ≤ the number of baseline windows.")
        if self.variant == "source" and not float(self.lam) > 0:
            raise FitError(f"lam: expected a positive number, got {self.lam!r}.")

    def _problem_from_strokes(self, data: StrokeData, rng):
        self._check_params(len(data.baseline_rows))
        rows = np.concatenate([data.expert_rows, data.baseline_rows])
        scale, keep = self._scale_and_select(data.windows[rows], data.names)
        states = stroke_states(data.strokes)
        state_scale = states.scale(rows)
        windows = select_columns(data.windows, keep)
        problem = _StateProblem(scale.transform(windows[data.expert_rows]),
                                states.standardised(state_scale, data.expert_rows),
                                scale.transform(windows[data.baseline_rows]),
                                states.standardised(state_scale, data.baseline_rows),
                                data.rally[data.expert_rows], data.rally[data.baseline_rows])
        warn_if_indistinguishable(problem.expert, problem.baseline)
        info = {"n_windows": len(data.expert_rows), "n_baseline": len(data.baseline_rows),
                "states": states.report()}
        return problem, scale, info

    def _solve(self, problem: _StateProblem, rng):
        # Brute force (chunked distance products) beats the trees on 15-d states: measured 1.7 s against
        # 2.5 s (k-d tree) for 10⁴ expert and 5·10⁴ baseline states on 2 cores.
        neighbours = NearestNeighbors(n_neighbors=int(self.k_neighbors), algorithm="brute").fit(
            problem.baseline_states)
        distance, index = neighbours.kneighbors(problem.expert_states)
        differences = problem.expert - problem.baseline[index].mean(axis=1)
        common = {"ess": None, "gradient_norm": None, "mean_neighbour_distance": float(distance.mean())}
        if self.variant == "source":
            lam = float(self.lam)
            mean_difference = differences.mean(axis=0)
            weights = mean_difference / (2.0 * lam)
            objective = float(weights @ mean_difference - lam * weights @ weights)
            return weights, {"solver": "closed form", "status": "optimal", "iterations": 0,
                             "objective": objective, **common}
        w = cp.Variable(differences.shape[1])
        program = cp.Problem(cp.Minimize(cp.sum(cp.pos(1 - differences @ w)) / len(differences)),
                             [cp.norm(w, 2) <= 1])
        solver, status = solve_program(program, self.solvers, "MMS soft-margin program")
        weights = np.asarray(w.value, dtype=float)
        violated = float(np.mean(differences @ weights < 1.0))
        return weights, {"solver": solver, "status": status, "iterations": _iterations(program),
                         "objective": float(program.value), "margin_violations": violated, **common}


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
class _GameProblem:
    expert: np.ndarray
    baseline: np.ndarray
    baseline_players: np.ndarray
    expert_groups: np.ndarray
    baseline_groups: np.ndarray

    def resample(self, rng) -> _GameProblem:
        e, b = resample_groups([self.expert_groups, self.baseline_groups], rng)
        return _GameProblem(self.expert[e], self.baseline[b], self.baseline_players[b], self.expert_groups[e],
                            self.baseline_groups[b])


@dataclass(frozen=True)
class _StateProblem:
    expert: np.ndarray
    expert_states: np.ndarray
    baseline: np.ndarray
    baseline_states: np.ndarray
    expert_groups: np.ndarray
    baseline_groups: np.ndarray

    def resample(self, rng) -> _StateProblem:
        e, b = resample_groups([self.expert_groups, self.baseline_groups], rng)
        return _StateProblem(self.expert[e], self.expert_states[e], self.baseline[b], self.baseline_states[b],
                             self.expert_groups[e], self.baseline_groups[b])


def _iterations(program: cp.Problem):
    stats = program.solver_stats
    return None if stats is None else stats.num_iters

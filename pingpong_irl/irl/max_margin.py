"""Model-free max-margin IRL (Abbeel & Ng 2004; Muelling et al. 2014): on game values and on state values.

Both compare what the experts did with what they could have done, by default with the
same sampled alternatives as RE (``alternatives="sampled"``, :mod:`.sampler`): at each of
the experts' strokes, the expected features of the recorded shot (its latent aims, uniform
weights) against each alternative shot at the same state.

* :class:`MaxMarginStateIRL` (MMS) on state values J_H: ``variant="soft"`` minimises the
  mean hinge max(0, 1 − w·(J^E − J^alt)) over every (stroke, alternative) pair with the
  style weights' L1 norm at most 1 and ``won``/``lost`` free (bounded, they shrank and the
  style features absorbed the players' pursuit of winning, as in RE); ``variant="source"``
  the source study's (1/n) Σ [J^E − J^N] − λ‖w‖², maximised by w = d̄/(2λ).
* :class:`MaxMarginGameIRL` (MMG) on game values F(τ), the (discounted) sum of a player's
  features over a rally: per rally the experts' against each of K alternative players who
  play the k-th alternative at every one of the experts' strokes, by the same soft margin.

``alternatives="players"`` is the source study's setting: MMS compares each expert window
with the k most similar baseline states, MMG the experts' mean game value with each
baseline player's (or ``n_groups`` bootstrap groups of one player's rallies), max t with
w·(μ_E − μ_j) ≥ t and ‖w‖₂ ≤ 1, reported as t·w. The players setting recovers simulated
rewards far worse than the sampled one (``docs/rewards.md``; docs/design.md §5): another player's
realised features differ from the expert's by what happened to them as much as by what they chose.
"""

from __future__ import annotations

import warnings

import numpy as np
import pandas as pd
from sklearn.neighbors import NearestNeighbors

from ..errors import FitError, FitWarning
from ..parameters import check_parameters
from .base import NO_BASELINE, IRLEstimator, warn_if_indistinguishable
from .data import StrokeData, as_window_matrix
from .margins import (
    GameProblem,
    PairProblem,
    StateProblem,
    iterations,
    rally_pairs,
    rally_returns,
    soft_margin,
    solve_program,
    stroke_pairs,
)
from .problems import set_softmax
from .sampler import ShotSampler, fit_choice_sets
from .scaling import select_columns
from .states import stroke_states

DEFAULT_SOLVERS = ("CLARABEL", "SCS")
"""The conic solvers tried in turn (both ship with cvxpy)."""
MARGIN_TOLERANCE = 1e-6
"""An MMG margin up to this (the solvers' accuracy) counts as no margin."""

__all__ = ["MaxMarginGameIRL", "MaxMarginStateIRL", "solve_program", "DEFAULT_SOLVERS"]


def _alternatives_rule(value) -> str | None:
    return None if value in ("players", "sampled") or isinstance(value, ShotSampler) else \
        "'sampled', 'players' or a ShotSampler"


def _solvers_rule(value) -> str | None:
    return None if isinstance(value, (tuple, list)) and value and all(isinstance(v, str) for v in value) else \
        "a non-empty list of cvxpy solver names"


class MaxMarginGameIRL(IRLEstimator):
    """MMG: the reward under which the experts' rallies beat the alternatives' by the widest margin.

    Learning uses whole-rally game values, which do not depend on the horizon;
    ``horizon`` sets the window of :meth:`reward`. ``discount`` (0, 1] weighs the
    player's i-th shot of a rally by discount**i.
    """

    method = "mmg"
    _needs_baseline = False  # checked per setting: 'players' needs one
    _parameter_constraints = {
        "horizon": ("int", 1, None), "alternatives": _alternatives_rule, "discount": ("float", 1e-9, 1.0),
        "n_groups": ("int", 2, None), "solvers": _solvers_rule, "standardise": ("bool",),
        "bootstrap": ("int", 0, None), "n_jobs": ("int or None", None, None),
    }

    def __init__(self, *, horizon: int = 3, features=None, alternatives="sampled", discount: float = 1.0,
                 n_groups: int = 10, solvers=DEFAULT_SOLVERS, standardise: bool = True, bootstrap: int = 0,
                 n_jobs=None, random_state=None):
        self.horizon = horizon
        self.features = features
        self.alternatives = alternatives
        self.discount = discount
        self.n_groups = n_groups
        self.solvers = solvers
        self.standardise = standardise
        self.bootstrap = bootstrap
        self.n_jobs = n_jobs
        self.random_state = random_state

    def fit_game_values(self, expert_returns, baseline_returns, baseline_players=None, feature_names=None):
        """Fit on precomputed game values F(τ) (rows: rallies, raw units), the players setting; give ``self``.

        ``baseline_players`` labels each baseline rally with its player (default: one player).
        """
        check_parameters(self)
        expert, names = as_window_matrix(expert_returns, feature_names, "expert_returns")
        baseline, _ = as_window_matrix(baseline_returns, names, "baseline_returns")
        players = np.zeros(len(baseline), dtype=np.int64) if baseline_players is None else \
            pd.factorize(np.asarray(baseline_players))[0]

        def build(rng):
            scale, keep = self._scale_and_select([expert, baseline], names, centred=False)
            problem = GameProblem(scale.transform(select_columns(expert, keep)),
                                  scale.transform(select_columns(baseline, keep)), players,
                                  np.arange(len(expert)), len(expert) + np.arange(len(baseline)))
            warn_if_indistinguishable(problem.expert, problem.baseline)
            return problem, scale, {"n_windows": len(expert), "n_baseline": len(baseline)}

        self._fit_arrays(build)
        return self

    def _uses_windows(self) -> bool:
        return False

    def _variant(self) -> str:
        setting = "players" if self.alternatives == "players" else "sampled alternatives"
        return f"game values, {setting}, discount {self.discount:g}"

    def _problem_from_strokes(self, data: StrokeData, rng):
        if self.alternatives != "players":
            sets, scale, names, _, info = fit_choice_sets(self.alternatives, data, 1, self._scale_and_select, rng)
            chosen, alternatives, valid = _expectations(scale, sets)
            own_index = _own_index(data.strokes, sets.rows)
            problem = rally_pairs(chosen, alternatives, valid, data.rally[sets.rows], own_index,
                                  float(self.discount), names)
            return problem, scale, {**info, "n_rallies": int(len(np.unique(problem.groups)))}
        if len(data.baseline_rows) == 0:
            raise FitError(NO_BASELINE.format("alternatives='players'"),
                           cli=NO_BASELINE.format("--alternatives players"))
        rows = np.concatenate([data.expert_rows, data.baseline_rows])
        scale, keep = self._scale_and_select(data.values[rows], data.names, centred=False)
        returns, pair_rally, pair_hitter = rally_returns(data, float(self.discount))
        returns = scale.transform(select_columns(returns, keep))
        is_expert = np.isin(pair_hitter, data.experts)
        is_baseline = np.isin(pair_hitter, data.baseline)
        problem = GameProblem(returns[is_expert], returns[is_baseline], pd.factorize(pair_hitter[is_baseline])[0],
                              pair_rally[is_expert], pair_rally[is_baseline])
        if len(problem.expert) < 1 or len(problem.baseline) < 2:
            raise FitError(f"strokes: {len(problem.expert)} expert and {len(problem.baseline)} baseline rallies "
                           f"with complete features; expected at least 1 and 2.")
        warn_if_indistinguishable(problem.expert, problem.baseline)
        return problem, scale, {"n_windows": len(problem.expert), "n_baseline": len(problem.baseline)}

    def _solve(self, problem, rng):
        if isinstance(problem, PairProblem):
            weights, solver, status, objective = soft_margin(problem.differences, problem.names, self.solvers,
                                                             "MMG soft-margin program")
            return weights, {"solver": solver, "status": status, "objective": objective, "iterations": None,
                             "margin_violations": float(np.mean(problem.differences @ weights < 1.0)),
                             "ess": None, "gradient_norm": None}
        return self._solve_players(problem, rng)

    def _solve_players(self, problem: GameProblem, rng):
        import cvxpy as cp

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
            warnings.warn("MMG: one baseline player, so the margin is against bootstrap groups of its own rallies, "
                          "which differ from each other by chance only: the weights say how the experts differ "
                          "from that player, not what they want (--alternatives sampled compares them with their "
                          "own alternatives).", FitWarning, stacklevel=2)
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
        return weights, {"solver": solver, "status": status, "iterations": iterations(program),
                         "objective": margin, "margin": margin, "groups": groups, "n_groups": len(mu_other),
                         "ess": None, "gradient_norm": None}


class MaxMarginStateIRL(IRLEstimator):
    """MMS: the reward under which the experts' windows beat the alternatives' at the same states.

    ``variant`` 'soft' (hinge, see the module) or 'source' (closed form, ``lam`` = λ);
    with ``alternatives="players"``, ``k_neighbors`` baseline states per expert stroke (1:
    the source's most similar state).
    """

    method = "mms"
    _needs_baseline = False  # checked per setting: 'players' needs one
    _parameter_constraints = {
        "horizon": ("int", 1, None), "alternatives": _alternatives_rule, "variant": ("choice", ("soft", "source")),
        "k_neighbors": ("int", 1, None), "lam": ("float", 1e-12, None), "solvers": _solvers_rule,
        "standardise": ("bool",), "bootstrap": ("int", 0, None), "n_jobs": ("int or None", None, None),
    }

    def __init__(self, *, horizon: int = 3, features=None, alternatives="sampled", variant: str = "soft",
                 k_neighbors: int = 1, lam: float = 1.0, solvers=DEFAULT_SOLVERS, standardise: bool = True,
                 bootstrap: int = 0, n_jobs=None, random_state=None):
        self.horizon = horizon
        self.features = features
        self.alternatives = alternatives
        self.variant = variant
        self.k_neighbors = k_neighbors
        self.lam = lam
        self.solvers = solvers
        self.standardise = standardise
        self.bootstrap = bootstrap
        self.n_jobs = n_jobs
        self.random_state = random_state

    def fit_windows(self, expert_windows, baseline_windows, expert_states, baseline_states, feature_names=None):
        """Fit on precomputed H-window mean features and state vectors (rows: strokes), the players setting.

        States are compared as given (standardise them first if their units differ); gives ``self``.
        """
        check_parameters(self)
        expert, names = as_window_matrix(expert_windows, feature_names, "expert_windows")
        baseline, _ = as_window_matrix(baseline_windows, names, "baseline_windows")
        e_states = np.asarray(expert_states, dtype=float).reshape(len(expert), -1)
        b_states = np.asarray(baseline_states, dtype=float).reshape(len(baseline), -1)
        self._check_neighbors(len(baseline))

        def build(rng):
            scale, keep = self._scale_and_select([expert, baseline], names)
            problem = StateProblem(scale.transform(select_columns(expert, keep)), e_states,
                                   scale.transform(select_columns(baseline, keep)), b_states,
                                   np.arange(len(expert)), len(expert) + np.arange(len(baseline)))
            warn_if_indistinguishable(problem.expert, problem.baseline)
            return problem, scale, {"n_windows": len(expert), "n_baseline": len(baseline)}

        self._fit_arrays(build)
        return self

    def _variant(self) -> str:
        if self.alternatives == "players":
            return f"{self.variant}, players, k={self.k_neighbors}"
        return f"{self.variant}, sampled alternatives"

    def _check_neighbors(self, n_baseline: int) -> None:
        if self.k_neighbors > n_baseline:
            raise FitError(f"k_neighbors: {self.k_neighbors} neighbours asked for but only {n_baseline} baseline "
                           f"windows; expected k_neighbors ≤ the number of baseline windows.")

    def _problem_from_strokes(self, data: StrokeData, rng):
        if self.alternatives != "players":
            sets, scale, names, _, info = fit_choice_sets(self.alternatives, data, int(self.horizon),
                                                          self._scale_and_select, rng)
            chosen, alternatives, valid = _expectations(scale, sets)
            return stroke_pairs(chosen, alternatives, valid, data.rally[sets.rows], names), scale, info
        if len(data.baseline_rows) == 0:
            raise FitError(NO_BASELINE.format("alternatives='players'"),
                           cli=NO_BASELINE.format("--alternatives players"))
        self._check_neighbors(len(data.baseline_rows))
        rows = np.concatenate([data.expert_rows, data.baseline_rows])
        scale, keep = self._scale_and_select(data.windows[rows], data.names)
        states = stroke_states(data.strokes)
        state_scale = states.scale(rows)
        windows = select_columns(data.windows, keep)
        problem = StateProblem(scale.transform(windows[data.expert_rows]),
                               states.standardised(state_scale, data.expert_rows),
                               scale.transform(windows[data.baseline_rows]),
                               states.standardised(state_scale, data.baseline_rows),
                               data.rally[data.expert_rows], data.rally[data.baseline_rows])
        warn_if_indistinguishable(problem.expert, problem.baseline)
        return problem, scale, {"n_windows": len(data.expert_rows), "n_baseline": len(data.baseline_rows),
                                "states": states.report()}

    def _solve(self, problem, rng):
        if isinstance(problem, PairProblem):
            differences, common = problem.differences, {"ess": None, "gradient_norm": None}
        else:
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
        if isinstance(problem, PairProblem):
            weights, solver, status, objective = soft_margin(differences, problem.names, self.solvers,
                                                             "MMS soft-margin program")
            return weights, {"solver": solver, "status": status, "iterations": None, "objective": objective,
                             "margin_violations": float(np.mean(differences @ weights < 1.0)), **common}
        import cvxpy as cp

        w = cp.Variable(differences.shape[1])
        program = cp.Problem(cp.Minimize(cp.sum(cp.pos(1 - differences @ w)) / len(differences)),
                             [cp.norm(w, 2) <= 1])
        solver, status = solve_program(program, self.solvers, "MMS soft-margin program")
        weights = np.asarray(w.value, dtype=float)
        violated = float(np.mean(differences @ weights < 1.0))
        return weights, {"solver": solver, "status": status, "iterations": iterations(program),
                         "objective": float(program.value), "margin_violations": violated, **common}


def _expectations(scale, sets) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Give standardised (chosen expectation (n, d), alternatives (n, K, d), usable (n, K)) of choice sets.

    The chosen expectation weighs the recorded shot's latent aims by their kernel weights
    (a failed ball of unknown landing by its alternatives' chances of failing); the
    alternatives are the options drawn from the proposal (the last K of each set).
    """
    chosen = scale.transform(np.where(np.isfinite(sets.chosen_log_weight)[..., None], np.nan_to_num(sets.chosen), 0.0))
    _, weights = set_softmax(chosen, sets.chosen_log_weight, np.zeros(chosen.shape[-1]))
    mean = np.einsum("nm,nmd->nd", weights, chosen)
    k = int(sets.info["alternatives"])
    alternatives = scale.transform(np.nan_to_num(sets.options[:, -k:]))
    valid = np.isfinite(sets.options_log_weight[:, -k:])
    return mean, alternatives, valid


def _own_index(strokes: pd.DataFrame, rows: np.ndarray) -> np.ndarray:
    """Give the index of each stroke on ``rows`` among its hitter's strokes of the rally (0 for the first)."""
    index = strokes["stroke_index"].to_numpy()[rows]
    return index // 2

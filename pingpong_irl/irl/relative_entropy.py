"""Relative-entropy IRL (Boularias, Kober & Peters 2011), model-free, with two kinds of baseline samples.

RE finds the distribution P closest in KL to a baseline Q with |E_P[F] − F̂_E| ≤ ε per
feature. Its dual, maximised here with L-BFGS-B on θ = θ⁺ − θ⁻ (θ± ≥ 0) in log space, is

    g(θ) = L(θ) − Σᵢ εᵢ|θᵢ|,

with L the objective of the baseline (:mod:`.problems`) over standardised window features
and εᵢ a tolerance per feature. ``epsilon="auto"`` (the default) takes Hoeffding's bound
rangeᵢ √(ln(2/δ) / 2n) (n expert strokes, confidence 1 − δ) for the style features and none
for ``won`` and ``lost``: winning and not failing are the game's own objective, every player
pursues them, and a tolerance on them made the style features absorb that pursuit (measured in
``docs/rewards.md``; docs/design.md §5). ``"hoeffding"`` applies the bound to every feature; numbers are
tolerances in standard deviations.

* ``alternatives="sampled"`` (default) or a :class:`~.sampler.ShotSampler`: Q is a uniform
  policy at the experts' own states, and L the conditional log-likelihood of each recorded
  stroke against its sampled alternatives, the recorded shot being an aim plus an
  execution error (:mod:`.choice_sets`). Baseline players contribute outcomes to the
  outcome model, never candidates.
* ``alternatives="players"`` (the source study's setting): the baseline players' windows
  are the samples, with one partition function over all of them.
"""

from __future__ import annotations

import warnings

import numpy as np
import pandas as pd
from scipy.optimize import minimize
from sklearn.utils.validation import check_is_fitted

from ..errors import FitError, FitWarning
from ..features import compute_features
from ..parallel import one_thread
from ..parameters import check_parameters
from ..strokes import validate_strokes
from .base import NO_BASELINE, IRLEstimator, warn_if_indistinguishable
from .data import StrokeData, as_window_matrix, player_list
from .problems import ChoiceProblem, PlayersProblem
from .sampler import ShotSampler, fit_choice_sets
from .scaling import select_columns
from .shots import serves

OUTCOME_FEATURES = ("won", "lost")
"""Features ``epsilon="auto"`` gives no tolerance: the game's own objective (see the module docstring)."""


def _alternatives_rule(value) -> str | None:
    return None if value == "players" or value == "sampled" or isinstance(value, ShotSampler) else \
        "'sampled', 'players' or a ShotSampler"


def _epsilon_rule(value) -> str | None:
    if isinstance(value, str) and value in ("auto", "hoeffding"):
        return None
    given = np.asarray(value, dtype=float) if not isinstance(value, (str, bool)) else np.array([np.nan])
    return None if given.ndim <= 1 and np.all(np.isfinite(given)) and np.all(given >= 0) else \
        "'auto', 'hoeffding', or non-negative tolerances in std (one number or one per feature)"


class RelativeEntropyIRL(IRLEstimator):
    """RE: the reward under which the experts' recorded strokes are the most likely choices (see the module)."""

    method = "re"
    _needs_baseline = False  # checked per variant: 'players' needs one
    _parameter_constraints = {
        "horizon": ("int", 1, None), "alternatives": _alternatives_rule, "epsilon": _epsilon_rule,
        "delta": ("float", 1e-12, 1 - 1e-12), "max_iter": ("int", 1, None), "standardise": ("bool",),
        "bootstrap": ("int", 0, None), "n_jobs": ("int or None", None, None),
    }

    def __init__(self, *, horizon: int = 3, features=None, alternatives="sampled", epsilon="auto", delta: float = 0.05,
                 max_iter: int = 1000, standardise: bool = True, bootstrap: int = 0, n_jobs=None, random_state=None):
        self.horizon = horizon
        self.features = features
        self.alternatives = alternatives
        self.epsilon = epsilon
        self.delta = delta
        self.max_iter = max_iter
        self.standardise = standardise
        self.bootstrap = bootstrap
        self.n_jobs = n_jobs
        self.random_state = random_state

    @property
    def _sampled(self) -> bool:
        return self.alternatives != "players"

    def fit_windows(self, expert_windows, baseline_windows, feature_names=None, importance_weights=None,
                    valid=None):
        """Fit on precomputed windows (raw units); give ``self``.

        'players': ``baseline_windows`` (m, d) are the baseline samples, with optional
        ``importance_weights`` (m,). Sampled: ``baseline_windows`` (n, K, d) are the K
        alternatives of each of the n expert windows (the observed window is one
        candidate of its own set), ``valid`` (n, K) which are usable.
        """
        check_parameters(self)
        self.sampler_ = None  # no strokes: nothing to draw held-out alternatives from
        expert, names = as_window_matrix(expert_windows, feature_names, "expert_windows")
        baseline, _ = as_window_matrix(baseline_windows, names, "baseline_windows", ndim=3 if self._sampled else 2)
        if self._sampled and baseline.shape[0] != len(expert):
            raise FitError(f"baseline_windows: {baseline.shape[0]} candidate sets for {len(expert)} expert windows; "
                           f"expected one set of alternatives per expert window.")

        def build(rng):
            scale, keep = self._scale_and_select([expert, baseline], names)
            groups = np.arange(len(expert))
            observed = scale.transform(select_columns(expert, keep))
            samples = scale.transform(select_columns(baseline, keep))
            if self._sampled:
                mask = np.ones(baseline.shape[:2], dtype=bool) if valid is None else np.asarray(valid, dtype=bool)
                problem = _single_choice_problem(observed, samples, mask, groups, scale.names)
            else:
                problem = PlayersProblem(observed, samples, _importance(importance_weights, len(baseline)), groups,
                                         len(expert) + np.arange(len(baseline)), tuple(scale.names))
                warn_if_indistinguishable(problem.expert, problem.baseline)
            return problem, scale, {"n_windows": len(expert), "n_baseline": int(np.prod(baseline.shape[:-1]))}

        self._fit_arrays(build)
        return self

    def log_likelihood(self, strokes: pd.DataFrame, players=None, per_stroke: bool = False, random_state=None,
                       weights=None):
        """Give the mean conditional log-likelihood [nats per stroke] of ``players``' recorded strokes.

        Each stroke's choice set is drawn afresh at its state by the fitted sampler (its
        proposal, outcome model and continuation, learned on the fitted strokes only);
        ``players`` default to the fitted experts. With ``per_stroke`` a Series by stroke
        is given instead. The same ``random_state`` (default: the estimator's) draws the
        same alternatives and aims for the same strokes, so fits with different horizons
        compare stroke by stroke. ``weights`` (raw units, by feature; default the fitted
        ones) scores another reward on the same choice sets. The value is a log density of
        where each ball came down (latent aims) or of a failure, so it compares rewards and
        horizons on the same strokes, not across datasets.
        """
        check_is_fitted(self, "weights_")
        if getattr(self, "sampler_", None) is None:
            raise FitError("log_likelihood: defined only for RE fitted on strokes with sampled alternatives; "
                           "expected such a fit.")
        table = validate_strokes(strokes)
        names = list(self.feature_names_in_)
        available = compute_features(table, validate=False).values.columns
        missing = [n for n in names if n not in available]
        if missing:
            raise FitError(f"strokes: feature '{missing[0]}' of the fitted reward is not available; expected a "
                           f"table that supplies every fitted feature.")
        who = self.experts_ if players is None else player_list(players, "players")
        rows = np.flatnonzero(np.isin(table["hitter"].to_numpy(dtype=object), who)
                              & (bool(self.sampler_.include_serves) | ~serves(table)))
        if len(rows) == 0:
            raise FitError(f"players: no usable stroke of {', '.join(who)} in the table; expected at least one.")
        rng = np.random.default_rng(self.random_state if random_state is None else random_state)
        sets = self.sampler_.choice_sets(table, rows, names, rng)
        if len(sets.rows) == 0:
            raise FitError(f"players: none of the {len(rows)} strokes of {', '.join(who)} gives a choice set; "
                           f"expected strokes with a recorded landing or a failure.")
        # Raw features under raw weights give the fitted scores up to a constant per set (the cells and lost sum
        # to 1 on every candidate, so centring the cells shifts every score of a set alike).
        problem = _choice_problem(sets.chosen, sets.chosen_log_weight, sets.options, sets.options_log_weight,
                                  sets.rows)
        raw = self.raw_weights_ if weights is None else pd.Series(weights, dtype=float)
        ll = problem.per_set(raw.reindex(names, fill_value=0.0).to_numpy())
        if per_stroke:
            return pd.Series(ll, index=strokes.index[sets.rows], name="log_likelihood")
        return float(ll.mean())

    # --- the method --------------------------------------------------------------------

    def _variant(self) -> str:
        return "players alternatives" if not self._sampled else "sampled alternatives"

    def _problem_from_strokes(self, data: StrokeData, rng):
        info = {"n_windows": len(data.expert_rows)}
        if not self._sampled:
            rows = np.concatenate([data.expert_rows, data.baseline_rows])
            scale, keep = self._scale_and_select(data.windows[rows], data.names)
            windows = select_columns(data.windows, keep)
            if len(data.baseline_rows) == 0:
                raise FitError(NO_BASELINE.format("alternatives='players'"),
                               cli=NO_BASELINE.format("--alternatives players"))
            problem = PlayersProblem(scale.transform(windows[data.expert_rows]),
                                     scale.transform(windows[data.baseline_rows]),
                                     _importance(None, len(data.baseline_rows)), data.rally[data.expert_rows],
                                     data.rally[data.baseline_rows], tuple(scale.names))
            warn_if_indistinguishable(problem.expert, problem.baseline)
            self.sampler_ = None
            return problem, scale, {**info, "n_baseline": len(data.baseline_rows)}
        sets, scale, names, sampler, info = fit_choice_sets(self.alternatives, data, int(self.horizon),
                                                            self._scale_and_select, rng)
        problem = _choice_problem(scale.transform(sets.chosen), sets.chosen_log_weight,
                                  scale.transform(sets.options), sets.options_log_weight,
                                  data.rally[sets.rows], names)
        self.sampler_ = sampler
        return problem, scale, info

    def _solve(self, problem, rng):
        d = problem.chosen.shape[-1] if isinstance(problem, ChoiceProblem) else problem.expert.shape[1]
        epsilon = self._epsilon(problem, d)

        def negative_dual(x):
            theta = x[:d] - x[d:]
            value, g = problem.objective(theta)
            return -value + epsilon @ (x[:d] + x[d:]), np.concatenate([-g + epsilon, g + epsilon])

        # Matrix-vector products of this shape run slower on several BLAS threads (measured on 2 cores).
        with one_thread("blas"):
            result = minimize(negative_dual, np.zeros(2 * d), jac=True, method="L-BFGS-B",
                              bounds=[(0.0, None)] * (2 * d),
                              options={"maxiter": int(self.max_iter), "gtol": 1e-9, "ftol": 1e-13})
        theta = result.x[:d] - result.x[d:]
        value, smooth = problem.objective(theta)
        residual = np.where(theta != 0, smooth - epsilon * np.sign(theta),
                            np.sign(smooth) * np.maximum(np.abs(smooth) - epsilon, 0.0))
        ess, ess_importance = problem.effective_sizes(theta)
        if not np.all(np.isfinite(theta)):
            raise FitError("RE: the solver gave non-finite weights; expected finite features (this is a bug to "
                           "report with the data).")
        diagnostics = {"solver": "L-BFGS-B", "status": str(result.message), "converged": bool(result.success),
                       "iterations": int(result.nit), "evaluations": int(result.nfev),
                       "objective": float(-result.fun), "dual_value": float(-result.fun),
                       "gradient_norm": float(np.linalg.norm(residual)), "ess": ess,
                       "ess_importance": ess_importance, "epsilon": epsilon.tolist()}
        if isinstance(problem, ChoiceProblem):
            diagnostics["log_likelihood"] = float(value)
        if not result.success:
            warnings.warn(f"RE: L-BFGS-B stopped before converging ({result.message}); the weights may be off.",
                          FitWarning, stacklevel=2)
        if not np.any(theta):
            warnings.warn("RE: every weight is 0: the experts' choices are explained within ε by the baseline, so "
                          "the data show no preference.", FitWarning, stacklevel=2)
        elif ess < problem.ess_floor():
            warnings.warn(f"RE: the fitted reweighting rests on an effective {ess:.2f} samples "
                          f"({problem.ess_meaning}); the weights are unreliable (more or closer baseline samples "
                          f"help).", FitWarning, stacklevel=2)
        return theta, diagnostics

    def _epsilon(self, problem, d: int) -> np.ndarray:
        if isinstance(self.epsilon, str):
            bound = hoeffding_epsilon(problem.value_range(), problem.n_observed, float(self.delta))
            if self.epsilon == "auto":
                bound[np.isin(np.asarray(problem.names, dtype=object), OUTCOME_FEATURES)] = 0.0
            return bound
        given = np.asarray(self.epsilon, dtype=float)
        if given.size not in (1, d):
            raise FitError(f"epsilon: expected one number or one per fitted feature ({d}), got {given.size}.")
        return np.broadcast_to(given, (d,)).copy()


def hoeffding_epsilon(value_range: np.ndarray, n: int, delta: float) -> np.ndarray:
    """Give εᵢ = rangeᵢ √(ln(2/δ) / 2n): |mean − expectation| ≤ εᵢ with probability ≥ 1 − δ per feature."""
    return np.asarray(value_range, dtype=float) * np.sqrt(np.log(2.0 / delta) / (2.0 * n))


def _choice_problem(chosen, chosen_log_weight, options, options_log_weight, groups, names=()) -> ChoiceProblem:
    """Give the choice problem with absent members' features set to 0 (their weight is −inf)."""
    chosen = np.where(np.isfinite(chosen_log_weight)[..., None], np.nan_to_num(chosen), 0.0)
    options = np.where(np.isfinite(options_log_weight)[..., None], np.nan_to_num(options), 0.0)
    return ChoiceProblem(np.ascontiguousarray(chosen), chosen_log_weight, np.ascontiguousarray(options),
                         options_log_weight, np.asarray(groups), tuple(names))


def _single_choice_problem(observed, alternatives, valid, groups, names=()) -> ChoiceProblem:
    """Give the classic conditional problem: each observed window one candidate of its own set."""
    n = len(observed)
    options = np.concatenate([observed[:, None, :], alternatives], axis=1)
    weight = np.concatenate([np.zeros((n, 1)), np.where(valid, 0.0, -np.inf)], axis=1)
    return _choice_problem(observed[:, None, :], np.zeros((n, 1)), options, weight, groups, names)


def _importance(weights, m: int) -> np.ndarray:
    if weights is None:
        return np.full(m, 1.0 / m)
    w = np.asarray(weights, dtype=float)
    if w.shape != (m,) or not np.all(np.isfinite(w)) or np.any(w < 0) or not w.sum() > 0:
        raise FitError(f"importance_weights: expected {m} non-negative finite weights with a positive sum.")
    return w / w.sum()

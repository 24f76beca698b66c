"""Relative-entropy IRL (Boularias, Kober & Peters 2011), model-free, with two kinds of baseline samples.

RE finds the distribution P closest in KL to a baseline Q with |E_P[F] − F̂_E| ≤ ε per
feature. Its dual, maximised here with L-BFGS-B on θ = θ⁺ − θ⁻ (θ± ≥ 0) in log space, is

    g(θ) = θ·F̂_E − log Σ_τ w_τ exp(θ·F(τ)) − Σᵢ εᵢ|θᵢ|,

w_τ = Q(τ)/π(τ) the normalised importance weights of the baseline samples, F the
standardised H-window features and εᵢ = rangeᵢ √(ln(2/δ) / 2n) from Hoeffding's
inequality (n expert windows, confidence 1 − δ per feature), or given as ``epsilon``
(standard deviations). The range stands for the bounds (b − a) of feature i: 'players'
takes its range over the expert and baseline windows; 'sampled', where each observed
shot is one of its own candidates, the root mean square of the candidate sets' ranges
(Hoeffding's bound for independent terms of unequal ranges). At the optimum the reweighted baseline
matches the experts' feature expectation to within ε; with ε = 0 exactly.

* ``alternatives="sampled"`` (default): Q is a uniform policy at the experts' own
  states. Each expert stroke but a serve is one candidate set: the observed window and K
  alternatives drawn from the stated proposal (:mod:`pingpong_irl.irl.alternatives`),
  normalised per state, so g is the mean conditional log-likelihood of the observed
  shots (a conditional logit) plus log(K+1), minus the ε penalty. The proposal is
  uniform over the action space Q ranges over, so the importance weights are uniform.
  Baseline players contribute only states and continuations to the k-NN regression.
* ``alternatives="players"`` (the source study's setting): the baseline players' windows
  are the samples, with one partition function over all of them and uniform importance
  weights.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy.optimize import minimize
from scipy.special import logsumexp
from sklearn.utils.validation import check_is_fitted
from threadpoolctl import threadpool_limits

from ..errors import FitError, FitWarning
from ..features import compute_features
from ..strokes import validate_strokes
from ..windows import window_means, window_members
from .alternatives import AlternativeSampler, landing_error, proposal_for, serves
from .base import IRLEstimator, warn_if_indistinguishable
from .bootstrap import resample_groups
from .data import StrokeData, as_window_matrix, player_list
from .outcomes import check_outcome_model
from .scaling import select_columns

ESS_WARNING = 20.0
"""Effective sample size of the fitted baseline weights ('players') below which a fit is warned about."""
ESS_WARNING_PER_STATE = 1.5
"""Mean effective number of candidates per expert stroke ('sampled') below which a fit is warned about."""


class RelativeEntropyIRL(IRLEstimator):
    """RE: the reward that reweights the baseline samples to the experts' feature expectation.

    ``alternatives`` 'sampled' (K = ``n_alternatives`` proposals per expert stroke, see
    :mod:`pingpong_irl.irl.alternatives`; ``elevation``, ``speed_range``,
    ``elevation_range``, ``topspin`` set the proposal, ``k_neighbors`` the k-NN
    regressions, default √m within [10, 100] over the m strokes they learn from) or
    'players'. ``outcome_model`` says how an alternative's ``won`` and ``lost`` are
    estimated: "knn" (default), the k-NN regression the continuation uses too, or
    "boosting", a gradient-boosted classifier of the outcome, which learns which inputs
    decide it where the k-NN distance weighs all of them alike: it recovers the
    far-sighted experts of ``simulator/paper.toml`` far better but makes the held-out
    likelihood prefer H = 1 for them (:mod:`~pingpong_irl.irl.outcomes`). ``elevation``
    "uniform" (default) or "ballistic" (see the module
    :mod:`~pingpong_irl.irl.alternatives` for when each describes the player's options;
    ``diagnostics_["alternatives"]["flight_model_check"]`` says how well the flight model
    lands the recorded launches on their bounces). With 'sampled', serves
    (``stroke_index`` 0) are left out of the candidate sets and the regressions unless
    ``include_serves``: a serve bounces on the server's half first and is none of the
    proposal's shots. ``epsilon`` (std units; scalar or one per feature) overrides
    Hoeffding's bound at confidence 1 − ``delta``.
    """

    method = "re"
    _needs_baseline = False  # checked per variant: 'players' needs one

    def __init__(self, horizon=3, features=None, alternatives="sampled", n_alternatives=32, epsilon=None,
                 delta=0.05, k_neighbors=None, elevation="uniform", speed_range=None, elevation_range=None,
                 topspin=None, include_serves=False, outcome_model="knn", max_iter=1000, standardise=True,
                 bootstrap=0, n_jobs=None, random_state=None):
        self.horizon = horizon
        self.features = features
        self.alternatives = alternatives
        self.n_alternatives = n_alternatives
        self.epsilon = epsilon
        self.delta = delta
        self.k_neighbors = k_neighbors
        self.elevation = elevation
        self.speed_range = speed_range
        self.elevation_range = elevation_range
        self.topspin = topspin
        self.include_serves = include_serves
        self.outcome_model = outcome_model
        self.max_iter = max_iter
        self.standardise = standardise
        self.bootstrap = bootstrap
        self.n_jobs = n_jobs
        self.random_state = random_state

    def fit(self, strokes, experts, baseline=None):
        self._check_params()
        return super().fit(strokes, experts, baseline)

    def fit_windows(self, expert_windows, baseline_windows, feature_names=None, importance_weights=None,
                    valid=None):
        """Fit on precomputed windows (raw units); give ``self``.

        'players': ``baseline_windows`` (m, d) are the baseline samples, with optional
        ``importance_weights`` (m,). 'sampled': ``baseline_windows`` (n, K, d) are the K
        alternatives of each of the n expert windows, ``valid`` (n, K) which are usable.
        """
        self._check_params()
        self.sampler_ = None  # no strokes: nothing to draw held-out alternatives from
        sampled = self.alternatives == "sampled"
        expert, names = as_window_matrix(expert_windows, feature_names, "expert_windows")
        baseline, _ = as_window_matrix(baseline_windows, names, "baseline_windows", ndim=3 if sampled else 2)
        if sampled and baseline.shape[0] != len(expert):
            raise FitError(f"baseline_windows: {baseline.shape[0]} candidate sets for {len(expert)} expert windows; "
                           f"expected one set of alternatives per expert window.")

        def build(rng):
            scale, keep = self._scale_and_select([expert, baseline], names)
            groups = np.arange(len(expert))
            observed = scale.transform(select_columns(expert, keep))
            samples = scale.transform(select_columns(baseline, keep))
            if sampled:
                mask = np.ones(baseline.shape[:2], dtype=bool) if valid is None else np.asarray(valid, dtype=bool)
                problem = _SampledProblem.of(observed, samples, mask, groups)
            else:
                problem = _PlayersProblem(observed, samples,
                                          _importance(importance_weights, len(baseline)), groups,
                                          len(expert) + np.arange(len(baseline)))
                warn_if_indistinguishable(problem.expert, problem.baseline)
            return problem, scale, {"n_windows": len(expert), "n_baseline": int(np.prod(baseline.shape[:-1]))}

        self._fit_arrays(build)
        return self

    def log_likelihood(self, strokes: pd.DataFrame, players=None, per_stroke: bool = False, random_state=None):
        """Give the mean conditional log-likelihood [nats per stroke] of ``players``' observed shots.

        Each observed shot competes with K alternatives freshly drawn at its state from
        the fitted proposal (outcomes and continuations from the fitted k-NN regressions,
        the continuations the fitted experts' own); ``players`` default to the fitted
        experts. With ``per_stroke`` a Series by stroke is given instead. The same
        ``random_state`` (default: the estimator's) draws the same alternatives for the
        same strokes, so fits with different horizons compare shot by shot.
        """
        check_is_fitted(self, "weights_")
        if self.alternatives != "sampled" or getattr(self, "sampler_", None) is None:
            raise FitError("log_likelihood: defined only for RE fitted on strokes with alternatives='sampled'; "
                           "expected such a fit.")
        table = validate_strokes(strokes)
        names = list(self.feature_names_in_)
        features = compute_features(table, validate=False)
        missing = [n for n in names if n not in features.values.columns]
        if missing:
            raise FitError(f"strokes: feature '{missing[0]}' of the fitted reward is not available; expected a "
                           f"table that supplies every fitted feature.")
        values = features.values[names].to_numpy(dtype=float)
        observed = window_means(values, window_members(table, self.horizon_))
        who = self.experts_ if players is None else player_list(players, "players")
        rows = np.flatnonzero(np.isin(table["hitter"].to_numpy(dtype=object), who)
                              & np.isfinite(observed).all(axis=1) & (bool(self.include_serves) | ~serves(table)))
        if len(rows) == 0:
            raise FitError(f"players: no usable stroke of {', '.join(who)} in the table; expected at least one.")
        rng = np.random.default_rng(self.random_state if random_state is None else random_state)
        alternatives, valid = self.sampler_.windows(table, rows, rng)
        candidates = np.concatenate([observed[rows][:, None, :], alternatives], axis=1)
        usable = np.concatenate([np.ones((len(rows), 1), dtype=bool), valid], axis=1)
        usable &= np.isfinite(candidates).all(axis=-1)
        scores = np.where(usable, np.nan_to_num(candidates) @ self.raw_weights_.to_numpy(), -np.inf)
        ll = scores[:, 0] - logsumexp(scores, axis=1)
        if per_stroke:
            return pd.Series(ll, index=strokes.index[rows], name="log_likelihood")
        return float(ll.mean())

    # --- the method --------------------------------------------------------------------

    def _variant(self) -> str:
        return f"{self.alternatives} alternatives"

    def _check_params(self) -> None:
        if self.alternatives not in ("sampled", "players"):
            raise FitError(f"alternatives: expected 'sampled' or 'players', got {self.alternatives!r}.")
        k = self.n_alternatives
        if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or k < 1:
            raise FitError(f"n_alternatives: expected a whole number ≥ 1, got {k!r}.")
        if self.epsilon is None and not 0.0 < float(self.delta) < 1.0:
            raise FitError(f"delta: expected a confidence level in (0, 1), got {self.delta!r}.")
        if self.elevation not in ("uniform", "ballistic"):
            raise FitError(f"elevation: expected 'uniform' or 'ballistic', got {self.elevation!r}.")
        check_outcome_model(self.outcome_model)
        if self.epsilon is not None and np.any(np.asarray(self.epsilon, dtype=float) < 0):
            raise FitError(f"epsilon: expected non-negative tolerances, got {self.epsilon!r}.")

    def _problem_from_strokes(self, data: StrokeData, rng):
        info = {"n_windows": len(data.expert_rows)}
        if self.alternatives == "players":
            rows = np.concatenate([data.expert_rows, data.baseline_rows])
            scale, keep = self._scale_and_select(data.windows[rows], data.names)
            windows = select_columns(data.windows, keep)
            if len(data.baseline_rows) == 0:
                raise FitError("baseline: no usable baseline strokes; alternatives='players' needs strokes of "
                               "players other than the experts.")
            problem = _PlayersProblem(scale.transform(windows[data.expert_rows]),
                                      scale.transform(windows[data.baseline_rows]),
                                      _importance(None, len(data.baseline_rows)), data.rally[data.expert_rows],
                                      data.rally[data.baseline_rows])
            warn_if_indistinguishable(problem.expert, problem.baseline)
            self.sampler_ = None
            return problem, scale, {**info, "n_baseline": len(data.baseline_rows)}
        serve = np.zeros(len(data.strokes), dtype=bool) if self.include_serves else serves(data.strokes)
        expert_rows = data.expert_rows[~serve[data.expert_rows]]
        baseline_rows = data.baseline_rows[~serve[data.baseline_rows]]
        if len(expert_rows) < 2:
            raise FitError(f"experts: {len(expert_rows)} usable expert strokes besides serves; sampled alternatives "
                           f"need at least two (include_serves=True fits serves too).")
        rows = np.concatenate([expert_rows, baseline_rows])
        scale, keep = self._scale_and_select(data.windows[rows], data.names)
        windows = select_columns(data.windows, keep)
        error, compared = landing_error(data.strokes, rows)
        check = {"median_landing_error_m": error, "landings_compared": compared}
        proposal = proposal_for(data.strokes, rows, self.elevation, self.speed_range, self.elevation_range,
                                self.topspin)
        sampler = AlternativeSampler(proposal, scale.names, data.members.shape[1], self.n_alternatives,
                                     self.k_neighbors, self.outcome_model)
        sampler.fit(data.strokes, select_columns(data.values, keep), data.members, rows,
                    continuation_rows=expert_rows)
        alternatives, valid = sampler.windows(data.strokes, expert_rows, rng)
        valid &= np.isfinite(alternatives).all(axis=-1)
        problem = _SampledProblem.of(scale.transform(windows[expert_rows]), scale.transform(alternatives),
                                     valid, data.rally[expert_rows])
        self.sampler_ = sampler
        return problem, scale, {"n_windows": len(expert_rows), "n_baseline": int(valid.sum()),
                                "alternatives": {**sampler.describe(), "flight_model_check": check},
                                "serves_left_out": int(len(data.expert_rows) - len(expert_rows)),
                                "baseline_strokes_in_regression": len(baseline_rows)}

    def _solve(self, problem, rng):
        observed = problem.observed_mean()
        d = len(observed)
        epsilon = self._epsilon(problem, d)

        def negative_dual(x):
            theta = x[:d] - x[d:]
            log_partition, expected = problem.partition(theta)
            g = observed - expected
            value = -(theta @ observed - log_partition) + epsilon @ (x[:d] + x[d:])
            return value, np.concatenate([-g + epsilon, g + epsilon])

        # Matrix-vector products of this shape run slower on several BLAS threads (measured on 2 cores).
        with threadpool_limits(limits=1, user_api="blas"):
            result = minimize(negative_dual, np.zeros(2 * d), jac=True, method="L-BFGS-B",
                              bounds=[(0.0, None)] * (2 * d),
                              options={"maxiter": int(self.max_iter), "gtol": 1e-9, "ftol": 1e-13})
        theta = result.x[:d] - result.x[d:]
        _, expected = problem.partition(theta)
        smooth = observed - expected
        residual = np.where(theta != 0, smooth - epsilon * np.sign(theta),
                            np.sign(smooth) * np.maximum(np.abs(smooth) - epsilon, 0.0))
        ess, ess_importance = problem.effective_sizes(theta)
        diagnostics = {"solver": "L-BFGS-B", "status": str(result.message), "converged": bool(result.success),
                       "iterations": int(result.nit), "evaluations": int(result.nfev),
                       "objective": float(-result.fun), "dual_value": float(-result.fun),
                       "gradient_norm": float(np.linalg.norm(residual)), "ess": ess,
                       "ess_importance": ess_importance, "epsilon": epsilon.tolist()}
        if isinstance(problem, _SampledProblem):
            diagnostics["log_likelihood"] = problem.log_likelihood(theta)
        if not result.success:
            warnings.warn(f"RE: L-BFGS-B stopped before converging ({result.message}); the weights may be off.",
                          FitWarning, stacklevel=2)
        if not np.any(theta):
            warnings.warn("RE: every weight is 0: the experts' feature means lie within ε of the baseline's, so "
                          "the data show no preference.", FitWarning, stacklevel=2)
        elif ess < problem.ess_floor():
            warnings.warn(f"RE: the fitted reweighting rests on an effective {ess:.2f} samples "
                          f"({problem.ess_meaning}); the weights are unreliable (more or closer baseline samples "
                          f"help).", FitWarning, stacklevel=2)
        return theta, diagnostics

    def _epsilon(self, problem, d: int) -> np.ndarray:
        if self.epsilon is not None:
            given = np.asarray(self.epsilon, dtype=float)
            if given.ndim > 1 or given.size not in (1, d):
                raise FitError(f"epsilon: expected one number or one per fitted feature ({d}), got {given.size}.")
            return np.broadcast_to(given, (d,)).copy()
        return hoeffding_epsilon(problem.value_range(), problem.n_observed, float(self.delta))


def hoeffding_epsilon(value_range: np.ndarray, n: int, delta: float) -> np.ndarray:
    """Give εᵢ = rangeᵢ √(ln(2/δ) / 2n): |mean − expectation| ≤ εᵢ with probability ≥ 1 − δ per feature."""
    return np.asarray(value_range, dtype=float) * np.sqrt(np.log(2.0 / delta) / (2.0 * n))


# --- problems ----------------------------------------------------------------------------

@dataclass(frozen=True)
class _PlayersProblem:
    """Expert windows against baseline windows with one partition function over all of them."""

    expert: np.ndarray
    baseline: np.ndarray
    importance: np.ndarray
    expert_groups: np.ndarray
    baseline_groups: np.ndarray

    @property
    def n_observed(self) -> int:
        return len(self.expert)

    @property
    def n_samples(self) -> int:
        return len(self.baseline)

    def observed_mean(self) -> np.ndarray:
        return self.expert.mean(axis=0)

    def value_range(self) -> np.ndarray:
        """Give each feature's range over the expert and baseline windows (Hoeffding's [a, b])."""
        return (np.maximum(self.expert.max(axis=0), self.baseline.max(axis=0))
                - np.minimum(self.expert.min(axis=0), self.baseline.min(axis=0)))

    def __post_init__(self):
        uniform = bool(np.all(self.importance == self.importance[0]))
        object.__setattr__(self, "_log_importance", None if uniform else np.log(self.importance))

    def _weights(self, theta: np.ndarray) -> tuple[float, np.ndarray]:
        """Give log Σ w exp(θ·F) and the normalised weights w exp(θ·F) of the samples (max-shifted)."""
        scores = self.baseline @ theta
        if self._log_importance is not None:
            scores += self._log_importance
        top = scores.max()
        p = np.exp(scores - top)
        total = p.sum()
        p /= total
        shift = 0.0 if self._log_importance is not None else -np.log(len(scores))
        return float(top + np.log(total) + shift), p

    def partition(self, theta: np.ndarray) -> tuple[float, np.ndarray]:
        """Give log Σ w exp(θ·F) and the reweighted feature expectation."""
        log_z, p = self._weights(theta)
        return log_z, p @ self.baseline

    ess_meaning = "baseline windows under one partition function"

    def ess_floor(self) -> float:
        return min(ESS_WARNING, self.n_samples / 2)

    def effective_sizes(self, theta: np.ndarray) -> tuple[float, float]:
        """Give the ESS of the fitted reweighting and of the importance weights."""
        _, p = self._weights(theta)
        return float(1.0 / np.sum(p * p)), float(1.0 / np.sum(self.importance ** 2))

    def resample(self, rng) -> _PlayersProblem:
        e, b = resample_groups([self.expert_groups, self.baseline_groups], rng)
        weights = self.importance[b] / self.importance[b].sum()
        return _PlayersProblem(self.expert[e], self.baseline[b], weights, self.expert_groups[e],
                               self.baseline_groups[b])


@dataclass(frozen=True)
class _SampledProblem:
    """Candidate sets (n, K+1, d): the observed window first, then its alternatives; one partition per set."""

    candidates: np.ndarray
    valid: np.ndarray
    groups: np.ndarray

    @classmethod
    def of(cls, observed: np.ndarray, alternatives: np.ndarray, valid: np.ndarray, groups) -> _SampledProblem:
        candidates = np.concatenate([observed[:, None, :], alternatives], axis=1)
        mask = np.concatenate([np.ones((len(observed), 1), dtype=bool), valid], axis=1)
        candidates[~mask] = 0.0
        return cls(np.ascontiguousarray(candidates), mask, np.asarray(groups))

    @property
    def n_observed(self) -> int:
        return len(self.candidates)

    @property
    def n_samples(self) -> int:
        return int(self.valid.sum())

    def observed_mean(self) -> np.ndarray:
        return self.candidates[:, 0].mean(axis=0)

    def value_range(self) -> np.ndarray:
        """Give each feature's root-mean-square range over the candidate sets (Hoeffding's (b − a)).

        The observed shot of set i is one of its candidates, so its deviation from the
        model's expectation at that state lies within the set's own range rᵢ; Hoeffding's
        bound for independent terms with ranges rᵢ has √(mean rᵢ²) in place of (b − a).
        """
        valid = self.valid[..., None]
        high = np.where(valid, self.candidates, -np.inf).max(axis=1)
        low = np.where(valid, self.candidates, np.inf).min(axis=1)
        return np.sqrt(np.mean((high - low) ** 2, axis=0))

    def _scores(self, theta: np.ndarray) -> np.ndarray:
        n, k, d = self.candidates.shape
        scores = (self.candidates.reshape(n * k, d) @ theta).reshape(n, k)
        return scores if self.all_valid else np.where(self.valid, scores, -np.inf)

    @property
    def all_valid(self) -> bool:
        return bool(self.valid.all())

    def _probabilities(self, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Give each set's log Σ_c exp(θ·F_c) and the candidates' probabilities (max-shifted, in log space)."""
        scores = self._scores(theta)
        top = scores.max(axis=1, keepdims=True)
        p = np.exp(scores - top)
        total = p.sum(axis=1, keepdims=True)
        p /= total
        return (top + np.log(total))[:, 0], p

    def partition(self, theta: np.ndarray) -> tuple[float, np.ndarray]:
        """Give the mean over sets of log Σ_c (1/m) exp(θ·F_c) and the mean reweighted feature expectation."""
        n, k, d = self.candidates.shape
        log_z, p = self._probabilities(theta)
        expected = p.reshape(n * k) @ self.candidates.reshape(n * k, d) / n
        return float(np.mean(log_z) - self.mean_log_size), expected

    @property
    def mean_log_size(self) -> float:
        return float(np.mean(np.log(self.valid.sum(axis=1))))

    def log_likelihood(self, theta: np.ndarray) -> float:
        """Give the mean conditional log-likelihood of the observed candidates [nats per stroke]."""
        scores = self._scores(theta)
        return float(np.mean(scores[:, 0] - logsumexp(scores, axis=1)))

    ess_meaning = "candidates per expert stroke, on average"

    def ess_floor(self) -> float:
        return ESS_WARNING_PER_STATE

    def effective_sizes(self, theta: np.ndarray) -> tuple[float, float]:
        """Give the mean per-set ESS of the fitted candidate weights and the mean number of candidates."""
        _, p = self._probabilities(theta)
        return float(np.mean(1.0 / np.sum(p * p, axis=1))), float(self.valid.sum(axis=1).mean())

    def resample(self, rng) -> _SampledProblem:
        (rows,) = resample_groups([self.groups], rng)
        return _SampledProblem(self.candidates[rows], self.valid[rows], self.groups[rows])


def _importance(weights, m: int) -> np.ndarray:
    if weights is None:
        return np.full(m, 1.0 / m)
    w = np.asarray(weights, dtype=float)
    if w.shape != (m,) or not np.all(np.isfinite(w)) or np.any(w < 0) or not w.sum() > 0:
        raise FitError(f"importance_weights: expected {m} non-negative finite weights with a positive sum.")
    return w / w.sum()

"""The two objectives relative-entropy IRL maximises, over standardised features.

* :class:`PlayersProblem`: the experts' windows against one baseline sample set (the source
  study's setting): value θ·F̂_E − log Σ_τ w_τ exp(θ·F(τ)).
* :class:`ChoiceProblem`: one choice set per expert stroke (:mod:`.choice_sets`): the mean
  over strokes of log Σ_chosen e^{θ·F + a} − log Σ_options e^{θ·F + b}, the conditional
  log-likelihood of what was recorded.

Both give ``objective(θ)`` (value and gradient), the feature ranges Hoeffding's ε needs, the
effective sample size of the fitted weights and a resample by rallies for the bootstrap.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.special import logsumexp

from .bootstrap import resample_groups

ESS_WARNING = 20.0
"""Effective sample size of the fitted baseline weights ('players') below which a fit is warned about."""
ESS_WARNING_PER_STATE = 1.5
"""Mean effective number of options per expert stroke ('sampled') below which a fit is warned about."""


@dataclass(frozen=True)
class PlayersProblem:
    """Expert windows against baseline windows with one partition function over all of them."""

    expert: np.ndarray
    baseline: np.ndarray
    importance: np.ndarray
    expert_groups: np.ndarray
    baseline_groups: np.ndarray
    names: tuple[str, ...] = ()

    ess_meaning = "baseline windows under one partition function"

    @property
    def n_observed(self) -> int:
        return len(self.expert)

    def objective(self, theta: np.ndarray) -> tuple[float, np.ndarray]:
        """Give θ·F̂_E − log Σ w exp(θ·F) and its gradient F̂_E − E_θ[F]."""
        log_z, p = self._weights(theta)
        observed = self.expert.mean(axis=0)
        return float(theta @ observed - log_z), observed - p @ self.baseline

    def value_range(self) -> np.ndarray:
        """Give each feature's range over the expert and baseline windows (Hoeffding's [a, b])."""
        return (np.maximum(self.expert.max(axis=0), self.baseline.max(axis=0))
                - np.minimum(self.expert.min(axis=0), self.baseline.min(axis=0)))

    def _weights(self, theta: np.ndarray) -> tuple[float, np.ndarray]:
        """Give log Σ w exp(θ·F) and the normalised weights w exp(θ·F) of the samples (in log space)."""
        scores = self.baseline @ theta + np.log(self.importance)
        log_z = logsumexp(scores)
        return float(log_z), np.exp(scores - log_z)

    def ess_floor(self) -> float:
        return min(ESS_WARNING, len(self.baseline) / 2)

    def effective_sizes(self, theta: np.ndarray) -> tuple[float, float]:
        """Give the ESS of the fitted reweighting and of the importance weights."""
        _, p = self._weights(theta)
        return float(1.0 / np.sum(p * p)), float(1.0 / np.sum(self.importance ** 2))

    def resample(self, rng) -> PlayersProblem:
        e, b = resample_groups([self.expert_groups, self.baseline_groups], rng)
        weights = self.importance[b] / self.importance[b].sum()
        return PlayersProblem(self.expert[e], self.baseline[b], weights, self.expert_groups[e],
                              self.baseline_groups[b], self.names)


@dataclass(frozen=True)
class ChoiceProblem:
    """Choice sets: (n, M, d) chosen and (n, C, d) options with log weights (−inf: absent), rally groups."""

    chosen: np.ndarray
    chosen_log_weight: np.ndarray
    options: np.ndarray
    options_log_weight: np.ndarray
    groups: np.ndarray
    names: tuple[str, ...] = ()

    ess_meaning = "options per expert stroke, on average"

    @property
    def n_observed(self) -> int:
        return len(self.chosen)

    def objective(self, theta: np.ndarray) -> tuple[float, np.ndarray]:
        """Give the mean conditional log-likelihood (up to constants of θ) and its gradient E_chosen − E_options."""
        top_c, p_c = set_softmax(self.chosen, self.chosen_log_weight, theta)
        top_o, p_o = set_softmax(self.options, self.options_log_weight, theta)
        gradient = (np.einsum("nm,nmd->d", p_c, self.chosen) - np.einsum("nm,nmd->d", p_o, self.options)) / len(p_c)
        return float(np.mean(top_c - top_o)), gradient

    def per_set(self, theta: np.ndarray) -> np.ndarray:
        """Give each set's log-likelihood [nats]: log Σ_chosen e^{θ·F + a} − log Σ_options e^{θ·F + b}."""
        return (logsumexp(self.chosen @ theta + self.chosen_log_weight, axis=1)
                - logsumexp(self.options @ theta + self.options_log_weight, axis=1))

    def value_range(self) -> np.ndarray:
        """Give each feature's root-mean-square range over the option sets (Hoeffding's (b − a) for unequal ranges)."""
        valid = np.isfinite(self.options_log_weight)[..., None]
        high = np.where(valid, self.options, -np.inf).max(axis=1)
        low = np.where(valid, self.options, np.inf).min(axis=1)
        return np.sqrt(np.mean((high - low) ** 2, axis=0))

    def ess_floor(self) -> float:
        return ESS_WARNING_PER_STATE

    def effective_sizes(self, theta: np.ndarray) -> tuple[float, float]:
        """Give the mean per-set ESS of the fitted option weights and of the importance weights alone."""
        _, p = set_softmax(self.options, self.options_log_weight, theta)
        _, q = set_softmax(self.options, self.options_log_weight, np.zeros_like(theta))
        return float(np.mean(1.0 / np.sum(p * p, axis=1))), float(np.mean(1.0 / np.sum(q * q, axis=1)))

    def resample(self, rng) -> ChoiceProblem:
        (rows,) = resample_groups([self.groups], rng)
        return ChoiceProblem(self.chosen[rows], self.chosen_log_weight[rows], self.options[rows],
                             self.options_log_weight[rows], self.groups[rows], self.names)


def set_softmax(values: np.ndarray, log_weight: np.ndarray, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Give each set's log Σ e^{θ·F + w} and the normalised weights, max-shifted (absent members weigh 0)."""
    n, m, d = values.shape
    scores = (values.reshape(n * m, d) @ theta).reshape(n, m) + log_weight
    top = scores.max(axis=1, keepdims=True)
    p = np.exp(scores - top)
    total = p.sum(axis=1, keepdims=True)
    p /= total
    return (top + np.log(total))[:, 0], p

"""The Chinese-restaurant-process prior over partitions of players, and its concentration α.

Player m joins an existing cluster k with probability n_k/(α + m − 1) and opens a new
one with α/(α + m − 1). The number of clusters K of n players then has the known law
P(K = k) = |s(n, k)| α^k Γ(α)/Γ(α + n), with |s(n, k)| the unsigned Stirling numbers of
the first kind, and mean E[K] = Σᵢ α/(α + i − 1). α is fixed or sampled under a
Gamma(shape, rate) prior by the auxiliary-variable update of Escobar & West (1995).
"""

from __future__ import annotations

import numpy as np
from scipy.special import gammaln, logsumexp


def crp_log_prior(counts, alpha: float) -> float:
    """Give log P(partition) under the CRP with concentration α, for clusters of sizes ``counts``."""
    counts = np.asarray([c for c in counts if c > 0], dtype=float)
    n = counts.sum()
    return float(len(counts) * np.log(alpha) + gammaln(counts).sum() + gammaln(alpha) - gammaln(alpha + n))


def expected_clusters(n: int, alpha: float) -> float:
    """Give E[K] = Σᵢ α/(α + i − 1), i = 1 … n, under the CRP."""
    return float(np.sum(alpha / (alpha + np.arange(int(n)))))


def cluster_count_distribution(n: int, alpha: float) -> np.ndarray:
    """Give P(K = k) for k = 0 … n under the CRP with n players (exact, in log space).

    log |s(n, k)| by the recurrence |s(m+1, k)| = m |s(m, k)| + |s(m, k−1)|.
    """
    n = int(n)
    log_s = np.full(n + 1, -np.inf)
    log_s[0] = 0.0  # |s(0, 0)| = 1
    for m in range(n):  # a loop over players, building row m + 1 from row m
        shifted = np.concatenate([[-np.inf], log_s[:-1]])
        times_m = log_s + np.log(m) if m > 0 else np.full(n + 1, -np.inf)
        log_s = np.logaddexp(times_m, shifted)
    k = np.arange(n + 1)
    with np.errstate(divide="ignore"):
        log_p = log_s + k * np.log(alpha) + gammaln(alpha) - gammaln(alpha + n)
    return np.exp(log_p - logsumexp(log_p))


def sample_alpha(alpha: float, n_clusters: int, n: int, shape: float, rate: float,
                 rng: np.random.Generator) -> float:
    """Draw α given K clusters of n players under a Gamma(shape, rate) prior (Escobar & West 1995, §6).

    With η ~ Beta(α + 1, n), α is drawn from the two-part Gamma mixture with odds
    (shape + K − 1) / (n (rate − log η)).
    """
    eta = rng.beta(alpha + 1.0, n)
    b = rate - np.log(eta)
    odds = (shape + n_clusters - 1.0) / (n * b)
    a = shape + n_clusters if rng.random() < odds / (1.0 + odds) else shape + n_clusters - 1.0
    return float(rng.gamma(a, 1.0 / b))

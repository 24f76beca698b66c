"""EM over a finite mixture of RE rewards: the multiple-intention baseline with K fixed or chosen.

The model of DPM-IRL with the Dirichlet process replaced by K fixed mixture weights πₖ
(as in the multiple-intention IRL of Babeş-Vroman et al. 2011 and Sigma-GIRL, Ramponi
et al. 2020): player i's shots come from one of K rewards, P(i) = Σₖ πₖ exp Lᵢ(θₖ),
with the same (coarsened) conditional likelihood and N(0, σ²I) prior on each θₖ. EM
alternates responsibilities rᵢₖ ∝ πₖ exp Lᵢ(θₖ) with weighted MAP fits of each θₖ
(L-BFGS), from ``n_init`` k-means starts on the players' own modes (projected as the
DP-GMM projects them, onto the directions that stand above estimation noise); the best
run wins.

K is ``n_clusters``, or chosen in 1 … ``max_clusters`` by ``criterion``: "bic"
(−2 log-likelihood + (K d + K − 1) log n, n the effective number of shots), whose
Schwarz weights exp(−BIC/2) are reported as the P(K) of the result, or "heldout": fit
on half of each player's rallies, score the mixture likelihood of the other half
(P(K) is then a point mass). Cluster rewards carry intervals from the Laplace
approximation N(θ̂ₖ, Hₖ⁻¹) of each cluster's weighted posterior.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from scipy.special import logsumexp
from sklearn.cluster import KMeans
from threadpoolctl import threadpool_limits

from ..errors import FitError
from ..parameters import float_dtype, positive, positive_or_none
from .base import ClusterEstimator
from .dpgmm import DPGMMClustering
from .likelihood import PlayerLikelihood, laplace_proposals, laplace_samples
from .result import ClusterResult, canonical_labels, weights_table

CRITERIA = ("bic", "heldout")


class EMIRL(ClusterEstimator):
    """EM mixture of RE rewards over players' candidate sets (see the module docstring)."""

    _parameter_constraints = {
        "n_clusters": ("int or None", 1, None), "max_clusters": ("int", 1, None), "criterion": ("choice", CRITERIA),
        "prior_scale": positive, "coarsening": positive_or_none, "n_init": ("int", 1, None),
        "max_iter": ("int", 1, None), "tol": ("float", 0.0, None), "n_samples": ("int", 1, None),
        "dtype": float_dtype,
    }

    def __init__(self, *, n_clusters=None, max_clusters=6, criterion="bic", prior_scale=1.0, coarsening=100.0,
                 n_init=3, max_iter=100, tol=1e-3, n_samples=1000, dtype="float32", random_state=None):
        self.n_clusters = n_clusters
        self.max_clusters = max_clusters
        self.criterion = criterion
        self.prior_scale = prior_scale
        self.coarsening = coarsening
        self.n_init = n_init
        self.max_iter = max_iter
        self.tol = tol
        self.n_samples = n_samples
        self.dtype = dtype
        self.random_state = random_state

    def fit(self, sets, players=None):
        """Fit the mixture to ``players`` (default: all in ``sets``); give ``self``."""
        self._check_parameters()
        rng = np.random.default_rng(self.random_state)
        with threadpool_limits(limits=1, user_api="blas"):
            lik = PlayerLikelihood(sets, players, dtype=np.dtype(self.dtype), coarsening=self.coarsening)
            p = lik.n_players
            if p < 2:
                raise FitError(f"players: {p} player(s) with candidate sets; clustering needs two.")
            choices = ([int(self.n_clusters)] if self.n_clusters is not None
                       else list(range(1, min(int(self.max_clusters), p) + 1)))
            if min(choices) < 1 or max(choices) > p:
                raise FitError(f"n_clusters: expected 1 … {p} (the number of players), got {self.n_clusters!r}.")
            scores = {}
            if self.criterion == "heldout" and len(choices) > 1:
                train, test = _halves(sets, lik.players)
                lik_train = PlayerLikelihood(train, lik.players, np.dtype(self.dtype), self.coarsening)
                lik_test = PlayerLikelihood(test, lik.players, np.dtype(self.dtype), self.coarsening)
                for k in choices:
                    theta, pi, _, _ = self._best_run(lik_train, k, rng)
                    scores[k] = float(logsumexp(np.log(pi) + lik_test.evaluate(theta), axis=1).sum())
                chosen = max(scores, key=scores.get)
                k_post = {k: float(k == chosen) for k in choices}
            fits = {}
            for k in (choices if self.criterion == "bic" or len(choices) == 1 else [chosen]):
                fits[k] = self._best_run(lik, k, rng)
                if self.criterion == "bic":
                    n_eff = float(lik.power @ lik.counts)
                    scores[k] = -2.0 * fits[k][3] + (k * lik.d + k - 1) * np.log(n_eff)
            if self.criterion == "bic":
                chosen = min(scores, key=scores.get)
                values = np.array([-0.5 * scores[k] for k in choices])
                k_post = dict(zip(choices, np.exp(values - logsumexp(values)), strict=True))
            elif len(choices) == 1:
                chosen, k_post = choices[0], {choices[0]: 1.0}
            theta, pi, resp, total = fits[chosen]
            return self._keep(self._result(lik, sets, theta, pi, resp, total, k_post, scores, rng))

    def _best_run(self, lik: PlayerLikelihood, k: int, rng):
        """Give (θ (k, d), π, responsibilities (P, k), log-likelihood) of the best of ``n_init`` EM runs."""
        if getattr(self, "_modes_of", None) is not lik:
            modes, chol = laplace_proposals(lik, self.prior_scale)
            noise = np.mean([np.linalg.inv(c @ c.T) for c in chol], axis=0)
            self._start_space = (modes - modes.mean(axis=0)) @ DPGMMClustering(reduce="noise-adjusted")._projection(
                modes, noise)
            self._modes_of = lik
        modes = self._start_space
        best = None
        for _ in range(int(self.n_init)):  # a loop over restarts
            seed = int(rng.integers(2**31))
            start = KMeans(k, n_init=1, random_state=seed).fit_predict(modes) if k > 1 else np.zeros(len(modes), int)
            run = self._em(lik, np.eye(k)[start])
            if best is None or run[3] > best[3]:
                best = run
        return best

    def _em(self, lik: PlayerLikelihood, resp: np.ndarray):
        k = resp.shape[1]
        theta = np.zeros((k, lik.d))
        previous = -np.inf
        for _ in range(int(self.max_iter)):  # EM iterations
            pi = (resp.sum(axis=0) + 1e-9) / (resp.sum() + k * 1e-9)
            theta = np.stack([lik.fit_map(resp[:, j], self.prior_scale, start=theta[j]) for j in range(k)])
            log_r = np.log(pi) + lik.evaluate(theta)
            norm = logsumexp(log_r, axis=1, keepdims=True)
            resp = np.exp(log_r - norm)
            total = float(norm.sum())
            if abs(total - previous) < float(self.tol):
                break
            previous = total
        return theta, pi, resp, total

    def _result(self, lik, sets, theta, pi, resp, total, k_post, scores, rng) -> ClusterResult:
        hard = resp.argmax(axis=1)
        labels = canonical_labels(hard)
        order = [int(hard[np.flatnonzero(labels == j)[0]]) for j in range(labels.max() + 1)]
        theta = theta[order]
        samples = np.stack([laplace_samples(lik, resp[:, k], self.prior_scale, int(self.n_samples), rng, theta[j])
                            for j, k in enumerate(order)], axis=1)
        players = list(lik.players)
        co = resp @ resp.T
        np.fill_diagonal(co, 1.0)
        p = lik.n_players
        k_series = pd.Series(np.zeros(p), index=pd.Index(np.arange(1, p + 1), name="n_clusters"), name="probability")
        for k, v in k_post.items():
            k_series[k] = v
        diagnostics = {"criterion": self.criterion, "scores": {str(k): float(v) for k, v in scores.items()},
                       "log_likelihood": total, "mixture_weights": pi[order].tolist(), "n_sets": int(lik.n_sets),
                       "warnings": []}
        membership = _Membership(theta, pi[order], np.dtype(self.dtype), self.coarsening)
        return ClusterResult("em", pd.Series(labels, index=pd.Index(players, name="player"), name="cluster"),
                             pd.DataFrame(co, index=players, columns=players), k_series,
                             weights_table(samples, sets.scale.loc[list(lik.names)]), diagnostics,
                             self.get_params(deep=False), membership)


class _Membership:
    """New players' responsibilities πₖ exp Lᵢ(θₖ), normalised (and 0 for ``new``)."""

    def __init__(self, theta, pi, dtype, coarsening):
        self.theta, self.pi, self.dtype, self.coarsening = theta, pi, dtype, coarsening

    def __call__(self, sets) -> pd.DataFrame:
        lik = PlayerLikelihood(sets, dtype=self.dtype, coarsening=self.coarsening)
        log_r = np.log(self.pi) + lik.evaluate(self.theta)
        r = np.exp(log_r - logsumexp(log_r, axis=1, keepdims=True))
        frame = pd.DataFrame(r, index=pd.Index(lik.players, name="player"), columns=list(range(len(self.pi))))
        frame["new"] = 0.0
        return frame


def _halves(sets, players):
    """Give (train, test) candidate sets: each player's rallies split in two by the parity of their order."""
    codes = np.zeros(len(sets.player), dtype=np.int64)
    for player in players:  # a loop over players
        rows = sets.player == player
        _, codes[rows] = np.unique(sets.rally[rows], return_inverse=True)
    return sets.subset(codes % 2 == 0), sets.subset(codes % 2 == 1)

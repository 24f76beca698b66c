"""The fast path: a Dirichlet-process Gaussian mixture over one vector per player.

Each player is summarised by one vector and the covariance of its estimation noise
(``representation``):

* "features" (default): its mean observed features, noise their covariance / n;
* "weights": its reward fitted on its own candidate sets, the posterior mode
  of the conditional RE likelihood under the N(0, σ²I) prior (RE's dual with the
  Gaussian prior in place of the ε box), noise the inverse Hessian there;
* "re": :class:`~pingpong_irl.irl.RelativeEntropyIRL` fitted on its own sets (Hoeffding
  ε), noise the diagonal of its bootstrap interval widths.

Measured on four simulated style scenarios (``docs/clustering.md``), per-player weights
at 100–400 shots are too noisy for the mixture in any projection tried, while mean
features projected onto 3 noise-adjusted components recover every scenario's styles:
hence the defaults.

scikit-learn's :class:`~sklearn.mixture.BayesianGaussianMixture` with a Dirichlet-process
prior then groups the vectors. A few dozen players in 20 dimensions is too little for
it: over the raw vectors it places components on noise (measured in
``docs/clustering.md``). ``reduce="noise-adjusted"`` (default) projects the vectors onto
the directions in which the players differ most relative to their own estimation noise
(the generalised eigenvectors of the between-player covariance against the mean noise
covariance, the maximum noise fraction transform of Green et al. 1988), keeping
``n_components`` of them (default 3; "auto": those whose ratio exceeds the Marchenko–Pastur edge
(1 + √(d/P))² of pure noise); "pca" uses plain principal components, None the raw
vectors. ``noise_prior`` gives every component a covariance prior of unit noise in that
space with ``prior_strength`` × P pseudo-observations (no cluster narrower than the noise).

A cluster's reward is reported as in the other methods: the Laplace approximation of
the posterior of one reward shared by its players under the (coarsened) conditional
likelihood (``prior_scale``, ``coarsening``).
"""

from __future__ import annotations

import warnings

import numpy as np
import pandas as pd
from scipy.linalg import eigh
from sklearn.mixture import BayesianGaussianMixture
from threadpoolctl import threadpool_limits

from ..errors import FitError
from ..irl import RelativeEntropyIRL
from ..parameters import positive, positive_or_none
from .base import ClusterEstimator
from .likelihood import PlayerLikelihood, laplace_proposals, laplace_samples
from .result import ClusterResult, canonical_labels, weights_table

REPRESENTATIONS = ("weights", "re", "features")
REDUCTIONS = ("noise-adjusted", "pca", None)
COVARIANCE_TYPES = ("spherical", "diag", "tied", "full")


def _components_rule(value) -> str | None:
    whole = isinstance(value, int) and not isinstance(value, bool) and value >= 1
    return None if value is None or value == "auto" or whole else "a whole number ≥ 1, 'auto' or None"


def player_vectors(sets, players, representation: str = "weights", prior_scale: float = 1.0, bootstrap: int = 20,
                   random_state=None) -> tuple[np.ndarray, np.ndarray]:
    """Give (P, d) per-player vectors and the (d, d) mean covariance of their estimation noise."""
    if representation not in REPRESENTATIONS:
        raise FitError(f"representation: expected one of {', '.join(REPRESENTATIONS)}, got {representation!r}.")
    missing = [p for p in players if not (sets.player == p).any()]
    if missing:
        raise FitError(f"players: '{missing[0]}' has no candidate sets; expected sets for every clustered player.")
    d = sets.candidates.shape[2]
    if representation == "weights":
        lik = PlayerLikelihood(sets, players)
        with threadpool_limits(limits=1, user_api="blas"):
            modes, chol = laplace_proposals(lik, prior_scale)
        return modes, np.mean([np.linalg.inv(c @ c.T) for c in chol], axis=0)
    if representation == "features":
        observed = [sets.candidates[sets.player == p, 0] for p in players]
        return (np.stack([o.mean(axis=0) for o in observed]),
                np.mean([np.cov(o, rowvar=False) / max(len(o), 1) for o in observed], axis=0))
    generic = [f"f{j}" for j in range(d)]  # not the feature names: the cells are centred later, in raw units
    vectors, spreads = np.zeros((len(players), d)), np.zeros((len(players), d))
    rng = np.random.default_rng(random_state)
    for i, player in enumerate(players):  # a loop over players: one fit each
        rows = sets.player == player
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # per-player fits on few shots warn about ESS; the spread shows it
            fit = RelativeEntropyIRL(horizon=1, standardise=False, bootstrap=int(bootstrap),
                                     random_state=int(rng.integers(2**31))).fit_windows(
                sets.candidates[rows, 0], sets.candidates[rows, 1:], feature_names=generic, valid=sets.valid[rows, 1:])
        vectors[i] = fit.weights_.reindex(generic, fill_value=0.0).to_numpy()
        if fit.ci_ is not None:
            ci = fit.ci_.reindex(generic, fill_value=0.0)
            spreads[i] = (ci["high"] - ci["low"]).to_numpy() / 3.92
    return vectors, np.diag(np.maximum(np.mean(spreads ** 2, axis=0), 1e-12))


class DPGMMClustering(ClusterEstimator):
    """DP-GMM over per-player vectors (see the module docstring)."""

    _parameter_constraints = {
        "representation": ("choice", REPRESENTATIONS), "reduce": ("choice", REDUCTIONS),
        "n_components": _components_rule, "covariance_type": ("choice", COVARIANCE_TYPES),
        "noise_prior": ("bool",), "prior_strength": positive, "max_clusters": ("int", 1, None),
        "weight_concentration_prior": positive, "bootstrap": ("int", 0, None), "n_init": ("int", 1, None),
        "prior_scale": positive, "coarsening": positive_or_none,
    }

    def __init__(self, *, representation="features", reduce="noise-adjusted", n_components=3,
                 covariance_type="spherical", noise_prior=False, prior_strength=1.0, max_clusters=10,
                 weight_concentration_prior=1.0, bootstrap=20, n_init=5, prior_scale=1.0, coarsening=100.0,
                 random_state=None):
        self.representation = representation
        self.reduce = reduce
        self.n_components = n_components
        self.covariance_type = covariance_type
        self.noise_prior = noise_prior
        self.prior_strength = prior_strength
        self.max_clusters = max_clusters
        self.weight_concentration_prior = weight_concentration_prior
        self.bootstrap = bootstrap
        self.n_init = n_init
        self.prior_scale = prior_scale
        self.coarsening = coarsening
        self.random_state = random_state

    def fit(self, sets, players=None):
        """Group ``players`` (default: all in ``sets``) by their vectors; give ``self``."""
        self._check_parameters()
        players = list(sets.players if players is None else players)
        if len(players) < 2:
            raise FitError(f"players: {len(players)} player(s); clustering needs two.")
        rng = np.random.default_rng(self.random_state)
        vectors, noise = player_vectors(sets, players, self.representation, self.prior_scale, self.bootstrap,
                                        int(rng.integers(2**31)))
        self.centre_, self.projection_ = vectors.mean(axis=0), self._projection(vectors, noise)
        x = (vectors - self.centre_) @ self.projection_
        k = min(int(self.max_clusters), len(players))
        params = {"weight_concentration_prior_type": "dirichlet_process",
                  "weight_concentration_prior": float(self.weight_concentration_prior), "n_components": k,
                  "covariance_type": self.covariance_type, "n_init": int(self.n_init), "max_iter": 2000,
                  "random_state": int(rng.integers(2**31))}
        if self.noise_prior:
            params["degrees_of_freedom_prior"] = x.shape[1] + float(self.prior_strength) * len(players)
            params["covariance_prior"] = _unit(self.covariance_type, x.shape[1])
        mixture = BayesianGaussianMixture(**params).fit(x)
        proba = mixture.predict_proba(x)
        hard = proba.argmax(axis=1)
        labels = canonical_labels(hard)
        order = [int(hard[np.flatnonzero(labels == j)[0]]) for j in range(labels.max() + 1)]
        lik = PlayerLikelihood(sets, players, dtype=np.float32, coarsening=self.coarsening)
        with threadpool_limits(limits=1, user_api="blas"):
            samples = np.stack([laplace_samples(lik, (labels == j).astype(float), self.prior_scale, 1000, rng)
                                for j in range(len(order))], axis=1)
        co = proba @ proba.T
        np.fill_diagonal(co, 1.0)
        p = len(players)
        k_post = pd.Series(np.zeros(p), index=pd.Index(np.arange(1, p + 1), name="n_clusters"), name="probability")
        k_post[int(labels.max()) + 1] = 1.0
        diagnostics = {"representation": self.representation, "reduce": self.reduce, "dimensions": int(x.shape[1]),
                       "noise_ratios": getattr(self, "ratios_", None),
                       "mixture_weights": mixture.weights_[order].tolist(), "converged": bool(mixture.converged_),
                       "k_posterior_note": "a variational fit gives no posterior over K: the number of occupied "
                                           "components, with probability 1", "warnings": []}
        self.vectors_ = pd.DataFrame(vectors, index=players, columns=list(sets.names))
        self.mixture_ = mixture
        return self._keep(ClusterResult(
            "dpgmm", pd.Series(labels, index=pd.Index(players, name="player"), name="cluster"),
            pd.DataFrame(co, index=players, columns=players), k_post, weights_table(samples, sets.scale),
            diagnostics, self.get_params(deep=False), _Membership(self, order)))

    def _projection(self, vectors: np.ndarray, noise: np.ndarray) -> np.ndarray:
        """Give the (d, k) projection of the centred vectors the mixture is fitted on."""
        p, d = vectors.shape
        if self.reduce is None:
            self.ratios_ = None
            return np.eye(d)
        between = np.cov(vectors, rowvar=False)
        if self.reduce == "pca":
            ratios, directions = eigh(between)
        else:
            ratios, directions = eigh(between, noise + 1e-9 * np.trace(noise) / d * np.eye(d))
        ratios, directions = ratios[::-1], directions[:, ::-1]
        self.ratios_ = ratios.tolist()
        if self.n_components is None:
            k = d
        elif self.n_components == "auto":
            edge = (1.0 + np.sqrt(d / p)) ** 2 * (1.0 if self.reduce == "noise-adjusted" else np.trace(noise) / d)
            k = int((ratios > edge).sum())
        else:
            k = int(self.n_components)
        return directions[:, :int(np.clip(k, 1, min(d, p - 1)))]


def _unit(covariance_type: str, dims: int):
    """Give BayesianGaussianMixture's covariance prior of unit noise for ``covariance_type``."""
    return {"full": np.eye(dims), "tied": np.eye(dims), "diag": np.ones(dims), "spherical": 1.0}[covariance_type]


class _Membership:
    """New players' component probabilities, mapped to the fitted clusters (``new``: other components)."""

    def __init__(self, model: DPGMMClustering, order):
        self.model, self.order = model, order

    def __call__(self, sets) -> pd.DataFrame:
        m = self.model
        players = list(sets.players)
        vectors, _ = player_vectors(sets, players, m.representation, m.prior_scale, 0)
        proba = m.mixture_.predict_proba((vectors - m.centre_) @ m.projection_)
        out = pd.DataFrame(proba[:, self.order], index=pd.Index(players, name="player"),
                           columns=list(range(len(self.order))))
        out["new"] = 1.0 - out.sum(axis=1)
        return out

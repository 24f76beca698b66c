"""DPM-IRL: Dirichlet-process mixture of RE rewards over players, after Choi & Kim (2012).

A Chinese-restaurant-process prior over partitions of the players, one reward θₖ per
cluster under a N(0, σ²I) prior (per std of the candidate sets' shared scale), and the
conditional RE likelihood of every player's shots, each against its candidate set
(:mod:`pingpong_irl.cluster.likelihood`). Posterior samples come from
:mod:`pingpong_irl.cluster.sampler` (Gibbs by Neal's algorithm 8, birth–death moves,
MALA), ``n_chains`` chains in parallel with joblib, each from its own seed.

The result's partition is the kept sample of highest log posterior (the MAP sample);
other samples' clusters are matched to its clusters by the largest overlap
(Hungarian assignment, :func:`scipy.optimize.linear_sum_assignment`), which gives each
MAP cluster's reward samples (a cluster merged away in a sample takes the reward of the
sample's cluster holding most of its players) and the transfer of new players.
"""

from __future__ import annotations

import sys
import warnings

import numpy as np
import pandas as pd
from joblib import delayed
from scipy.optimize import linear_sum_assignment
from scipy.special import logsumexp
from threadpoolctl import threadpool_limits

from ..errors import FitError, FitWarning, ParameterError
from ..parallel import runner
from ..parameters import float_dtype, positive, positive_or_none
from .base import ClusterEstimator
from .crp import cluster_count_distribution
from .likelihood import PlayerLikelihood, laplace_proposals
from .metrics import split_rhat
from .result import ClusterResult, canonical_labels, coassignment_matrix, weights_table
from .sampler import SamplerSettings, run_chain

RHAT_WARNING = 1.1
"""Split-R̂ above which the chains are reported as not having converged."""


def _gamma_prior_rule(value) -> str | None:
    try:
        ok = value is None or (len(value) == 2 and all(positive(float(v)) is None for v in value))
    except (TypeError, ValueError):
        ok = False
    return None if ok else "None or (shape, rate) of a Gamma prior, both positive"


def _progress_rule(value) -> str | None:
    return None if value is None or isinstance(value, bool) else "True, False or None"


class DPMIRL(ClusterEstimator):
    """DPM-IRL over players' candidate sets (see the module docstring).

    ``alpha`` is the CRP concentration, fixed, or the start of its chain when
    ``alpha_prior`` = (shape, rate) of a Gamma prior is given. ``prior_scale`` σ of the
    rewards' prior; ``coarsening`` a tempers each player's likelihood by a/(a + nᵢ)
    (:class:`~pingpong_irl.cluster.PlayerLikelihood`; None: the exact posterior);
    ``n_auxiliary`` m of algorithm 8; ``n_sweeps`` per chain of which ``burn_in``
    (default half) are discarded, every ``thin``-th kept; ``step_size`` the initial MALA
    scale ε; ``birth_death`` the data-driven birth–death moves; ``split_merge`` the number of
    split-merge proposals per sweep (0: none); ``dtype`` of the
    candidate products ("float32" or "float64"); ``progress`` a tqdm bar per chain
    (None: when stderr is a terminal).
    """

    _parameter_constraints = {
        "alpha": positive, "alpha_prior": _gamma_prior_rule, "prior_scale": positive, "coarsening": positive_or_none,
        "n_auxiliary": ("int", 1, None), "n_sweeps": ("int", 2, None), "burn_in": ("int or None", 0, None),
        "thin": ("int", 1, None), "n_chains": ("int", 1, None), "step_size": positive, "birth_death": ("bool",),
        "split_merge": ("int", 0, None),
        "dtype": float_dtype, "n_jobs": ("int or None", None, None), "progress": _progress_rule,
    }

    def __init__(self, *, alpha=1.0, alpha_prior=None, prior_scale=1.0, coarsening=100.0, n_auxiliary=2, n_sweeps=1000,
                 burn_in=None, thin=1, n_chains=2, step_size=1.0, birth_death=True, split_merge=3, dtype="float32",
                 n_jobs=None, progress=None, random_state=None):
        self.alpha = alpha
        self.coarsening = coarsening
        self.alpha_prior = alpha_prior
        self.prior_scale = prior_scale
        self.n_auxiliary = n_auxiliary
        self.n_sweeps = n_sweeps
        self.burn_in = burn_in
        self.thin = thin
        self.n_chains = n_chains
        self.step_size = step_size
        self.birth_death = birth_death
        self.split_merge = split_merge
        self.dtype = dtype
        self.n_jobs = n_jobs
        self.progress = progress
        self.random_state = random_state

    def fit(self, sets, players=None):
        """Sample the posterior over partitions of ``players`` (default: all in ``sets``); give ``self``."""
        settings = self._settings()
        likelihood = PlayerLikelihood(sets, players, dtype=np.dtype(self.dtype), coarsening=self.coarsening)
        if likelihood.n_players < 2:
            raise FitError(f"players: {likelihood.n_players} player(s) with candidate sets; clustering needs two.")
        with threadpool_limits(limits=1, user_api="blas"):  # small products: idle BLAS threads only spin
            modes, chol = laplace_proposals(likelihood, settings.prior_scale)
        seeds = np.random.SeedSequence(self.random_state if not isinstance(self.random_state, np.random.Generator)
                                       else int(self.random_state.integers(2**63))).spawn(int(self.n_chains))
        show = sys.stderr.isatty() if self.progress is None else bool(self.progress)
        jobs = self.n_jobs if self.n_jobs is not None else min(int(self.n_chains), 2)
        traces = runner(jobs)(delayed(run_chain)(likelihood, modes, chol, settings, seed, show, c)
                              for c, seed in enumerate(seeds))
        self.traces_ = traces
        with threadpool_limits(limits=1, user_api="blas"):
            return self._keep(_summarise(traces, likelihood, sets, settings, self.get_params(deep=False)))

    def _settings(self) -> SamplerSettings:
        self._check_parameters()
        sweeps = int(self.n_sweeps)
        burn = sweeps // 2 if self.burn_in is None else int(self.burn_in)
        if not burn < sweeps:
            raise ParameterError(f"DPMIRL: parameter 'burn_in' expected fewer than n_sweeps ({sweeps}), got {burn}.")
        prior = None if self.alpha_prior is None else tuple(float(v) for v in self.alpha_prior)
        return SamplerSettings(float(self.alpha), prior, float(self.prior_scale), int(self.n_auxiliary), sweeps,
                               burn, int(self.thin), float(self.step_size), bool(self.birth_death),
                               int(self.split_merge))


def _summarise(traces, likelihood: PlayerLikelihood, sets, settings: SamplerSettings, params) -> ClusterResult:
    """Give the result of the chains: MAP partition, co-assignment, P(K), matched cluster rewards, transfer."""
    labels = np.concatenate([t.labels for t in traces])
    thetas = [th for t in traces for th in t.thetas]
    alpha = np.concatenate([t.alpha for t in traces])
    kept = np.concatenate([t.log_posterior[settings.burn_in::settings.thin] for t in traces])
    if len(labels) == 0:
        raise FitError("n_sweeps, burn_in: no sample was kept after burn-in; expected n_sweeps > burn_in.")
    best = int(np.argmax(kept))
    map_labels = canonical_labels(labels[best])
    k_map = int(map_labels.max()) + 1
    mapping = [_match(map_labels, row, k_map) for row in labels]
    samples = np.stack([_matched_rewards(map_labels, row, th, match, k_map)
                        for row, th, match in zip(labels, thetas, mapping, strict=True)])
    players = list(likelihood.players)
    k_values = np.array([len(th) for th in thetas])
    p = likelihood.n_players
    counts = np.bincount(k_values, minlength=p + 1)[1:p + 1] / len(k_values)
    post_burn = [t.log_posterior[settings.burn_in:] for t in traces]
    n_post = [t.n_clusters[settings.burn_in:] for t in traces]
    diagnostics = {
        "n_chains": len(traces), "n_samples": len(labels), "map_log_posterior": float(kept[best]),
        "rhat_log_posterior": split_rhat(post_burn) if len(traces) > 1 else None,
        "rhat_n_clusters": split_rhat(n_post) if len(traces) > 1 else None,
        "acceptance": [float(t.acceptance[settings.burn_in:].mean()) for t in traces],
        "step_size": [t.step_size for t in traces], "moves": [t.moves for t in traces],
        "seconds": [t.seconds for t in traces],
        "log_posterior_trace": [t.log_posterior.tolist() for t in traces],
        "n_clusters_trace": [t.n_clusters.tolist() for t in traces],
        "alpha_mean": float(alpha.mean()), "n_sets": int(likelihood.n_sets),
        "k_prior": {str(k): float(v) for k, v in enumerate(cluster_count_distribution(p, settings.alpha))
                    if k > 0 and v > 1e-6} if settings.alpha_prior is None else None,
        "warnings": [],
    }
    worst = max((r for r in (diagnostics["rhat_log_posterior"], diagnostics["rhat_n_clusters"]) if r is not None),
                default=1.0)
    if worst > RHAT_WARNING:
        message = (f"DPM-IRL: split-R̂ {worst:.2f} > {RHAT_WARNING} across chains; the chains disagree, so run "
                   f"more sweeps (--sweeps) before trusting the partition.")
        diagnostics["warnings"].append(message)
        warnings.warn(message, FitWarning, stacklevel=3)
    transfer = _Transfer(thetas, labels, mapping, alpha, k_map, settings.prior_scale, np.dtype(params["dtype"]),
                         params["coarsening"])
    return ClusterResult(
        "dpm-irl", pd.Series(map_labels, index=pd.Index(players, name="player"), name="cluster"),
        pd.DataFrame(coassignment_matrix(labels), index=players, columns=players),
        pd.Series(counts, index=pd.Index(np.arange(1, p + 1), name="n_clusters"), name="probability"),
        weights_table(samples, sets.scale.loc[list(likelihood.names)]), diagnostics,
        {k: v for k, v in params.items() if k != "progress"}, transfer)


def _match(map_labels: np.ndarray, row: np.ndarray, k_map: int) -> np.ndarray:
    """Give, for each cluster of a sample, the MAP cluster it is matched to (−1: none)."""
    k = int(row.max()) + 1
    overlap = np.zeros((k_map, k))
    np.add.at(overlap, (map_labels, row), 1.0)
    mapped, sample = linear_sum_assignment(-overlap)
    out = np.full(k, -1)
    out[sample] = mapped
    return out


def _matched_rewards(map_labels, row, theta, match, k_map) -> np.ndarray:
    """Give (k_map, d): each MAP cluster's reward in a sample (its match, else its players' plurality cluster)."""
    out = np.empty((k_map, theta.shape[1]))
    for j in range(k_map):  # a loop over clusters
        hit = np.flatnonzero(match == j)
        out[j] = theta[hit[0]] if len(hit) else theta[np.bincount(row[map_labels == j]).argmax()]
    return out


class _Transfer:
    """A new player's posterior over the MAP clusters (Choi & Kim's information transfer).

    In each sample s: P(join k) ∝ nₖ exp L(θₖ), P(new) ∝ α m, with m the new player's
    marginal likelihood under the prior (Laplace approximation); averaged over samples,
    with each sample's clusters mapped to the MAP clusters (unmatched ones count as ``new``).
    """

    def __init__(self, thetas, labels, mapping, alpha, k_map, prior_scale, dtype, coarsening):
        self.thetas, self.labels, self.mapping = thetas, labels, mapping
        self.alpha, self.k_map, self.prior_scale, self.dtype = alpha, k_map, prior_scale, dtype
        self.coarsening = coarsening

    def __call__(self, sets) -> pd.DataFrame:
        likelihood = PlayerLikelihood(sets, dtype=self.dtype, coarsening=self.coarsening)
        with threadpool_limits(limits=1, user_api="blas"):
            return self._membership(likelihood)

    def _membership(self, likelihood: PlayerLikelihood) -> pd.DataFrame:
        modes, chol = laplace_proposals(likelihood, self.prior_scale)
        d = likelihood.d
        own = np.arange(likelihood.n_players)
        value = likelihood.evaluate(modes)[own, own]
        log_det = 2.0 * np.log(np.diagonal(chol, axis1=1, axis2=2)).sum(axis=1)
        log_prior = -0.5 * d * np.log(2 * np.pi * self.prior_scale ** 2) - (modes ** 2).sum(axis=1) / (
            2 * self.prior_scale ** 2)
        log_marginal = value + log_prior + 0.5 * d * np.log(2 * np.pi) - 0.5 * log_det
        out = np.zeros((likelihood.n_players, self.k_map + 1))
        for theta, row, match, a in zip(self.thetas, self.labels, self.mapping, self.alpha, strict=True):
            n_k = np.bincount(row, minlength=len(theta))
            log_w = np.column_stack([np.log(n_k)[None, :] + likelihood.evaluate(theta),
                                     np.log(a) + log_marginal])
            w = np.exp(log_w - logsumexp(log_w, axis=1, keepdims=True))
            target = np.where(match >= 0, match, self.k_map)
            np.add.at(out.T, np.append(target, self.k_map), w.T)
        out /= len(self.thetas)
        return pd.DataFrame(out, index=pd.Index(likelihood.players, name="player"),
                            columns=[*range(self.k_map), "new"])

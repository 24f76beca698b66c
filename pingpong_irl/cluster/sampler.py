"""One Markov chain of DPM-IRL: cluster assignments, cluster rewards and the concentration α.

The state is a partition of the players (labels c), one reward θₖ per cluster (per std
of the shared feature scale) and α. Every sweep leaves the posterior

    p(c, θ, α | D) ∝ CRP(c | α) p(α) Πₖ N(θₖ; 0, σ²I) Πᵢ exp Lᵢ(θ_{cᵢ})

invariant and runs, in turn:

1. One MALA step for every cluster reward at once (:mod:`pingpong_irl.cluster.mala`),
   step εₖ = ε / √(1/σ² + nₖ) for a cluster with nₖ candidate sets, ε adapted in burn-in only;
   proposals are scored on the cluster's members, the other players only for accepted ones.
2. Neal's (2000) algorithm 8: each player's label is drawn given the others', among the
   occupied clusters (weight n₋ᵢ,ₖ exp Lᵢ(θₖ)) and m auxiliary clusters whose rewards are
   fresh draws from the prior (weight α/m exp Lᵢ(φ)); a singleton's own reward is one of them.
3. A birth–death Metropolis-Hastings move per player: a non-singleton proposes to open a
   cluster of its own with a reward drawn from qᵢ, the Laplace approximation of its own
   posterior; a singleton proposes to join cluster j (chosen ∝ nⱼ) and drop its reward.
   Why: a player with a hundred shots pins its reward down, so a reward drawn from the
   prior hardly ever explains it, and a singleton's own reward explains its shots about
   d/2 nats better than another cluster's (d features): with the rewards held fixed,
   single-player moves merge such players slowly. The acceptance ratio
   α G₀(θ) exp Lᵢ(θ) / qᵢ(θ) of a birth is an importance estimate of the singleton's
   marginal likelihood, so births and deaths compare clusterings with θ integrated out
   (how much faster the chains settle is measured in ``docs/clustering.md``).
4. Split-merge Metropolis-Hastings moves (``split_merge`` per sweep): an ordered pair of
   players (i, j) is drawn; in one cluster, it is split into i's side and j's side (the
   others allocated by how well i's or j's own mode explains them), else i's cluster is
   merged into j's; the new rewards are drawn from the product of the members' Laplace
   factors. Why: when two styles are merged early (a cluster reward between them), no
   single player gains by leaving, so one-player moves alone leave chains stuck at
   different numbers of clusters; a whole group moving at once is what undoes it.
5. α from its Gamma prior's conditional (Escobar & West), when α is not fixed.

The chain starts with every player in its own cluster at its own posterior mode.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from threadpoolctl import threadpool_limits

from .crp import crp_log_prior, sample_alpha
from .likelihood import PlayerLikelihood
from .mala import adapt_log_step, mala_step
from .split_merge import SplitMerge


@dataclass(frozen=True)
class SamplerSettings:
    """Settings of one chain (see :class:`~pingpong_irl.cluster.DPMIRL` for their meaning)."""

    alpha: float = 1.0
    alpha_prior: tuple[float, float] | None = None
    prior_scale: float = 1.0
    n_auxiliary: int = 2
    n_sweeps: int = 1000
    burn_in: int = 500
    thin: int = 1
    step_size: float = 1.0
    birth_death: bool = True
    split_merge: int = 3


@dataclass(frozen=True)
class ChainTrace:
    """What one chain kept: kept samples (after burn-in, thinned) and per-sweep traces."""

    labels: np.ndarray
    """(S, P) cluster labels of the kept samples."""
    thetas: tuple[np.ndarray, ...]
    """S arrays (Kₛ, d): the cluster rewards of each kept sample, row k for label k."""
    alpha: np.ndarray
    """(S,) α of the kept samples."""
    log_posterior: np.ndarray
    """(n_sweeps,) log posterior (up to a constant) after every sweep, burn-in included."""
    n_clusters: np.ndarray
    """(n_sweeps,) number of clusters after every sweep."""
    acceptance: np.ndarray
    """(n_sweeps,) mean MALA acceptance over the clusters of each sweep."""
    moves: dict
    """Birth and death proposals and acceptances, new clusters from the auxiliaries."""
    step_size: float
    seconds: float


def run_chain(likelihood: PlayerLikelihood, modes: np.ndarray, chol: np.ndarray, settings: SamplerSettings,
              seed, progress: bool = False, position: int = 0) -> ChainTrace:
    """Run one chain from every player alone at its own mode ``modes`` (P, d); give its trace.

    ``chol`` (P, d, d) are the Cholesky factors of the players' Laplace precisions.
    """
    with threadpool_limits(limits=1, user_api="blas"):  # small products per player: one thread is fastest
        return _run(likelihood, modes, chol, settings, seed, progress, position)


def _run(likelihood, modes, chol, settings, seed, progress, position) -> ChainTrace:
    started = time.perf_counter()
    rng = np.random.default_rng(seed)
    state = _State(likelihood, settings, modes, chol, rng)
    keep_labels, keep_thetas, keep_alpha = [], [], []
    n = settings.n_sweeps
    log_post, n_clusters, acceptance = np.zeros(n), np.zeros(n, dtype=np.int64), np.zeros(n)
    log_step = float(np.log(settings.step_size))
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=n, desc=f"chain {position + 1}", position=position, unit="sweep", leave=False)
    for sweep in range(n):  # a loop over sweeps: the chain is sequential
        accepted = state.sweep(np.exp(log_step))
        if sweep < settings.burn_in:
            log_step = adapt_log_step(log_step, float(accepted.mean()), sweep)
        if settings.alpha_prior is not None:
            state.alpha = sample_alpha(state.alpha, state.k, likelihood.n_players, *settings.alpha_prior, rng)
        log_post[sweep], n_clusters[sweep], acceptance[sweep] = state.log_posterior(), state.k, accepted.mean()
        if sweep >= settings.burn_in and (sweep - settings.burn_in) % settings.thin == 0:
            keep_labels.append(state.c.copy())
            keep_thetas.append(state.theta.copy())
            keep_alpha.append(state.alpha)
        if bar is not None:
            bar.update(1)
    if bar is not None:
        bar.close()
    return ChainTrace(np.array(keep_labels, dtype=np.int64).reshape(-1, likelihood.n_players), tuple(keep_thetas),
                      np.array(keep_alpha), log_post, n_clusters, acceptance, dict(state.moves),
                      float(np.exp(log_step)), time.perf_counter() - started)


FUSED_CLUSTERS = 6
"""Most clusters for which a MALA step scores every cluster's proposal on every player in one pass
(a second read of each player's candidates costs more than the fits to proposals then rejected)."""


class _State(SplitMerge):
    """The chain's state and its moves.

    ``L`` (P, K) caches every player's log-likelihood under every cluster reward; ``grad``
    (P, d) each player's gradient at its own cluster's reward only (``fresh`` says which are
    current), since the MALA step of cluster k needs its members' gradients and nobody else's.
    """

    def __init__(self, likelihood, settings, modes, chol, rng):
        self.lik, self.s, self.rng = likelihood, settings, rng
        self.alpha = float(settings.alpha)
        self.var = float(settings.prior_scale) ** 2
        self.modes, self.chol = modes, chol
        self.log_det = 2.0 * np.log(np.diagonal(chol, axis1=1, axis2=2)).sum(axis=1)
        # Each player's Laplace factor of its likelihood alone, N(mode, H⁻¹)/N(0, σ²I), in natural
        # parameters: products of them are the split-merge moves' proposals for a group's reward.
        self.h_lik = chol @ np.swapaxes(chol, 1, 2) - np.eye(likelihood.d) / self.var
        self.h_mean = np.einsum("pij,pj->pi", chol @ np.swapaxes(chol, 1, 2), modes)
        p = likelihood.n_players
        self.c = np.arange(p)
        self.theta = modes.copy()
        self.L = likelihood.evaluate(self.theta)
        self.mode_fit = self.L.copy()  # L_l(mode of player i): the split moves' allocation
        self.top = np.diagonal(self.mode_fit) - (modes * modes).sum(axis=1) / (2.0 * self.var)
        self.grad = np.zeros((p, likelihood.d))
        self.fresh = np.zeros(p, dtype=bool)
        self.moves = {"births_proposed": 0, "births_accepted": 0, "deaths_proposed": 0, "deaths_accepted": 0,
                      "auxiliary_openings": 0, "splits_proposed": 0, "splits_accepted": 0, "merges_proposed": 0,
                      "merges_accepted": 0}

    @property
    def k(self) -> int:
        return len(self.theta)

    def log_prior(self, theta: np.ndarray) -> np.ndarray:
        """Give log N(θ; 0, σ²I) of each row, with its normalising constant."""
        d = theta.shape[-1]
        return -0.5 * d * np.log(2.0 * np.pi * self.var) - np.sum(theta * theta, axis=-1) / (2.0 * self.var)

    def log_q(self, i: int, theta: np.ndarray) -> float:
        """Give log qᵢ(θ), player i's Laplace proposal density."""
        z = self.chol[i].T @ (theta - self.modes[i])
        return float(-0.5 * len(theta) * np.log(2.0 * np.pi) + 0.5 * self.log_det[i] - 0.5 * z @ z)

    def log_posterior(self) -> float:
        counts = np.bincount(self.c, minlength=self.k)
        value = crp_log_prior(counts, self.alpha) + self.log_prior(self.theta).sum()
        value += self.L[np.arange(len(self.c)), self.c].sum()
        if self.s.alpha_prior is not None:
            shape, rate = self.s.alpha_prior
            value += (shape - 1.0) * np.log(self.alpha) - rate * self.alpha
        return float(value)

    # --- assignments -------------------------------------------------------------------

    def sweep(self, step: float) -> np.ndarray:
        """Run one sweep: MALA on the rewards, the players' labels, split-merge; give which rewards moved.

        The auxiliary rewards and birth proposals do not depend on the state, so they are
        drawn first; the auxiliaries are scored in the same pass over the candidates as the
        accepted MALA rewards, a birth's reward only when a bound cannot reject it outright.
        """
        p, d, m = self.lik.n_players, self.lik.d, int(self.s.n_auxiliary)
        aux = self.rng.normal(0.0, np.sqrt(self.var), (p, m, d))
        births = self.s.birth_death and p > 1
        if births:
            z = self.rng.standard_normal((p, d, 1))
            star = self.modes + np.linalg.solve(np.swapaxes(self.chol, 1, 2), z)[..., 0]
        accepted, own_ll = self._rewards(step, aux)
        for i in self.rng.permutation(p):  # a loop over players: Gibbs updates are sequential
            self._gibbs(i, aux[i], own_ll[i, :m])
            if births:
                self._birth_death(i, star[i])
        for _ in range(int(self.s.split_merge) if p > 1 else 0):  # a loop over proposals: each one given the last
            i, j = self.rng.choice(p, 2, replace=False)
            if self.c[i] == self.c[j]:
                self._split(int(i), int(j))
            else:
                self._merge(int(i), int(j))
        return accepted

    def _gibbs(self, i: int, aux: np.ndarray, aux_ll: np.ndarray) -> None:
        a = self.c[i]
        counts = np.bincount(self.c, minlength=self.k).astype(float)
        counts[a] -= 1.0
        singleton = counts[a] == 0
        aux, aux_ll = aux.copy(), aux_ll.copy()
        if singleton:
            aux[0], aux_ll[0] = self.theta[a], self.L[i, a]
        with np.errstate(divide="ignore"):
            log_w = np.concatenate([np.log(counts) + self.L[i], np.log(self.alpha / len(aux)) + aux_ll])
        choice = _categorical(log_w, self.rng)
        if choice < self.k:
            if choice != a:
                self.c[i], self.fresh[i] = choice, False
            if singleton and choice != a:
                self._remove(a)
        elif not (singleton and choice == self.k):
            self.moves["auxiliary_openings"] += 1
            self._open(i, aux[choice - self.k])
            if singleton:
                self._remove(a)

    def _birth_death(self, i: int, star: np.ndarray) -> None:
        """Propose a birth (i alone, reward ``star``) or, for a singleton, a death.

        A birth's ratio is bounded above through Lᵢ(θ) ≤ Lᵢ(m̂ᵢ) − |m̂ᵢ|²/2σ² + |θ|²/2σ² (see
        :meth:`_gain_reaches`), so Lᵢ(star) is computed only when the bound reaches the threshold.
        """
        a, p = self.c[i], self.lik.n_players
        counts = np.bincount(self.c, minlength=self.k)
        if counts[a] > 1:
            self.moves["births_proposed"] += 1
            log_r = np.log(self.alpha) + self.log_prior(star) - self.L[i, a] - np.log(p - 1) - self.log_q(i, star)
            log_u = np.log(self.rng.random())
            if log_r + self.top[i] + star @ star / (2.0 * self.var) + 1.0 < log_u:
                return
            if log_u < log_r + self.lik.player(i, star)[0][0]:
                self.moves["births_accepted"] += 1
                self._open(i, star)
        elif self.k > 1:
            self.moves["deaths_proposed"] += 1
            others = counts.astype(float)
            others[a] = 0.0
            j = int(self.rng.choice(self.k, p=others / others.sum()))
            log_r = (np.log(p - 1) + self.L[i, j] + self.log_q(i, self.theta[a]) - np.log(self.alpha)
                     - self.log_prior(self.theta[a]) - self.L[i, a])
            if np.log(self.rng.random()) < log_r:
                self.moves["deaths_accepted"] += 1
                self.c[i], self.fresh[i] = j, False
                self._remove(a)

    # --- cluster bookkeeping -----------------------------------------------------------

    def _open(self, players, theta: np.ndarray) -> None:
        """Give the players ``players`` (an index or indices) a new cluster with reward ``theta``."""
        self.theta = np.vstack([self.theta, theta[None, :]])
        self.L = np.hstack([self.L, self.lik.evaluate(theta[None, :])])
        self.c[players] = self.k - 1
        self.fresh[players] = False

    def _replace(self, k: int, theta: np.ndarray) -> None:
        """Give cluster k the reward ``theta`` (every player's fit to it recomputed)."""
        self.theta[k] = theta
        self.L[:, k] = self.lik.evaluate(theta[None, :])[:, 0]
        self.fresh[self.c == k] = False

    def _remove(self, k: int) -> None:
        """Drop the (empty) cluster k and relabel the later ones."""
        self.theta = np.delete(self.theta, k, axis=0)
        self.L = np.delete(self.L, k, axis=1)
        self.c[self.c > k] -= 1

    # --- rewards -----------------------------------------------------------------------

    def _rewards(self, step: float, own: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Give one MALA step to every cluster reward; give which moved and the players' fits to ``own``.

        The acceptance of cluster k's proposal needs only its members' fits (with gradients).
        With few clusters (at most :data:`FUSED_CLUSTERS`), each player's block of candidates
        is read once for its own cluster's proposal, the other clusters' proposals and its
        rewards ``own`` (P, m, d), the fits to rejected proposals being dropped; with many, the
        other players' fits are computed in a second pass for the accepted proposals only.
        """
        p, k = self.lik.n_players, self.k
        for i in np.flatnonzero(~self.fresh):  # a loop over players whose cluster or reward changed
            self.L[i, self.c[i]], self.grad[i] = (v[0] for v in self.lik.player(i, self.theta[self.c[i]], 1))
        self.fresh[:] = True
        sets = np.bincount(self.c, weights=self.lik.counts, minlength=k)
        steps = step / np.sqrt(1.0 / self.var + sets)
        rows = np.arange(p)
        log_f = np.bincount(self.c, weights=self.L[rows, self.c], minlength=k) + self.log_prior(self.theta)
        grad = _cluster_sum(self.c, self.grad, k) - self.theta / self.var
        fused = k <= FUSED_CLUSTERS
        member, m = {}, own.shape[1]
        others = [np.flatnonzero(np.arange(k) != self.c[i]) for i in range(p)] if fused else None

        def target(proposal):
            fits = [self.lik.player(i, np.vstack([proposal[self.c[i]], proposal[others[i]], own[i]]) if fused
                                    else proposal[self.c[i]], 1) for i in range(p)]  # a loop over players
            member["L"] = np.array([f[0][0] for f in fits])
            member["G"] = np.stack([f[1][0] for f in fits])
            member["rest"] = [f[0][1:] for f in fits]
            return (np.bincount(self.c, weights=member["L"], minlength=k) + self.log_prior(proposal),
                    _cluster_sum(self.c, member["G"], k) - proposal / self.var)

        self.theta, _, _, accepted = mala_step(self.theta, log_f, grad, steps, target, self.rng)
        moved = accepted[self.c]
        self.L[moved, self.c[moved]] = member["L"][moved]
        self.grad[moved] = member["G"][moved]
        own_ll = np.zeros(own.shape[:2])
        for i in range(p):  # a loop over players: accepted rewards of other clusters, then its own rewards
            if fused:
                rest = member["rest"][i]
                hit = accepted[others[i]]
                self.L[i, others[i][hit]] = rest[:k - 1][hit]
                own_ll[i] = rest[k - 1:]
                continue
            moved_others = np.flatnonzero(accepted & (np.arange(k) != self.c[i]))
            value = self.lik.player(i, np.vstack([self.theta[moved_others], own[i]]))[0]
            self.L[i, moved_others] = value[:len(moved_others)]
            own_ll[i] = value[len(moved_others):len(moved_others) + m]
        return accepted, own_ll


def _cluster_sum(labels: np.ndarray, rows: np.ndarray, k: int) -> np.ndarray:
    """Give (k, d): the rows summed by cluster label."""
    out = np.zeros((k, rows.shape[1]))
    np.add.at(out, labels, rows)
    return out


def _categorical(log_w: np.ndarray, rng: np.random.Generator) -> int:
    """Draw an index with probability ∝ exp(log_w)."""
    w = np.exp(log_w - log_w.max())
    return min(int(np.searchsorted(np.cumsum(w), rng.random() * w.sum(), side="right")), len(w) - 1)

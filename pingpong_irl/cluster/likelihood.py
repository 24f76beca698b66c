"""Per-player conditional RE log-likelihoods under many rewards at once, vectorised over candidate sets.

Player i's log-likelihood under a reward θ (per std of the shared scale) is

    Lᵢ(θ) = Σ_{s ∈ i} [θ·F_{s,0} − log Σ_{c valid} exp(θ·F_{s,c})],

each observed shot F_{s,0} against its candidate set (:class:`~pingpong_irl.irl.CandidateSets`).
:class:`PlayerLikelihood` sorts the sets by player once and keeps what does not depend
on θ (the observed sums Σ F_{s,0}, the validity mask as −∞), so that the (players ×
rewards) matrix is one matrix product over all candidates, a log-sum-exp and a
segment sum; gradients ∂Lᵢ/∂θ come from the same softmax. :func:`reference_log_likelihood`
is the straightforward per-player loop it is checked and benchmarked against.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import minimize
from scipy.special import logsumexp

from ..errors import FitError
from ..irl import CandidateSets


class PlayerLikelihood:
    """The conditional RE likelihood of each player's shots, for any number of rewards at once.

    ``players`` (default: every player with sets, in order of appearance) fixes the
    order of the rows; a listed player without sets has log-likelihood 0 under every
    reward (no data). ``dtype`` float32 halves the memory traffic of the products;
    the per-player sums are always accumulated in float64. ``coarsening`` a raises each
    player's likelihood to the power ζᵢ = a/(a + nᵢ) (nᵢ its sets): the coarsened
    posterior of Miller & Dunson (2019), robust to players who differ a little from
    their cluster's reward (each counts as at most about a shots); None: ζ = 1.
    """

    def __init__(self, sets: CandidateSets, players=None, dtype=np.float64, coarsening: float | None = None):
        self.players = tuple(sets.players if players is None else (str(p) for p in players))
        position = {p: i for i, p in enumerate(self.players)}
        unknown = sorted(set(sets.player) - set(position))
        keep = np.isin(sets.player, list(position))
        if unknown and not keep.any():
            raise FitError(f"players: none of the candidate sets belong to {', '.join(self.players)}.")
        index = np.array([position[p] for p in sets.player[keep]], dtype=np.int64)
        order = np.argsort(index, kind="stable")
        self.set_player = index[order]
        x = sets.candidates[keep][order]
        self.n_sets, self.n_candidates, self.d = x.shape
        self.names = sets.names
        self.dtype = np.dtype(dtype)
        self.flat = np.ascontiguousarray(x.reshape(-1, self.d), dtype=self.dtype)
        self.flat_t = np.ascontiguousarray(self.flat.T)
        valid = sets.valid[keep][order]
        self.all_valid = bool(valid.all())
        self.mask = np.where(valid, 0.0, -np.inf).astype(self.dtype)
        self.counts = np.bincount(self.set_player, minlength=len(self.players))
        self.bounds = np.concatenate([[0], np.cumsum(self.counts)])
        self.observed = np.zeros((len(self.players), self.d))
        np.add.at(self.observed, self.set_player, x[:, 0])
        self._starts = self.bounds[:-1][self.counts > 0]
        self._has = self.counts > 0
        self.power = (np.ones(len(self.players)) if coarsening is None
                      else float(coarsening) / (float(coarsening) + self.counts))
        self.observed *= self.power[:, None]

    @property
    def n_players(self) -> int:
        return len(self.players)

    def rows_of(self, player: int) -> slice:
        """Give the slice of set rows of player ``player`` (an index into :attr:`players`)."""
        return slice(int(self.bounds[player]) * self.n_candidates, int(self.bounds[player + 1]) * self.n_candidates)

    def evaluate(self, theta: np.ndarray, gradient: bool = False, own: np.ndarray | None = None):
        """Give (P, M) log-likelihoods of every player under each of the M rewards ``theta`` (M, d).

        With ``gradient`` also the (P, M, d) gradients ∂Lᵢ/∂θₘ; with ``own`` (P, m, d),
        rewards of each player's own, also the (P, m) log-likelihood of each player under
        its own m rewards. One pass over the candidates, player by player, so that each
        player's block is read from memory once for all of it.
        """
        theta = np.atleast_2d(np.asarray(theta, dtype=float)).reshape(-1, self.d)
        m = len(theta)
        out = self.observed @ theta.T
        grad = np.repeat(self.observed[:, None, :], m, axis=1) if gradient else None
        own_out = None if own is None else np.einsum("pd,pmd->pm", self.observed, own)
        shared = theta.astype(self.dtype)
        for i in np.flatnonzero(self._has):  # a loop over players: one block of candidates each
            rows = self.rows_of(i)
            both = shared if own is None else np.vstack([shared, own[i].astype(self.dtype)])
            p, log_z = self._softmax(both, i, m if gradient else 0)
            out[i] -= self.power[i] * log_z[:m].sum(axis=1)
            if own is not None:
                own_out[i] -= self.power[i] * log_z[m:].sum(axis=1)
            if gradient:
                grad[i] -= self.power[i] * (p[:m].reshape(m, -1) @ self.flat[rows])
        if gradient and own is not None:
            return out, grad, own_out
        if gradient:
            return out, grad
        return (out, own_out) if own is not None else out

    def player(self, i: int, theta: np.ndarray, n_gradient: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """Give player i's (M,) log-likelihoods under rewards ``theta`` (M, d) and the gradients of the first rows.

        One pass over player i's candidates only: what a sampler needs when only some
        players' fits change (the gradients are (``n_gradient``, d)).
        """
        theta = np.atleast_2d(np.asarray(theta, dtype=float))
        if not self._has[i]:
            return np.zeros(len(theta)), np.zeros((n_gradient, self.d))
        p, log_z = self._softmax(theta.astype(self.dtype), i, n_gradient)
        value = theta @ self.observed[i] - self.power[i] * log_z.sum(axis=1)
        if not n_gradient:
            return value, np.zeros((0, self.d))
        block = p[:n_gradient].reshape(n_gradient, -1)
        return value, self.observed[i] - self.power[i] * (block @ self.flat[self.rows_of(i)])

    def evaluate_own(self, theta: np.ndarray) -> np.ndarray:
        """Give (P, m) log-likelihoods of each player under its own m rewards ``theta`` (P, m, d)."""
        return self.evaluate(np.zeros((0, self.d)), own=np.asarray(theta, dtype=float))[1]

    def _softmax(self, theta: np.ndarray, i: int, rows: int):
        """Give player i's candidate probabilities under the first ``rows`` rewards and log Σ exp (M, sets).

        Scores are shifted by the observed candidate's (always valid) rather than by each
        set's maximum, since numpy's maximum along a short axis costs as much as the
        exponentials; should a shifted sum overflow, the block is redone with the maximum.
        """
        shape = (len(theta), int(self.counts[i]), self.n_candidates)
        scores = (theta @ self.flat_t[:, self.rows_of(i)]).reshape(shape)
        if not self.all_valid:
            scores += self.mask[self.bounds[i]:self.bounds[i + 1]]
        shift = scores[..., :1].copy()
        with np.errstate(over="ignore"):
            scores -= shift
            np.exp(scores, out=scores)
            total = np.einsum("msc->ms", scores)
        if not np.isfinite(total).all():
            scores = (theta @ self.flat_t[:, self.rows_of(i)]).reshape(shape)
            if not self.all_valid:
                scores += self.mask[self.bounds[i]:self.bounds[i + 1]]
            shift = scores.max(axis=-1, keepdims=True)
            scores = np.exp(scores - shift)
            total = scores.sum(axis=-1)
        if rows:
            scores[:rows] /= total[:rows, :, None]
        return scores, np.log(total.astype(float)) + shift[..., 0]

    def fit_map(self, weights: np.ndarray, prior_scale: float, start: np.ndarray | None = None) -> np.ndarray:
        """Give the reward maximising Σᵢ wᵢ Lᵢ(θ) − |θ|²/2σ² (σ = ``prior_scale``), by L-BFGS.

        ``weights`` (P,) are per-player weights (1 for members, responsibilities for EM);
        players of weight 0 are not evaluated.
        """
        weights = np.asarray(weights, dtype=float)
        picked = np.flatnonzero(weights > 1e-12)
        part = self.subset(picked) if len(picked) < self.n_players else self
        w = weights[picked]
        precision = 1.0 / float(prior_scale) ** 2

        def negative(theta):
            value, grad = part.evaluate(theta[None, :], gradient=True)
            return (-(w @ value[:, 0]) + 0.5 * precision * theta @ theta,
                    -(w @ grad[:, 0, :]) + precision * theta)

        x0 = np.zeros(self.d) if start is None else np.asarray(start, dtype=float)
        return minimize(negative, x0, jac=True, method="L-BFGS-B", options={"maxiter": 500}).x

    def subset(self, players: np.ndarray) -> PlayerLikelihood:
        """Give the likelihood of the players at positions ``players`` only (a copy of their sets)."""
        new = object.__new__(PlayerLikelihood)
        players = np.asarray(players, dtype=np.int64)
        set_rows = np.concatenate([np.arange(self.bounds[i], self.bounds[i + 1]) for i in players]) \
            if len(players) else np.zeros(0, dtype=np.int64)
        c = self.n_candidates
        new.players = tuple(self.players[i] for i in players)
        new.set_player = np.repeat(np.arange(len(players)), self.counts[players])
        new.n_sets, new.n_candidates, new.d = len(set_rows), c, self.d
        new.names, new.dtype, new.all_valid = self.names, self.dtype, self.all_valid
        new.flat = self.flat.reshape(self.n_sets, c, self.d)[set_rows].reshape(-1, self.d)
        new.flat_t = np.ascontiguousarray(new.flat.T)
        new.mask = self.mask[set_rows]
        new.counts = self.counts[players]
        new.bounds = np.concatenate([[0], np.cumsum(new.counts)])
        new.observed = self.observed[players]
        new.power = self.power[players]
        new._starts = new.bounds[:-1][new.counts > 0]
        new._has = new.counts > 0
        return new


def reference_log_likelihood(sets: CandidateSets, players, theta: np.ndarray) -> np.ndarray:
    """Give the (P, M) log-likelihood matrix the plain way: a loop over players and rewards.

    The straightforward implementation the vectorised one is tested and benchmarked against.
    """
    theta = np.atleast_2d(np.asarray(theta, dtype=float))
    out = np.zeros((len(players), len(theta)))
    for i, player in enumerate(players):
        rows = sets.player == str(player)
        x, valid = sets.candidates[rows], sets.valid[rows]
        for m, t in enumerate(theta):
            scores = np.where(valid, x @ t, -np.inf)
            out[i, m] = float(np.sum(scores[:, 0] - logsumexp(scores, axis=1)))
    return out


def laplace_proposals(likelihood: PlayerLikelihood, prior_scale: float) -> tuple[np.ndarray, np.ndarray]:
    """Give each player's own posterior mode (P, d) and the Cholesky factor (P, d, d) of its precision.

    The Laplace approximation N(θ̂ᵢ, Hᵢ⁻¹) of player i's posterior alone, with
    Hᵢ = ζᵢ Σ_s Cov_{p_s}(F_s) + I/σ²: the data-driven proposal of the sampler's birth moves.
    """
    p_count, d = likelihood.n_players, likelihood.d
    modes = np.zeros((p_count, d))
    chol = np.zeros((p_count, d, d))
    for i in range(p_count):  # a loop over players: one fit each over its own sets
        one = np.zeros(p_count)
        one[i] = 1.0
        if likelihood.counts[i] > 0:
            modes[i] = likelihood.fit_map(one, prior_scale)
        chol[i] = np.linalg.cholesky(precision(likelihood, modes[i], one, prior_scale))
    return modes, chol


def precision(likelihood: PlayerLikelihood, theta: np.ndarray, weights: np.ndarray, prior_scale: float) -> np.ndarray:
    """Give the posterior precision −∇² [Σᵢ wᵢ Lᵢ(θ) − |θ|²/2σ²] at θ: Σᵢ wᵢ ζᵢ Σ_s Cov_{p_s}(F_s) + I/σ²."""
    d, c = likelihood.d, likelihood.n_candidates
    out = np.eye(d) / float(prior_scale) ** 2
    for i in np.flatnonzero((np.asarray(weights) > 1e-12) & likelihood._has):  # a loop over players
        block = likelihood.flat[likelihood.rows_of(i)].astype(float)
        scores = (block @ theta).reshape(-1, c)
        if not likelihood.all_valid:
            scores = scores + likelihood.mask[likelihood.bounds[i]:likelihood.bounds[i + 1]]
        p = np.exp(scores - logsumexp(scores, axis=1, keepdims=True))
        n = len(p)
        # Σ_s Σ_c p x xᵀ − Σ_s μ_s μ_sᵀ, with μ_s = Σ_c p x: products over the whole block, no (s, c, d) temporaries.
        weighted = block * p.reshape(-1, 1)
        mean = (weighted.reshape(n, c, d)).sum(axis=1)
        out += weights[i] * likelihood.power[i] * (weighted.T @ block - mean.T @ mean)
    return out


def laplace_samples(likelihood: PlayerLikelihood, weights: np.ndarray, prior_scale: float, n: int,
                    rng: np.random.Generator, mode: np.ndarray | None = None) -> np.ndarray:
    """Give (n, d) draws from the Laplace approximation of the posterior of one reward shared by weighted players."""
    mode = likelihood.fit_map(weights, prior_scale) if mode is None else mode
    chol = np.linalg.cholesky(precision(likelihood, mode, weights, prior_scale))
    return mode + np.linalg.solve(chol.T, rng.standard_normal((likelihood.d, int(n)))).T

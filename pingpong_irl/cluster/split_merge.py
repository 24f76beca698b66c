"""Split-merge Metropolis-Hastings moves of DPM-IRL's chain: whole groups of players change cluster at once.

An ordered pair of players (i, j) is drawn. If they share a cluster, it is split into i's
side (a new cluster) and j's side, the others allocated by how well i's or j's own
posterior mode explains their shots; otherwise i's cluster is merged into j's. Each new
reward is drawn from the product of its members' Laplace factors (each player's
likelihood approximated by its Laplace posterior over the prior), so the proposal is
close to the group's posterior. A split of (i, j) and the merge of (i, j) are each
other's reverse, so the acceptance ratio is the posterior ratio times the ratio of the
two proposals' densities (allocation and reward draws).
"""

from __future__ import annotations

from math import lgamma

import numpy as np


class SplitMerge:
    """The split and merge proposals, for a chain state with ``c``, ``theta``, ``L`` and the players' Laplace factors.

    Needs, besides the state, its likelihood ``lik``, ``rng``, ``alpha``, prior variance ``var``,
    ``log_prior``, the bookkeeping ``_open``, ``_replace`` and ``_remove``, and the move counts
    ``moves``; ``mode_fit`` (P, P) (player l's log-likelihood under player i's own mode), ``top``
    (P,) each player's penalised optimum Lₗ(m̂ₗ) − |m̂ₗ|²/2σ², and
    ``h_lik`` (P, d, d) and ``h_mean`` (P, d), natural parameters of each player's Laplace factor.
    """

    def _allocation(self, i: int, j: int, rest: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Give, for the players ``rest``, the log probabilities of joining i's side and j's side in a split.

        From how well each explains its shots by i's own mode against j's: fixed by the
        data, so that a split's allocation probability is known when the reverse merge is scored.
        """
        diff = self.mode_fit[rest, i] - self.mode_fit[rest, j]
        return -np.logaddexp(0.0, -diff), -np.logaddexp(0.0, diff)

    def _group(self, members: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Give the mean and Cholesky factor of the precision of the product of the members' Laplace factors."""
        precision = np.eye(self.lik.d) / self.var + self.h_lik[members].sum(axis=0)
        factor = np.linalg.cholesky(precision)
        return np.linalg.solve(precision, self.h_mean[members].sum(axis=0)), factor

    def _log_group(self, group, theta: np.ndarray) -> float:
        mean, factor = group
        z = factor.T @ (theta - mean)
        return float(-0.5 * len(theta) * np.log(2.0 * np.pi) + np.log(np.diagonal(factor)).sum() - 0.5 * z @ z)

    def _draw(self, group) -> np.ndarray:
        mean, factor = group
        return mean + np.linalg.solve(factor.T, self.rng.standard_normal(len(mean)))

    def _gain_reaches(self, log_u: float, base: float, players: np.ndarray, theta: np.ndarray,
                      current: np.ndarray) -> bool:
        """Tell whether base + Σₗ [Lₗ(θₗ) − currentₗ] exceeds ``log_u``, scoring the players one at a time.

        Each player's fit is bounded above by its own penalised optimum, Lₗ(θ) ≤ Lₗ(m̂ₗ) −
        |m̂ₗ|²/2σ² + |θ|²/2σ² (m̂ₗ its posterior mode; the penalised likelihood is concave), so
        the scoring stops, with the same answer, once even the bounds of the players left
        cannot reach ``log_u``: most proposals are rejected after a few players.
        """
        upper = self.top[players] + (theta * theta).sum(axis=1) / (2.0 * self.var) + 1.0 - current
        total, left = base, upper.sum()
        for n, q in enumerate(players):  # a loop over players: stop as soon as the answer is known
            if total + left < log_u:
                return False
            left -= upper[n]
            total += self.lik.player(int(q), theta[n])[0][0] - current[n]
        return total > log_u

    def _split(self, i: int, j: int) -> None:
        """Propose to split i's cluster into i's side (a new cluster) and j's side, both rewards redrawn.

        The others go to i's side with :meth:`_allocation`'s probabilities; each side's reward
        is drawn from the product of its members' Laplace factors. The reverse move is the
        merge of the same ordered pair, whose reward is drawn from the product over both sides.
        """
        self.moves["splits_proposed"] += 1
        k = self.c[i]
        members = np.flatnonzero(self.c == k)
        rest = members[(members != i) & (members != j)]
        to_i, to_j = self._allocation(i, j, rest)
        u = np.log(self.rng.random(len(rest))) < to_i
        side_i, side_j = np.append(rest[u], i), np.append(rest[~u], j)
        gi, gj, gs = self._group(side_i), self._group(side_j), self._group(members)
        ti, tj = self._draw(gi), self._draw(gj)
        base = (np.log(self.alpha) + lgamma(len(side_i)) + lgamma(len(side_j)) - lgamma(len(members))
                + self.log_prior(ti) + self.log_prior(tj) - self.log_prior(self.theta[k])
                + self._log_group(gs, self.theta[k])
                - (to_i[u].sum() + to_j[~u].sum() + self._log_group(gi, ti) + self._log_group(gj, tj)))
        players = np.concatenate([side_i, side_j])
        theta = np.vstack([np.repeat(ti[None, :], len(side_i), axis=0), np.repeat(tj[None, :], len(side_j), axis=0)])
        if self._gain_reaches(np.log(self.rng.random()), base, players, theta, self.L[players, k]):
            self.moves["splits_accepted"] += 1
            self._replace(k, tj)
            self._open(side_i, ti)

    def _merge(self, i: int, j: int) -> None:
        """Propose to merge i's cluster into j's with a reward redrawn; the reverse of :meth:`_split`."""
        self.moves["merges_proposed"] += 1
        a, b = self.c[i], self.c[j]
        side_i, side_j = np.flatnonzero(self.c == a), np.flatnonzero(self.c == b)
        members = np.sort(np.concatenate([side_i, side_j]))
        rest = members[(members != i) & (members != j)]
        to_i, to_j = self._allocation(i, j, rest)
        u = np.isin(rest, side_i)
        gi, gj, gs = self._group(side_i), self._group(side_j), self._group(members)
        ts = self._draw(gs)
        base = (lgamma(len(members)) - np.log(self.alpha) - lgamma(len(side_i)) - lgamma(len(side_j))
                + self.log_prior(ts) - self.log_prior(self.theta[a]) - self.log_prior(self.theta[b])
                + to_i[u].sum() + to_j[~u].sum() + self._log_group(gi, self.theta[a])
                + self._log_group(gj, self.theta[b]) - self._log_group(gs, ts))
        players = np.concatenate([side_i, side_j])
        current = np.concatenate([self.L[side_i, a], self.L[side_j, b]])
        if self._gain_reaches(np.log(self.rng.random()), base, players,
                              np.repeat(ts[None, :], len(players), axis=0), current):
            self.moves["merges_accepted"] += 1
            self.c[side_i] = b
            self._replace(b, ts)
            self._remove(a)

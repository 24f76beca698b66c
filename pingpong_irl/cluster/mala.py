"""Metropolis-adjusted Langevin steps for several independent targets at once, with step-size adaptation.

For a target f with gradient ∇log f, MALA proposes x' = x + (ε²/2) ∇log f(x) + ε z,
z ~ N(0, I): a step *up* the gradient of the log density plus noise. The proposal
density is q(x' | x) = N(x'; x + (ε²/2)∇log f(x), ε² I), and x' is accepted with
probability min(1, f(x') q(x | x') / (f(x) q(x' | x))). Each row of ``x`` is its own
target (one cluster reward each), with its own step size.

The step size is adapted during burn-in only (a Robbins-Monro recursion on log ε
toward :data:`TARGET_ACCEPTANCE`, the optimal rate for MALA of Roberts & Rosenthal
1998); after burn-in it is fixed, so the chain is a proper MCMC.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

TARGET_ACCEPTANCE = 0.574
"""Acceptance rate the burn-in adaptation aims at (optimal for MALA in high dimension)."""


def langevin_mean(x: np.ndarray, grad: np.ndarray, step: np.ndarray) -> np.ndarray:
    """Give the proposal mean x + (ε²/2) ∇log f(x), row by row (``step`` (M,) is ε)."""
    return x + 0.5 * (step ** 2)[:, None] * grad


def log_proposal(to: np.ndarray, frm: np.ndarray, grad_frm: np.ndarray, step: np.ndarray) -> np.ndarray:
    """Give log q(to | frm) up to a constant shared by both directions, row by row."""
    diff = to - langevin_mean(frm, grad_frm, step)
    return -np.sum(diff * diff, axis=1) / (2.0 * step ** 2)


def mala_step(x: np.ndarray, log_f: np.ndarray, grad: np.ndarray, step: np.ndarray,
              target: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]], rng: np.random.Generator):
    """Give one MALA step for each row of ``x`` (M, d): (x, log f, ∇log f, accepted (M,) bool).

    ``target(x')`` gives (log f, ∇log f) of every row of x'; ``log_f`` and ``grad`` are
    the current rows' values, ``step`` (M,) their step sizes.
    """
    step = np.asarray(step, dtype=float)
    proposal = langevin_mean(x, grad, step) + step[:, None] * rng.standard_normal(x.shape)
    log_f_new, grad_new = target(proposal)
    log_ratio = (log_f_new - log_f + log_proposal(x, proposal, grad_new, step)
                 - log_proposal(proposal, x, grad, step))
    accept = np.log(rng.random(len(x))) < np.where(np.isfinite(log_ratio), log_ratio, -np.inf)
    x = np.where(accept[:, None], proposal, x)
    log_f = np.where(accept, log_f_new, log_f)
    grad = np.where(accept[:, None], grad_new, grad)
    return x, log_f, grad, accept


def adapt_log_step(log_step: float, acceptance: float, iteration: int) -> float:
    """Give the next log ε of the burn-in recursion: log ε + t^(−0.6) (acceptance − target)."""
    return float(log_step + (iteration + 1.0) ** -0.6 * (acceptance - TARGET_ACCEPTANCE))

"""Bootstrap confidence intervals by resampling rallies, in parallel with joblib.

Strokes of one rally depend on each other (a window reaches into the player's later
shots, and both players' shots shape the rally), so the unit of resampling is the
rally: each replicate draws as many rallies as there are, with replacement, keeps every
row (expert window, baseline window, candidate set, rally return) of the drawn rallies
as often as its rally was drawn, and solves the method's problem again with the
standardisation of the full fit. Each replicate has its own seed, spawned from the
fit's random state, so results do not depend on ``n_jobs``.
"""

from __future__ import annotations

import warnings

import numpy as np
import pandas as pd
from joblib import delayed

from ..parallel import runner

CI_LEVEL = 0.95
"""Coverage of the reported percentile intervals."""


def bootstrap_weights(estimator, problem, n_resamples: int, rng: np.random.Generator,
                      n_jobs: int | None = None) -> np.ndarray:
    """Give (n_resamples, d) per-std weights, one row per rally resample of ``problem``.

    ``problem`` has ``resample(rng)``; ``estimator._solve(problem, rng)`` solves it.
    """
    seeds = np.random.SeedSequence(int(rng.integers(2**63))).spawn(int(n_resamples))
    rows = runner(n_jobs)(delayed(_one_replicate)(estimator, problem, seed) for seed in seeds)
    return np.stack(rows)


def percentile_interval(samples: np.ndarray, names, level: float = CI_LEVEL) -> pd.DataFrame:
    """Give the equal-tailed percentile interval of each column of ``samples`` (columns ``low``, ``high``)."""
    tail = 100.0 * (1.0 - level) / 2.0
    low, high = np.percentile(samples, [tail, 100.0 - tail], axis=0)
    return pd.DataFrame({"low": low, "high": high}, index=pd.Index(list(names), name="feature"))


def group_mean_interval(values: np.ndarray, groups: np.ndarray, n_resamples: int, rng: np.random.Generator,
                        level: float = CI_LEVEL) -> tuple[float, float, float]:
    """Give the mean of ``values`` and its rally-bootstrap percentile interval (groups resampled whole).

    Vectorised: each resample is a row of rally counts, so its mean is a ratio of two
    matrix-vector products over the per-rally sums.
    """
    values = np.asarray(values, dtype=float)
    labels, position = np.unique(np.asarray(groups), return_inverse=True)
    sums = np.bincount(position, weights=values, minlength=len(labels))
    sizes = np.bincount(position, minlength=len(labels)).astype(float)
    counts = rng.multinomial(len(labels), np.full(len(labels), 1.0 / len(labels)), size=int(n_resamples))
    means = (counts @ sums) / np.maximum(counts @ sizes, 1.0)
    tail = 100.0 * (1.0 - level) / 2.0
    low, high = np.percentile(means, [tail, 100.0 - tail])
    return float(values.mean()), float(low), float(high)


def resample_groups(groups: list[np.ndarray], rng: np.random.Generator) -> list[np.ndarray]:
    """Give, for each array of group labels (rallies), the rows of one resample of the groups.

    The groups of all arrays are drawn together (a rally's expert and baseline rows stay
    together); a row appears as many times as its group was drawn.
    """
    labels = np.unique(np.concatenate([np.asarray(g) for g in groups]))
    drawn = rng.integers(0, len(labels), len(labels))
    counts = np.bincount(drawn, minlength=len(labels))
    out = []
    for g in groups:
        position = np.searchsorted(labels, np.asarray(g))
        out.append(np.repeat(np.arange(len(g)), counts[position]))
    return out


def _one_replicate(estimator, problem, seed: np.random.SeedSequence) -> np.ndarray:
    rng = np.random.default_rng(seed)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the full fit already reported what replicates would repeat
        weights, _ = estimator._solve(problem.resample(rng), rng)
    return weights

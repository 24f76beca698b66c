"""How close a clustering is to the truth, and whether Markov chains agree.

* :func:`adjusted_rand_index`: scikit-learn's adjusted Rand index (1 identical, ≈ 0 at chance).
* :func:`anid`: the adjusted normalised information distance of Vinh, Epps & Bailey
  (2010), aNID = 1 − AMI_max, with AMI_max = (I − E[I]) / (max(H(U), H(V)) − E[I]) the
  mutual information I of the two partitions adjusted for chance (E[I] under random
  partitions of the same sizes) and normalised by the larger entropy, which is
  scikit-learn's ``adjusted_mutual_info_score(average_method="max")``. 0 for identical
  partitions, about 1 at chance; unlike NID it does not favour many small clusters.
* :func:`split_rhat`: the split-R̂ of Gelman et al. (BDA3, §11.4) over several chains.
"""

from __future__ import annotations

import numpy as np
from sklearn.metrics import adjusted_mutual_info_score, adjusted_rand_score


def adjusted_rand_index(truth, labels) -> float:
    """Give the adjusted Rand index of ``labels`` against ``truth`` (any hashable labels)."""
    return float(adjusted_rand_score(np.asarray(truth).astype(str), np.asarray(labels).astype(str)))


def anid(truth, labels) -> float:
    """Give the adjusted normalised information distance 1 − AMI_max (0: identical partitions)."""
    return float(1.0 - adjusted_mutual_info_score(np.asarray(truth).astype(str), np.asarray(labels).astype(str),
                                                  average_method="max"))


def split_rhat(chains) -> float:
    """Give the split-R̂ of draws ``chains`` (M chains × N draws): each chain halved, then Gelman-Rubin.

    1 when the halves agree; NaN with fewer than 4 draws per chain. A quantity constant
    within every half gives 1 when all halves hold the same value and ∞ otherwise.
    """
    x = np.asarray(chains, dtype=float)
    x = x.reshape(1, -1) if x.ndim == 1 else x
    half = x.shape[1] // 2
    if half < 2:
        return float("nan")
    parts = np.concatenate([x[:, :half], x[:, x.shape[1] - half:]], axis=0)
    n = parts.shape[1]
    means = parts.mean(axis=1)
    within = parts.var(axis=1, ddof=1).mean()
    between = n * means.var(ddof=1)
    if within == 0:
        return 1.0 if between == 0 else float("inf")
    pooled = (n - 1) / n * within + between / n
    return float(np.sqrt(pooled / within))

"""The result of a style clustering: partition, co-assignment, number of clusters, cluster rewards.

Every method (DP-GMM, DPM-IRL, EM) gives a frozen :class:`ClusterResult`, the
statsmodels pattern of the IRL results: what was estimated, the settings and the
diagnostics, with ``summary()`` for people and ``to_dict()`` (the JSON ``pingpong-irl
cluster`` writes) for programs. Cluster rewards are reported as the IRL results
report weights: per standard deviation of the shared feature scale and in raw units,
the nine cell weights centred (:func:`pingpong_irl.irl.centre_cells`), each with an
equal-tailed 95 % interval over the method's samples of that cluster's reward.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from ..irl import centre_cells

LEVEL = 0.95
"""Coverage of the reported intervals."""


@dataclass(frozen=True)
class ClusterResult:
    """What a style clustering estimated (see the module docstring)."""

    method: str
    labels: pd.Series
    """Cluster label (0, 1, …, in order of each cluster's first player) of every player: the MAP partition."""
    coassignment: pd.DataFrame
    """Players × players: the posterior probability that two players share a cluster."""
    k_posterior: pd.Series
    """Probability of each number of clusters (index K)."""
    weights: pd.DataFrame
    """One row per (cluster, feature): ``per_std``, ``raw`` and their ``_low``, ``_high`` interval ends."""
    diagnostics: Mapping[str, Any] = field(default_factory=dict)
    settings: Mapping[str, Any] = field(default_factory=dict)
    membership: Callable | None = field(default=None, repr=False, compare=False)
    """Gives, for new players' candidate sets, the posterior over these clusters (see :meth:`transfer`)."""

    @property
    def players(self) -> tuple[str, ...]:
        return tuple(self.labels.index)

    @property
    def n_clusters(self) -> int:
        return int(self.labels.nunique())

    def clusters(self) -> dict[int, list[str]]:
        """Give the players of every cluster of the MAP partition."""
        return {int(k): list(g.index) for k, g in self.labels.groupby(self.labels, sort=True)}

    def transfer(self, sets) -> pd.DataFrame:
        """Give, for each new player in ``sets`` (:class:`~pingpong_irl.irl.CandidateSets` on this fit's scale),
        the posterior probability of each cluster of the partition and of ``new`` (none of them)."""
        if self.membership is None:
            raise ValueError("transfer: this result was not fitted with a membership model.")
        return self.membership(sets)

    def to_frame(self) -> pd.DataFrame:
        """Give the cluster weights table (see :attr:`weights`)."""
        return self.weights.copy()

    def to_dict(self) -> dict:
        """Give the result as plain data: the JSON that ``pingpong-irl cluster`` writes.

        ``clusters`` maps each label to its weights as the IRL results give them (feature →
        ``per_std``, ``raw``, ``ci`` the interval per std, ``ci_raw`` in raw units);
        ``members`` maps it to its players; ``coassignment`` is ``{players, matrix}``.
        """
        clusters, members = {}, {}
        for label, players in self.clusters().items():
            table = self.weights.xs(label, level="cluster")
            members[str(label)] = players
            clusters[str(label)] = {name: {"per_std": float(row.per_std), "raw": float(row.raw),
                                           "ci": [float(row.per_std_low), float(row.per_std_high)],
                                           "ci_raw": [float(row.raw_low), float(row.raw_high)]}
                                    for name, row in table.iterrows()}
        return {"method": self.method, "n_clusters": self.n_clusters,
                "assignments": {p: int(k) for p, k in self.labels.items()},
                "coassignment": {"players": list(self.coassignment.index),
                                 "matrix": self.coassignment.to_numpy().tolist()},
                "clusters": clusters, "members": members,
                "k_posterior": {str(int(k)): float(v) for k, v in self.k_posterior.items()},
                "diagnostics": _plain(dict(self.diagnostics)), "settings": _plain(dict(self.settings))}

    def summary(self) -> str:
        """Give a readable report: clusters and their members, P(K), the largest weights, diagnostics."""
        lines = [f"style clustering ({self.method}): {len(self.labels)} players, {self.n_clusters} clusters",
                 "P(K): " + ", ".join(f"{int(k)}: {v:.2f}" for k, v in self.k_posterior.items() if v > 0.005)]
        for label, members in self.clusters().items():
            table = self.weights.xs(label, level="cluster")
            top = table["per_std"].abs().sort_values(ascending=False).index[:5]
            lines.append(f"cluster {label}: {', '.join(members)}")
            lines.append("  largest weights per std: " + ", ".join(
                f"{n} {table.at[n, 'per_std']:+.2f} [{table.at[n, 'per_std_low']:+.2f}, "
                f"{table.at[n, 'per_std_high']:+.2f}]" for n in top))
        lines.append("co-assignment:")
        lines.append(self.coassignment.to_string(float_format=lambda v: f"{v:.2f}"))
        for key in ("rhat_log_posterior", "rhat_n_clusters", "acceptance", "seconds", "criterion"):
            if key in self.diagnostics:
                lines.append(f"{key}: {_plain(self.diagnostics[key])}")
        lines += [f"warning: {w}" for w in self.diagnostics.get("warnings", [])]
        return "\n".join(lines)


def weights_table(samples: np.ndarray, scale: pd.DataFrame, level: float = LEVEL) -> pd.DataFrame:
    """Give the weights table of reward samples (S, K, d) per std of ``scale`` (rows: features, ``std`` column).

    Each sample is turned into raw units (θ / std) with the cells centred, then back per
    std; the table holds the sample mean and the equal-tailed interval of each.
    """
    names = list(scale.index)
    std = scale["std"].to_numpy(dtype=float)
    centring = np.stack([centre_cells(pd.Series(np.eye(len(names))[j], index=names)).to_numpy()
                         for j in range(len(names))], axis=1)  # the linear map centre_cells applies
    raw = np.einsum("ef,skf->ske", centring, np.asarray(samples, dtype=float) / std)
    per_std = raw * std
    tail = 100.0 * (1.0 - level) / 2.0
    k = raw.shape[1]
    index = pd.MultiIndex.from_product([range(k), names], names=["cluster", "feature"])
    columns = {}
    for label, values in (("per_std", per_std), ("raw", raw)):
        low, high = np.percentile(values, [tail, 100.0 - tail], axis=0)
        columns[label] = values.mean(axis=0).ravel()
        columns[f"{label}_low"], columns[f"{label}_high"] = low.ravel(), high.ravel()
    return pd.DataFrame(columns, index=index)[["per_std", "per_std_low", "per_std_high", "raw", "raw_low", "raw_high"]]


def canonical_labels(labels) -> np.ndarray:
    """Give labels renumbered 0, 1, … in order of first appearance."""
    _, first, inverse = np.unique(np.asarray(labels), return_index=True, return_inverse=True)
    order = np.argsort(np.argsort(first))
    return order[inverse.ravel()]


def coassignment_matrix(samples: np.ndarray) -> np.ndarray:
    """Give the share of samples (S, P) in which each pair of players shares a label."""
    samples = np.asarray(samples)
    out = np.zeros((samples.shape[1], samples.shape[1]))
    for row in samples:  # a loop over samples, each a (P, P) comparison
        out += row[:, None] == row[None, :]
    return out / max(len(samples), 1)


def _plain(value):
    """Give ``value`` as JSON-ready plain data (numpy unwrapped, tuples as lists)."""
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return _plain(value.tolist())
    if isinstance(value, np.generic):
        return value.item()
    return value

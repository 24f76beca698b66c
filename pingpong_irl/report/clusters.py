"""Figures of the style clustering: the co-assignment matrix and the players placed by style.

The co-assignment matrix (the posterior probability that two players share a cluster)
has its players ordered by their MAP cluster, with the clusters outlined. The style map
places each player by the first two principal components of the per-player weights
(per standard deviation, from the players' own fits), coloured by MAP cluster, so that
players of one style sit together when the clustering and the fits agree.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

from ..errors import ReportError
from .shapes import cluster_parts, weight_frame
from .style import SEQUENTIAL, colours_for, new_figure, styled


@styled
def coassignment_figure(result: Mapping, *, title: str | None = None) -> Figure:
    """Give the co-assignment matrix of a cluster result, players ordered by MAP cluster."""
    parts = cluster_parts(result)
    if parts["matrix"] is None:
        raise ReportError("cluster: field 'coassignment' is missing; expected {players, matrix}.")
    order, matrix, assignments = parts["order"], parts["matrix"], parts["assignments"]
    n = len(order)
    side = min(3.4 + 0.3 * n, 11.0)
    fig, ax = new_figure(side + 2.2, side + 0.4)
    image = ax.imshow(matrix, cmap=SEQUENTIAL, vmin=0.0, vmax=1.0, interpolation="nearest")
    labels = [f"{p} ({assignments[p]})" for p in order]
    ax.set_xticks(range(n), labels, rotation=60, ha="right", rotation_mode="anchor")
    ax.set_yticks(range(n), labels)
    ax.set_xlabel("player (MAP cluster)")
    ax.set_ylabel("player (MAP cluster)")
    ax.grid(False)
    start = 0
    for cluster in dict.fromkeys(assignments[p] for p in order):
        size = sum(assignments[p] == cluster for p in order)
        ax.add_patch(Rectangle((start - 0.5, start - 0.5), size, size, fill=False, edgecolor="white",
                               linewidth=2.2))
        start += size
    if n <= 16:
        for i in range(n):
            for j in range(n):
                ax.text(j, i, f"{matrix[i, j]:.2f}", ha="center", va="center", fontsize=7,
                        color="black" if matrix[i, j] > 0.6 else "white")
    bar = fig.colorbar(image, ax=ax, shrink=0.8)
    bar.set_label("P(same cluster) [1]")
    ax.set_title(title or f"Co-assignment by MAP cluster ({len(set(assignments.values()))} clusters)")
    return fig


@styled
def style_map_figure(player_fits: Mapping[str, Mapping], assignments: Mapping[str, str] | None = None, *,
                     k_posterior: Mapping | None = None, title: str | None = None) -> Figure:
    """Give players placed by the first two principal components of their weights, coloured by cluster.

    ``player_fits[player] = IRLResult.to_dict()``; features missing from a player's fit
    are left out of the projection (only features every player has are used). With
    ``k_posterior`` a second panel shows the posterior over the number of clusters.
    """
    from sklearn.decomposition import PCA

    frames = {p: weight_frame(fit, f"player_fits[{p}]")["per_std"] for p, fit in player_fits.items()}
    table = pd.DataFrame(frames).T.dropna(axis=1)
    if len(table) < 3 or table.shape[1] < 2:
        raise ReportError(f"player_fits: {len(table)} players with {table.shape[1]} shared features; expected "
                          f"at least 3 players with at least 2 features to place by style.")
    pca = PCA(n_components=2).fit(table.to_numpy())
    xy = pca.transform(table.to_numpy())
    clusters = {p: str((assignments or {}).get(p, "unassigned")) for p in table.index}
    colours = colours_for(sorted(set(clusters.values())))
    panels = 2 if k_posterior else 1
    fig, axes = new_figure(6.2 + 3.0 * (panels - 1), 4.6, ncols=panels, squeeze=False,
                           width_ratios=[2, 1][:panels])
    ax = axes[0][0]
    for cluster, colour in colours.items():
        pick = np.array([clusters[p] == cluster for p in table.index])
        ax.scatter(xy[pick, 0], xy[pick, 1], s=55, color=colour, edgecolor="black", linewidth=0.5,
                   label=f"cluster {cluster}", zorder=3)
    for (x, y), player in zip(xy, table.index, strict=True):
        ax.annotate(player, (x, y), xytext=(4, 4), textcoords="offset points", fontsize=8)
    share = pca.explained_variance_ratio_ * 100
    ax.set_xlabel(f"style axis 1: PC1 of per-std weights ({share[0]:.0f} % of variance) [reward units / std]")
    ax.set_ylabel(f"PC2 ({share[1]:.0f} %) [reward units / std]")
    ax.legend(loc="best")
    ax.set_title(title or f"Players by style ({table.shape[1]} features)")
    if k_posterior:
        k = sorted(int(key) for key in k_posterior)
        p = [float(k_posterior[key]) for key in sorted(k_posterior, key=int)]
        bar = axes[0][1]
        bar.bar(k, p, color="#0072B2")
        bar.set_xlabel("number of clusters k")
        bar.set_ylabel("posterior probability [1]")
        bar.set_xticks(k)
        bar.set_ylim(0, 1)
        bar.set_title("Posterior over k")
    return fig


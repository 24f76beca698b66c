"""Figure: the horizon study's curves against the planning horizon H.

Three panels share the H axis: the held-out log-likelihood of the players' shots with
its interval (higher is better), the reward difference between experts and
non-experts under the learned reward, and the held-out AUC of telling them apart
(0.5 is chance). One line per feature set; the horizon the study picked is starred.
A value the study did not compute (null) is left out of its line, not drawn as 0.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.ticker import MaxNLocator

from .shapes import horizon_blocks
from .style import colours_for, new_figure, styled

PANELS = (("loglik", "held-out log-likelihood [nats per shot]"),
          ("reward_difference", "reward difference, experts − others\n[reward units]"),
          ("auc", "held-out AUC [1]"))


@styled
def horizon_figure(result: Mapping, *, title: str | None = None) -> Figure:
    """Give the horizon curves of a horizon study result (one block or blocks by feature set)."""
    blocks = horizon_blocks(result)
    colours = colours_for(blocks)
    fig, axes = new_figure(11.0, 3.4, ncols=3)
    many = len(blocks) > 1
    for name, block in blocks.items():
        frame, best = block["frame"], block["best_horizon"]
        h = frame["horizon"].to_numpy(dtype=float)
        offset = (list(blocks).index(name) - (len(blocks) - 1) / 2) * 0.05 if many else 0.0
        for ax, (column, _) in zip(axes, PANELS, strict=True):
            y = frame[column].to_numpy(dtype=float)
            keep = np.isfinite(y)
            if not keep.any():
                continue
            ax.plot(h[keep] + offset, y[keep], marker="o", color=colours[name], label=name, linewidth=1.6)
            if column == "loglik":
                low, high = frame["loglik_low"].to_numpy(dtype=float), frame["loglik_high"].to_numpy(dtype=float)
                ci = keep & np.isfinite(low) & np.isfinite(high)
                ax.errorbar(h[ci] + offset, y[ci], yerr=[y[ci] - low[ci], high[ci] - y[ci]], fmt="none",
                            ecolor=colours[name], elinewidth=1.2, capsize=3)
            if best is not None and np.any(h[keep] == best):
                ax.plot([best + offset], y[h == best], marker="*", markersize=14, color=colours[name],
                        markeredgecolor="black", linestyle="none", zorder=5)
    for ax, (column, label) in zip(axes, PANELS, strict=True):
        ax.set_xlabel("planning horizon H [own shots]")
        ax.set_ylabel(label)
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
        if column == "auc":
            ax.axhline(0.5, color="#777777", linestyle=":", linewidth=1)
            ax.text(ax.get_xlim()[0], 0.5, " chance", va="bottom", ha="left", fontsize=7.5, color="#555555")
        if not ax.lines:
            ax.text(0.5, 0.5, "not computed", transform=ax.transAxes, ha="center", va="center", color="#777777")
    found = {}
    for ax in axes:
        for handle, label in zip(*ax.get_legend_handles_labels(), strict=True):
            found.setdefault(label, handle)
    handles = list(found.values())
    handles.append(Line2D([], [], marker="*", markersize=12, color="#777777", markeredgecolor="black",
                          linestyle="none", label="horizon picked"))
    fig.legend(handles=handles, loc="outside lower center", ncols=min(len(handles), 5))
    if title:
        fig.suptitle(title)
    return fig

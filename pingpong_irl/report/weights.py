"""Figure: reward weights with their intervals, per player and method.

One panel per method; in each, one row per feature and one marker per player. A weight
whose interval excludes 0 is a filled marker with a coloured bar; one whose interval
covers 0 is hollow with a grey bar (the data cannot tell its sign); one without an
interval (no bootstrap) is hollow with no bar. Weights are per standard deviation of the
feature, so features in different units compare.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from .shapes import CLEAR, NO_INTERVAL, UNCERTAIN, weight_frame
from .style import UNCERTAIN as GREY
from .style import colours_for, feature_label, new_figure, styled

WEIGHT_AXIS = "reward weight per feature std [reward units / std]"


@styled
def weights_figure(fits: Mapping[str, Mapping[str, Mapping]], *, features: Sequence[str] | None = None,
                   title: str | None = None) -> Figure:
    """Give the weights figure of ``fits[player][method] = IRLResult.to_dict()``.

    ``features`` limits and orders the rows (default: every feature any fit holds, in
    the documented order).
    """
    frames = {(player, method): weight_frame(fit, f"fits[{player}][{method}]")
              for player, by_method in fits.items() for method, fit in by_method.items()}
    if not frames:
        from ..errors import ReportError

        raise ReportError("fits: no fit was given; expected at least one player's fit.")
    players = list(dict.fromkeys(p for p, _ in frames))
    methods = list(dict.fromkeys(m for _, m in frames))
    names = list(features) if features is not None else _union_in_order(f.index for f in frames.values())
    colours = colours_for(players)
    height = 1.2 + 0.24 * len(names) * max(1.0, len(players) / 3.0)
    fig, axes = new_figure(min(max(3.6 * len(methods) + 1.8, 7.5), 15.0), height, ncols=len(methods),
                           sharey=True, squeeze=False)
    rows = np.arange(len(names))[::-1]  # the first feature on top
    step = 0.7 / max(len(players), 1)
    offsets = (np.arange(len(players)) - (len(players) - 1) / 2.0) * step
    for ax, method in zip(axes[0], methods, strict=True):
        for offset, player in zip(offsets, players, strict=True):
            frame = frames.get((player, method))
            if frame is None:
                continue
            frame = frame.reindex(names)
            _draw_series(ax, rows - offset, frame, colours[player])
        ax.axvline(0.0, color="#555555", linewidth=0.8, zorder=1)
        ax.set_title(method)
        ax.set_xlabel(WEIGHT_AXIS)
        ax.grid(axis="y", visible=False)
        for row in rows[1::2]:
            ax.axhspan(row - 0.5, row + 0.5, color="#f5f5f5", zorder=0, linewidth=0)
    axes[0][0].set_yticks(rows, [feature_label(n) for n in names])
    axes[0][0].set_ylim(-0.6, len(names) - 0.4)
    handles = _legend_handles(colours)
    fig.legend(handles=handles[:len(players)], loc="outside upper center", ncols=min(len(players), 6))
    fig.legend(handles=handles[len(players):], loc="outside lower center", ncols=3)
    if title:
        fig.suptitle(title)
    return fig


def _draw_series(ax, y: np.ndarray, frame, colour: str) -> None:
    """Draw one player's markers and bars in one panel."""
    status = frame["status"].to_numpy()
    x = frame["per_std"].to_numpy(dtype=float)
    low, high = frame["low"].to_numpy(dtype=float), frame["high"].to_numpy(dtype=float)
    present = np.isfinite(x)
    for kind, face, bar in ((CLEAR, colour, colour), (UNCERTAIN, "white", GREY), (NO_INTERVAL, "white", None)):
        pick = present & (status == kind)
        if not pick.any():
            continue
        if bar is not None:
            ax.hlines(y[pick], low[pick], high[pick], color=bar, linewidth=2.0, zorder=2)
        ax.plot(x[pick], y[pick], linestyle="none", marker="o", markersize=5.5, markerfacecolor=face,
                markeredgecolor=colour, markeredgewidth=1.4, zorder=3)


def _legend_handles(colours: Mapping[str, str]) -> list:
    """Give the legend: one colour per player, then what filled, hollow and bar-less markers mean."""
    handles = [Line2D([], [], linestyle="none", marker="o", color=c, label=p) for p, c in colours.items()]
    handles += [
        Line2D([0, 1], [0, 0], color="#333333", marker="o", markerfacecolor="#333333", linewidth=2,
               label="95 % interval excludes 0"),
        Line2D([0, 1], [0, 0], color=GREY, marker="o", markerfacecolor="white", markeredgecolor="#333333",
               linewidth=2, label="interval covers 0 (cannot tell)"),
        Line2D([], [], linestyle="none", marker="o", markerfacecolor="white", markeredgecolor="#333333",
               label="no interval computed"),
    ]
    return handles


def _union_in_order(indexes) -> list[str]:
    """Give every name of the indexes once, in the order met (each index is already in documented order)."""
    from ..features import FEATURE_NAMES

    seen = list(dict.fromkeys(n for index in indexes for n in index))
    return [n for n in FEATURE_NAMES if n in seen] + [n for n in seen if n not in FEATURE_NAMES]

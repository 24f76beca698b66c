"""Figure: the nine table-cell preferences as a heat map over the receiver's half of the table.

The half is drawn to scale from above, seen from the hitter's end: the net at the
bottom, the receiver's end line at the top, the receiver's forehand on the hitter's
left for a right-handed receiver (on the right for a left-handed one). Each cell is
coloured by its centred weight in raw units (the reward of a ball landing there against
the average cell); a cell whose interval covers 0 is hatched and says "cannot tell".
"""

from __future__ import annotations

from collections.abc import Mapping

import matplotlib
import numpy as np
from matplotlib.cm import ScalarMappable
from matplotlib.colors import TwoSlopeNorm
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

from ..errors import ReportError
from ..table import HALF_LENGTH, HALF_WIDTH, NET_HEIGHT, NET_OVERHANG, TABLE_WIDTH
from .shapes import CLEAR, NO_INTERVAL, UNCERTAIN, cell_grid
from .style import DIVERGING, new_figure, styled

DEPTH_WORDS = ("short", "mid", "long")
SIDE_WORDS = ("forehand", "middle", "backhand")
CELL_AXIS = "cell weight, centred [reward units]"


@styled
def cell_map_figure(fits: Mapping[str, Mapping], *, handedness: Mapping[str, str | None] | None = None,
                    title: str | None = None) -> Figure:
    """Give one table-half heat map per fit (``fits[label] = IRLResult.to_dict()``), on one colour scale.

    ``handedness[label]`` is the receivers' hand the half is drawn for ('right' or
    'left'; default right, said in the panel).
    """
    grids = {}
    for label, fit in fits.items():
        grid = cell_grid(fit, f"fits[{label}]")
        if grid is not None:
            grids[label] = grid
    if not grids:
        raise ReportError("fits: no fit holds the nine cell weights; expected at least one with cell_* features.")
    finite = np.concatenate([g[0][np.isfinite(g[0])] for g in grids.values()])
    limit = float(np.abs(finite).max()) if finite.size and np.abs(finite).max() > 0 else 1.0
    norm = TwoSlopeNorm(vcenter=0.0, vmin=-limit, vmax=limit)
    ncols = min(len(grids), 4)
    nrows = -(-len(grids) // ncols)
    fig, axes = new_figure(2.75 * ncols + 0.9, 3.5 * nrows + 0.3, ncols=ncols, nrows=nrows, squeeze=False)
    image = None
    for ax, (label, (values, status)) in zip(axes.flat, grids.items(), strict=False):
        hand = (handedness or {}).get(label) or "right"
        image = draw_half(ax, values, status, norm, hand)
        ax.set_title(f"{label}\n(for a {hand}-handed receiver)", fontsize=9.5)
    for ax in list(axes.flat)[len(grids):]:
        ax.set_visible(False)
    bar = fig.colorbar(image, ax=axes, shrink=0.8, pad=0.02)
    bar.set_label(CELL_AXIS)
    if title:
        fig.suptitle(title)
    return fig


def draw_half(ax, values: np.ndarray, status: np.ndarray, norm, handedness: str = "right"):
    """Draw the receiver's half with its nine coloured cells on ``ax``; give their colour mapping (for a bar).

    ``values`` and ``status`` are 3 × 3 (depth short→long × side forehand→backhand).
    """
    if handedness not in ("right", "left"):
        raise ReportError(f"handedness: expected 'right' or 'left', got {handedness!r}.")
    third_x, third_y = HALF_LENGTH / 3.0, TABLE_WIDTH / 3.0
    cmap = matplotlib.colormaps[DIVERGING]
    # A right-handed receiver's forehand is +y; seen from the hitter's end, +y is on the left.
    forehand_sign = 1.0 if handedness == "right" else -1.0
    for depth in range(3):
        for side in range(3):
            near = forehand_sign * (HALF_WIDTH - side * third_y)
            far = forehand_sign * (HALF_WIDTH - (side + 1) * third_y)
            left, bottom, centre = min(near, far), depth * third_x, (near + far) / 2.0
            kind, value = status[depth, side], values[depth, side]
            face = cmap(norm(value)) if np.isfinite(value) else "#dddddd"
            ax.add_patch(Rectangle((left, bottom), third_y, third_x, facecolor=face, edgecolor="none", zorder=1))
            if kind == UNCERTAIN:
                ax.add_patch(Rectangle((left, bottom), third_y, third_x, fill=False, hatch="///",
                                       edgecolor="#8a8a8a", linewidth=0, zorder=2))
            text = "left out" if not np.isfinite(value) else f"{value:+.2f}"
            if kind == UNCERTAIN:
                text += "\ncannot tell"
            elif kind == NO_INTERVAL and np.isfinite(value):
                text += "\nno interval"
            strong = np.isfinite(value) and abs(norm(value) - 0.5) > 0.33 and kind == CLEAR
            ax.text(centre, bottom + third_x / 2, text, ha="center", va="center", fontsize=8,
                    color="white" if strong else "black", zorder=4,
                    bbox=None if kind == CLEAR else dict(boxstyle="round,pad=0.15", facecolor="white",
                                                         edgecolor="none", alpha=0.8))
    _table_lines(ax)
    ax.set_xlim(HALF_WIDTH + NET_OVERHANG + 0.02, -HALF_WIDTH - NET_OVERHANG - 0.02)  # +y on the left
    ax.set_ylim(-0.12, HALF_LENGTH + 0.05)
    ax.set_xticks([forehand_sign * (HALF_WIDTH - (i + 0.5) * third_y) for i in range(3)], SIDE_WORDS)
    ax.tick_params(axis="x", length=0)
    ax.set_yticks([(i + 0.5) * third_x for i in range(3)], DEPTH_WORDS, rotation=90, va="center")
    ax.tick_params(axis="y", length=0)
    ax.set_xlabel(f"across [{TABLE_WIDTH:.3f} m]")
    ax.set_ylabel(f"net → end line [{HALF_LENGTH:.2f} m]")
    ax.grid(False)
    for spine in ax.spines.values():
        spine.set_visible(False)
    return ScalarMappable(norm=norm, cmap=cmap)


def _table_lines(ax) -> None:
    """Draw the side lines, end line, centre line, cell grid and the net (with its posts' overhang)."""
    w, length = HALF_WIDTH, HALF_LENGTH
    line = dict(color="#222222", linewidth=2.2, zorder=3, solid_capstyle="butt")
    ax.plot([w, w, -w, -w], [0.0, length, length, 0.0], **line)  # side lines and end line
    ax.plot([0.0, 0.0], [0.0, length], color="#222222", linewidth=0.8, zorder=3)  # centre line
    for k in (1, 2):
        ax.plot([-w, w], [k * length / 3] * 2, color="#444444", linewidth=0.8, linestyle=(0, (4, 3)), zorder=3)
        ax.plot([w - k * 2 * w / 3] * 2, [0.0, length], color="#444444", linewidth=0.8, linestyle=(0, (4, 3)),
                zorder=3)
    reach = w + NET_OVERHANG
    ax.plot([-reach, reach], [0.0, 0.0], color="#111111", linewidth=4.0, zorder=4, solid_capstyle="butt")
    ax.text(0.0, -0.07, f"net ({NET_HEIGHT * 100:.2f} cm high)", ha="center", va="center", fontsize=7.5,
            color="#111111")

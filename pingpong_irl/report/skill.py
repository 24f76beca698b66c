"""Figure: the skill study's per-player scores against the decision threshold.

One row per player, sorted by score, with the score's interval. The colour is the
player's label (expert or novice), the marker the class the study predicted (circle:
expert, square: novice, cross: none), so a misclassified player is a blue square or
an orange circle. The dashed line is the threshold; the title gives accuracy and AUC.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from .shapes import skill_frame
from .style import LABEL_COLOURS, UNCERTAIN, new_figure, styled

MARKERS = {"expert": "o", "novice": "s"}
SCORE_AXIS = ("skill score: held-out value per shot under the expert-vs-novice reward, minus the threshold\n"
              "[scale of each fit: its training novices 0, experts 1]")


@styled
def skill_figure(result: Mapping, *, score_axis: str = SCORE_AXIS, title: str | None = None) -> Figure:
    """Give the per-player score figure of a classify result."""
    frame = skill_frame(result).sort_values("score")
    fig, ax = new_figure(7.5, 1.3 + 0.32 * len(frame))
    y = np.arange(len(frame))
    for row, (_, entry) in zip(y, frame.iterrows(), strict=True):
        colour = LABEL_COLOURS.get(entry["label"], UNCERTAIN)
        if np.isfinite(entry["low"]) and np.isfinite(entry["high"]):
            ax.hlines(row, entry["low"], entry["high"], color=colour, linewidth=2.0, alpha=0.8)
        ax.plot(entry["score"], row, linestyle="none", marker=MARKERS.get(entry["predicted"], "X"),
                markersize=7.5, color=colour, markeredgecolor="black", markeredgewidth=0.6, zorder=3)
    threshold = result.get("threshold")
    if threshold is not None:
        ax.axvline(float(threshold), color="#333333", linestyle="--", linewidth=1.1)
    ax.set_yticks(y, list(frame.index))
    ax.set_ylim(-0.7, len(frame) - 0.3)
    ax.grid(axis="y", visible=False)
    ax.set_xlabel(score_axis)
    handles = [Line2D([], [], color=c, linewidth=2.5, label=f"label: {k}") for k, c in LABEL_COLOURS.items()]
    handles += [Line2D([], [], linestyle="none", marker=m, color="#666666", markeredgecolor="black",
                       label=f"predicted {k}") for k, m in MARKERS.items()]
    if threshold is not None:
        handles.append(Line2D([], [], color="#333333", linestyle="--", label=f"threshold {float(threshold):+.3g}"))
    fig.legend(handles=handles, loc="outside lower center", ncols=min(len(handles), 5))
    parts = [f"{name} {float(result[key]):.2f}" for name, key in (("accuracy", "accuracy"), ("AUC", "auc"))
             if result.get(key) is not None]
    ax.set_title(title or ("Skill classification, leave-one-player-out" + (f" ({', '.join(parts)})" if parts
                                                                           else "")))
    return fig

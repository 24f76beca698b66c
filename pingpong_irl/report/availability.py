"""Figure: what each dataset can and cannot supply, and what its loader dropped.

Left, one row per dataset and one column per documented feature: a filled square where
the dataset supplies the feature, a grey cross where it cannot. Right, the source
records each loader dropped, by reason. Inputs are load reports
(``LoadReport.to_dict()``) or feature availability reports
(``StrokeFeatures.report()``), by dataset name.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from ..errors import ReportError
from ..features import FEATURE_NAMES
from .style import OKABE_ITO, UNCERTAIN, new_figure, styled


def availability(report: Mapping, where: str = "report") -> dict:
    """Give a dataset's ``available`` and ``unavailable`` features and its ``dropped`` counts from either report."""
    if "unavailable_features" in report:
        unavailable = dict(report["unavailable_features"])
    elif "unavailable" in report:
        unavailable = dict(report["unavailable"])
    else:
        raise ReportError(f"{where}: field 'unavailable_features' (or 'unavailable') is missing; expected a load "
                          f"report or a feature report.")
    available = [n for n in FEATURE_NAMES if n not in unavailable]
    return {"available": available, "unavailable": unavailable, "dropped": dict(report.get("dropped") or {}),
            "rows_read": report.get("rows_read"), "strokes": report.get("strokes")}


@styled
def availability_figure(reports: Mapping[str, Mapping], *, title: str | None = None) -> Figure:
    """Give the availability grid and the dropped-records bars of ``reports[dataset]``."""
    if not reports:
        raise ReportError("reports: none was given; expected at least one dataset's report.")
    parts = {name: availability(r, f"reports[{name}]") for name, r in reports.items()}
    names = list(parts)
    dropped = [(name, reason, count) for name in names for reason, count in parts[name]["dropped"].items()]
    fig, (grid, bars) = new_figure(12.0, 2.3 + 0.32 * max(len(names), len(dropped) * 0.8), ncols=2,
                                   width_ratios=[1.7, 1.0])
    for row, name in enumerate(names):
        ok = np.array([f in parts[name]["available"] for f in FEATURE_NAMES])
        cols = np.arange(len(FEATURE_NAMES))
        grid.scatter(cols[ok], np.full(ok.sum(), row), marker="s", s=70, color=OKABE_ITO[2], gid="available")
        grid.scatter(cols[~ok], np.full((~ok).sum(), row), marker="x", s=55, color=UNCERTAIN, linewidths=2,
                     gid="unavailable")
    grid.set_xticks(range(len(FEATURE_NAMES)), FEATURE_NAMES, rotation=60, ha="right", rotation_mode="anchor")
    grid.set_yticks(range(len(names)), [_row_label(n, parts[n]) for n in names])
    grid.set_ylim(len(names) - 0.5, -0.5)
    grid.set_xlim(-0.6, len(FEATURE_NAMES) - 0.4)
    grid.grid(False)
    grid.set_title("Features each dataset supplies [documented feature names]", pad=24)
    grid.legend(handles=[Line2D([], [], marker="s", linestyle="none", color=OKABE_ITO[2], label="available"),
                         Line2D([], [], marker="x", linestyle="none", color=UNCERTAIN, markeredgewidth=2,
                                label="cannot be supplied")],
                loc="lower left", bbox_to_anchor=(0.0, 1.06), ncols=2, borderaxespad=0.0)
    if dropped:
        y = np.arange(len(dropped))
        bars.barh(y, [c for _, _, c in dropped], color=OKABE_ITO[5])
        bars.set_yticks(y, [_wrap(f"{n}: {r}") for n, r, _ in dropped], fontsize=7.5)
        bars.invert_yaxis()
        for yi, (_, _, count) in zip(y, dropped, strict=True):
            bars.annotate(f"{count}", (count, yi), xytext=(3, 0), textcoords="offset points", va="center",
                          fontsize=7.5)
    else:
        bars.text(0.5, 0.5, "no records dropped", transform=bars.transAxes, ha="center", va="center",
                  color="#555555")
        bars.set_yticks([])
    bars.set_xlabel("source records dropped [count]")
    bars.set_title("Dropped by the loader, by reason")
    if title:
        fig.suptitle(title)
    return fig


def _row_label(name: str, part: Mapping) -> str:
    """Give a dataset's row label: its name and, when known, records read → strokes kept."""
    if part.get("rows_read") is not None and part.get("strokes") is not None:
        return f"{name}\n{part['rows_read']} records → {part['strokes']} strokes"
    if part.get("strokes") is not None:
        return f"{name}\n{part['strokes']} strokes"
    return name


def _wrap(text: str, width: int = 38) -> str:
    """Wrap a long reason onto lines of about ``width`` characters."""
    import textwrap

    return "\n".join(textwrap.wrap(text, width)) or text

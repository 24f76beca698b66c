"""Figures and the self-contained HTML report of what players prefer (docs/design.md §6, the feature preference report).

Figure functions take the plain result dictionaries the fits and studies write (their
JSON), give matplotlib figures, and share one colour-blind-safe style; :func:`build_report`
and :func:`write_report` make the page and its folder.
"""

from .availability import availability_figure
from .build import Report, build_report, write_report
from .cells import cell_map_figure
from .clusters import coassignment_figure, style_map_figure
from .horizons import horizon_figure
from .page import PageFigure, render_page
from .rallies import example_rallies, rally_figure
from .skill import skill_figure
from .style import png_bytes, save_png
from .weights import weights_figure
from .words import data_limits, describe_player, feature_statement, fit_statements

__all__ = [
    "build_report", "write_report", "Report", "render_page", "PageFigure",
    "weights_figure", "cell_map_figure", "horizon_figure", "skill_figure", "coassignment_figure",
    "style_map_figure", "rally_figure", "example_rallies", "availability_figure",
    "describe_player", "fit_statements", "feature_statement", "data_limits",
    "png_bytes", "save_png",
]

"""The self-contained HTML page: figures embedded as base64 PNG, inline CSS, no network, no JavaScript.

:func:`render_page` fills the Jinja2 template shipped with the package
(``templates/report.html.j2``) from plain data: the sections a report has (players,
preferences, availability, horizons, skill, clusters, rallies). A section whose result
was not given is left out; the template escapes every text it is handed.
"""

from __future__ import annotations

import base64
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from matplotlib.figure import Figure

from .style import png_bytes

TEMPLATE = "report.html.j2"


@dataclass(frozen=True)
class PageFigure:
    """One figure of the page: its file name stem, caption and PNG bytes."""

    name: str
    """File stem (the PNG is ``figures/<name>.png``) and the image's id on the page."""
    caption: str
    png: bytes = field(repr=False)

    @classmethod
    def of(cls, name: str, caption: str, figure: Figure) -> PageFigure:
        """Give the page figure of a matplotlib figure."""
        return cls(name, caption, png_bytes(figure))

    @property
    def data_uri(self) -> str:
        """Give the PNG as a ``data:`` URI, so that the page needs no other file."""
        return "data:image/png;base64," + base64.b64encode(self.png).decode("ascii")

    @property
    def file_name(self) -> str:
        """Give the figure's file name in the output folder."""
        return f"figures/{self.name}.png"


@dataclass(frozen=True)
class Table:
    """A table for the page: column headers and rows of cells (numbers are formatted and right-aligned)."""

    columns: Sequence[str]
    rows: Sequence[Sequence[Any]]
    caption: str = ""


def render_page(*, title: str, overview: Mapping[str, Any], sections: Sequence[Mapping[str, Any]],
                limits: Sequence[str] = (), footer: str = "") -> str:
    """Give the page's HTML.

    Each section is a mapping with ``id``, ``title`` and any of ``paragraphs`` (list of
    text), ``bullets`` (list of text), ``tables`` (list of :class:`Table`) and
    ``figures`` (list of :class:`PageFigure`); ``limits`` are the sentences on what the
    data cannot say.
    """
    template = _environment().get_template(TEMPLATE)
    return template.render(title=title, overview=overview, sections=list(sections), limits=list(limits),
                           footer=footer)


def format_number(value: Any, digits: int = 3) -> str:
    """Give a number for a table cell ('–' for missing), other values as text."""
    import math

    if value is None:
        return "–"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            return "–"
        return f"{value:.{digits}f}" if abs(value) < 1e4 else f"{value:.{digits}g}"
    return str(value)


def _environment():
    from jinja2 import Environment, PackageLoader, StrictUndefined, select_autoescape

    environment = Environment(loader=PackageLoader("pingpong_irl.report", "templates"),
                              autoescape=select_autoescape(["html", "j2"], default_for_string=True),
                              undefined=StrictUndefined, trim_blocks=True, lstrip_blocks=True)
    environment.filters["number"] = format_number
    return environment

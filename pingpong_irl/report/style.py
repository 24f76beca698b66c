"""The one look of every figure: the Agg backend, a colour-blind-safe palette, PNG output.

Colours come from the Okabe–Ito palette (Okabe & Ito 2008, "Color Universal Design"),
which stays distinguishable under the common colour-vision deficiencies; diverging maps
use matplotlib's ``PuOr`` (ColorBrewer), which is colour-blind safe too. Every figure is
made with :func:`new_figure` so that it carries this style whatever the caller's
matplotlib settings, and is turned into PNG bytes or a file by :func:`png_bytes` /
:func:`save_png`.
"""

from __future__ import annotations

import io
import os
from collections.abc import Iterable
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # figures are files, never windows: no display is needed

import matplotlib.pyplot as plt  # noqa: E402  (after choosing the backend)
from matplotlib.figure import Figure  # noqa: E402

OKABE_ITO = ("#0072B2", "#E69F00", "#009E73", "#CC79A7", "#56B4E9", "#D55E00", "#F0E442", "#000000")
"""Okabe–Ito colours, most distinct first (blue, orange, green, pink, sky, vermilion, yellow, black)."""
UNCERTAIN = "#999999"
"""Grey of estimates whose interval covers 0 (and of unavailable entries)."""
DIVERGING = "PuOr"
"""Colour map of signed quantities (weights): orange negative, purple positive."""
SEQUENTIAL = "cividis"
"""Colour map of probabilities and counts (perceptually uniform, colour-blind safe)."""
LABEL_COLOURS = {"expert": OKABE_ITO[0], "novice": OKABE_ITO[1]}
"""Colours of the skill labels."""
DPI = 110
"""Resolution of the PNG files [dots per inch]."""

RC = {
    "font.size": 9.5,
    "axes.titlesize": 10.5,
    "axes.labelsize": 9.5,
    "legend.fontsize": 8.5,
    "xtick.labelsize": 8.5,
    "ytick.labelsize": 8.5,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "axes.grid": True,
    "grid.color": "#e3e3e3",
    "grid.linewidth": 0.6,
    "axes.axisbelow": True,
    "axes.prop_cycle": matplotlib.cycler(color=list(OKABE_ITO)),
    "figure.facecolor": "white",
    "savefig.facecolor": "white",
    "legend.frameon": False,
}
"""Matplotlib settings every figure is drawn with."""


def colour(i: int) -> str:
    """Give the ``i``-th palette colour (cycling after eight)."""
    return OKABE_ITO[i % len(OKABE_ITO)]


def colours_for(names: Iterable[str]) -> dict[str, str]:
    """Give each name (in order) its palette colour."""
    return {name: colour(i) for i, name in enumerate(names)}


def new_figure(width_in: float, height_in: float, **subplots) -> tuple[Figure, object]:
    """Give a styled figure of ``width_in`` × ``height_in`` inches and its axes (``plt.subplots`` arguments).

    The figure is detached from pyplot's list of open figures, so making many of them
    in a long run does not keep them all in memory.
    """
    with matplotlib.rc_context(RC):
        fig, axes = plt.subplots(figsize=(width_in, height_in), layout="constrained", **subplots)
    plt.close(fig)
    return fig, axes


def styled(function):
    """Run a figure-drawing function under the project's matplotlib settings."""
    import functools

    @functools.wraps(function)
    def wrapper(*args, **kwargs):
        with matplotlib.rc_context(RC):
            return function(*args, **kwargs)
    return wrapper


def png_bytes(fig: Figure) -> bytes:
    """Give the figure as PNG bytes."""
    buffer = io.BytesIO()
    with matplotlib.rc_context(RC):
        fig.savefig(buffer, format="png", dpi=DPI)
    return buffer.getvalue()


def save_png(fig: Figure, path: str | os.PathLike) -> Path:
    """Write the figure as a PNG file and give its path."""
    path = Path(path)
    path.write_bytes(png_bytes(fig))
    return path


def feature_label(name: str) -> str:
    """Give a feature's axis label with its unit, e.g. ``edge_side [m]``."""
    from ..features import FEATURES

    info = FEATURES.get(name)
    return f"{name} [{info.unit}]" if info is not None else name

"""Figure: one rally drawn from above and from the side, from its strokes and (when given) its ball track.

From the stroke rows alone each stroke is a straight segment from its hit point to its
first bounce on the receiver's half (the flight between them is not in a stroke table,
so it is drawn dashed and said to be a segment); a stroke that never bounced (net, out)
is an arrow along its launch direction. With a ball track (the TT3D layout that
``pingpong-irl simulate --tracks`` writes: X across, Y along, Z up; project frame
x = Y, y = −X, z = Z) the measured path is drawn, coloured by who hit it.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from ..errors import ReportError
from ..table import HALF_LENGTH, HALF_WIDTH, NET_HEIGHT, NET_OVERHANG
from .style import colours_for, new_figure, styled

ARROW_S = 0.08
"""Length of a failed stroke's launch arrow, as the distance flown in this many seconds [s]."""
TRACK_COLUMNS = ("match_id", "rally_id", "Timestamp", "X", "Y", "Z")


def example_rallies(strokes: pd.DataFrame, n: int = 3) -> list[tuple[str, str]]:
    """Give up to ``n`` (match_id, rally_id) worth drawing: a typical rally, a long one, one won outright.

    Typical is the length nearest the median, long the length nearest the 90th
    percentile (the very longest rallies draw as a tangle), won outright the rally
    ending in a winner nearest the median length. Deterministic: ties go to the rally
    that comes first in the table.
    """
    keys = strokes[["match_id", "rally_id"]].astype(str)
    grouped = strokes.assign(_m=keys["match_id"], _r=keys["rally_id"]).groupby(["_m", "_r"], sort=False)
    table = pd.DataFrame({"length": grouped.size(),
                          "last": grouped["outcome"].last().astype(str)}).reset_index()
    table["order"] = np.arange(len(table))
    median, long = table["length"].quantile([0.5, 0.9], interpolation="nearest")
    rankings = [table.assign(gap=(table["length"] - median).abs()),
                table.assign(gap=(table["length"] - long).abs()),
                table[table["last"] == "winner"].assign(gap=lambda t: (t["length"] - median).abs())]
    picks: list[int] = []
    for ranking in rankings * 2:  # a second round fills up when a kind has no rally left
        for index in ranking.sort_values(["gap", "order"], kind="stable").index:
            if int(index) not in picks:
                picks.append(int(index))
                break
        if len(picks) >= n:
            break
    return [(table.at[i, "_m"], table.at[i, "_r"]) for i in picks[:n]]


@styled
def rally_figure(strokes: pd.DataFrame, match_id: str, rally_id: str, tracks: pd.DataFrame | None = None,
                 *, title: str | None = None) -> Figure:
    """Give the rally (``match_id``, ``rally_id``) from above and from the side, in the project frame."""
    rows = strokes[(strokes["match_id"].astype(str) == str(match_id))
                   & (strokes["rally_id"].astype(str) == str(rally_id))].sort_values("stroke_index")
    if rows.empty:
        raise ReportError(f"strokes: no rally '{rally_id}' in match '{match_id}'; expected one of the table's.")
    track = _track_of(tracks, match_id, rally_id) if tracks is not None else None
    colours = colours_for(sorted(set(rows["hitter"].astype(str))))
    fig, (top, side) = new_figure(10.0, 6.6, nrows=2, height_ratios=[1.25, 1.0])
    _draw_table_top(top)
    _draw_table_side(side)
    hitter = rows["hitter"].astype(str).to_numpy()
    if track is not None:
        for piece, player in zip(_pieces(track, rows["t_hit"].to_numpy(dtype=float)), hitter, strict=True):
            top.plot(piece["x"], piece["y"], color=colours[player], linewidth=1.4)
            side.plot(piece["x"], piece["z"], color=colours[player], linewidth=1.4)
    for (_, stroke), player in zip(rows.iterrows(), hitter, strict=True):
        _draw_stroke(top, side, stroke, colours[player], segment=track is None)
    how = "ball track" if track is not None else "strokes: straight hit → bounce segments (flight not recorded)"
    handles = [Line2D([], [], color=c, linewidth=2, label=p) for p, c in colours.items()]
    handles += [Line2D([], [], linestyle="none", marker="o", color="#555555", label="hit (stroke number)"),
                Line2D([], [], linestyle="none", marker="x", color="#555555", markeredgewidth=2, label="bounce")]
    fig.legend(handles=handles, loc="outside lower center", ncols=len(handles))
    last = rows.iloc[-1]
    winner = str(last["rally_winner"]) if str(last["rally_winner"]) not in ("", "nan", "None") else "unknown"
    top.set_title(title or f"{match_id} / {rally_id}: {len(rows)} strokes, last {last['outcome']}, "
                           f"won by {winner} — from above")
    side.set_title(f"from the side ({how})")
    return fig


# --- drawing ---------------------------------------------------------------------------

def _draw_stroke(top, side, stroke: pd.Series, colour: str, *, segment: bool) -> None:
    """Draw one stroke's hit, bounce and (without a track) the segment or launch arrow between."""
    hx, hy, hz = (float(stroke[c]) for c in ("hit_x", "hit_y", "hit_z"))
    bx, by = float(stroke["bounce_x"]), float(stroke["bounce_y"])
    if not (np.isfinite(hx) and np.isfinite(hy)):
        return
    number = int(stroke["stroke_index"])
    for ax, (x, y) in ((top, (hx, hy)), (side, (hx, hz))):
        if np.isfinite(y):
            ax.plot(x, y, marker="o", color=colour, markersize=6, markeredgecolor="black", markeredgewidth=0.5,
                    zorder=5)
            ax.annotate(str(number), (x, y), xytext=(3, 4), textcoords="offset points", fontsize=7.5, zorder=6)
    if np.isfinite(bx) and np.isfinite(by):
        top.plot(bx, by, marker="x", color=colour, markersize=7, markeredgewidth=2, zorder=5)
        side.plot(bx, 0.0, marker="x", color=colour, markersize=7, markeredgewidth=2, zorder=5)
        if segment:
            top.plot([hx, bx], [hy, by], color=colour, linestyle="--", linewidth=1.2)
            if np.isfinite(hz):
                side.plot([hx, bx], [hz, 0.0], color=colour, linestyle="--", linewidth=1.2)
    elif segment:
        v = np.array([float(stroke[c]) for c in ("vx", "vy", "vz")]) * ARROW_S
        if np.all(np.isfinite(v)):
            top.annotate("", (hx + v[0], hy + v[1]), (hx, hy), arrowprops=dict(arrowstyle="->", color=colour))
            if np.isfinite(hz):
                side.annotate("", (hx + v[0], hz + v[2]), (hx, hz), arrowprops=dict(arrowstyle="->", color=colour))
            top.annotate(str(stroke["outcome"]), (hx + v[0], hy + v[1]), fontsize=7.5, color=colour)


def _draw_table_top(ax) -> None:
    """Draw the playing surface from above: outline, centre line, net with its overhang."""
    ax.add_patch(_rect(-HALF_LENGTH, -HALF_WIDTH, 2 * HALF_LENGTH, 2 * HALF_WIDTH, "#e8f1f8"))
    ax.plot([-HALF_LENGTH, HALF_LENGTH, HALF_LENGTH, -HALF_LENGTH, -HALF_LENGTH],
            [-HALF_WIDTH, -HALF_WIDTH, HALF_WIDTH, HALF_WIDTH, -HALF_WIDTH], color="#333333", linewidth=1.5)
    ax.plot([-HALF_LENGTH, HALF_LENGTH], [0, 0], color="#999999", linewidth=0.7)
    reach = HALF_WIDTH + NET_OVERHANG
    ax.plot([0, 0], [-reach, reach], color="#111111", linewidth=2.5)
    ax.set_aspect("equal")
    ax.set_xlim(-2.6, 2.6)
    ax.set_ylim(-1.25, 1.25)
    ax.set_xlabel("x, along the table [m]")
    ax.set_ylabel("y, across [m]")


def _draw_table_side(ax) -> None:
    """Draw the table from the side: the surface at z = 0 and the net at x = 0."""
    ax.add_patch(_rect(-HALF_LENGTH, -0.05, 2 * HALF_LENGTH, 0.05, "#c9d9e6"))
    ax.plot([-HALF_LENGTH, HALF_LENGTH], [0, 0], color="#333333", linewidth=1.5)
    ax.plot([0, 0], [0, NET_HEIGHT], color="#111111", linewidth=2.5)
    ax.set_aspect("equal")
    ax.set_xlim(-2.6, 2.6)
    ax.set_ylim(-0.08, 0.9)
    ax.set_xlabel("x, along the table [m]")
    ax.set_ylabel("z, above the surface [m]")


def _rect(x: float, y: float, width: float, height: float, colour: str):
    from matplotlib.patches import Rectangle

    return Rectangle((x, y), width, height, facecolor=colour, edgecolor="none", zorder=0)


# --- tracks ----------------------------------------------------------------------------

def _track_of(tracks: pd.DataFrame, match_id: str, rally_id: str) -> pd.DataFrame | None:
    """Give one rally's ball samples in the project frame (t, x, y, z), or None when the track lacks it."""
    missing = [c for c in TRACK_COLUMNS if c not in tracks.columns]
    if missing:
        raise ReportError(f"tracks: column '{missing[0]}' is missing; expected the TT3D layout "
                          f"({', '.join(TRACK_COLUMNS)}).")
    rows = tracks[(tracks["match_id"].astype(str) == str(match_id))
                  & (tracks["rally_id"].astype(str) == str(rally_id))].sort_values("Timestamp")
    if rows.empty:
        return None
    return pd.DataFrame({"t": rows["Timestamp"].to_numpy(dtype=float), "x": rows["Y"].to_numpy(dtype=float),
                         "y": -rows["X"].to_numpy(dtype=float), "z": rows["Z"].to_numpy(dtype=float)})


def _pieces(track: pd.DataFrame, t_hit: np.ndarray) -> list[pd.DataFrame]:
    """Split a rally's track at the hits: piece i runs from hit i to hit i + 1 (both ends kept, so they join).

    Samples before the first hit belong to the first piece.
    """
    t = track["t"].to_numpy()
    bounds = np.searchsorted(t, t_hit, side="left")
    bounds[0] = 0
    ends = np.append(bounds[1:] + 1, len(t))
    return [track.iloc[start:end] for start, end in zip(bounds, ends, strict=True)]

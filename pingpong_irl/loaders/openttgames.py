"""OpenTTGames event JSON (stroke-identification markup) → stroke table.

Each file maps video frames (120 fps) to events: ``bounce``, ``net`` (the ball crossing
the net), a stroke label ``<left|right>_<forehand|backhand>_<technique> <lean> <feet>``,
an outcome ``<left|right>_<out|net|winner|double_bounce|miss_on_own_side|not_hitting_ball>``,
or bookkeeping (``empty_event``, ``point``, ``other``, ``play``, ``pause``). A serve starts a
rally and the first outcome after it ends it. Players are the ``left`` and ``right`` sides
of the video (the source gives no names), so player ids are ``<match_id>/left`` and
``<match_id>/right``.

Ball positions in the source are pixels, which are not table coordinates: bounce
positions are only filled when the caller gives the video's ball markup and a
homography from image pixels to the table plane (project frame, metres).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pandas as pd

from ..errors import LoaderError
from ._common import bounce_on_table, expand_paths, read_json
from .report import Counter, LoadResult, finish

SOURCE = "openttgames"
DEFAULT_FRAME_RATE = 120.0
"""Frames per second of the OpenTTGames videos."""
OUTCOME_KINDS = ("out", "net", "winner", "double_bounce", "miss_on_own_side", "not_hitting_ball")
OUTCOME_RULE = (
    "an outcome event '<side>_<kind>' names the side that lost the rally; when that is the last stroke's "
    "hitter, the stroke failed ('net' for kind net, else 'out'); when it is the receiver, the last stroke is "
    "a 'winner', except that a receiver's own net/out becomes a failed stroke of the receiver (no technique "
    "label, t_hit at the outcome's frame); a rally without an outcome event has an 'unknown' end, no winner")

_STROKE = r"^(left|right)_(forehand|backhand)_([a-z]+)(?:\s+(\S+))?(?:\s+(\S+))?\s*$"
_OUTCOME = rf"^(left|right)_({'|'.join(OUTCOME_KINDS)})\s*$"


def load_openttgames(paths: str | os.PathLike | list, *, frame_rate: float = DEFAULT_FRAME_RATE,
                     ball_markup: str | os.PathLike | None = None,
                     homography: np.ndarray | None = None) -> LoadResult:
    """Give the strokes of OpenTTGames event JSON files (files or folders of ``*.json``) and the report.

    ``frame_rate`` [frames/s] turns frames into seconds. With ``ball_markup`` (the video's
    ``{frame: {"x": u, "y": v}}`` ball pixels) and ``homography`` (3 × 3, pixels → table
    plane in the project frame, metres) the receiver-half bounces get positions; both are
    needed, and only one events file may be loaded with them.
    """
    if not (isinstance(frame_rate, (int, float)) and np.isfinite(frame_rate) and frame_rate > 0):
        raise LoaderError(f"frame_rate: expected a positive number of frames per second, got {frame_rate!r}.")
    files = expand_paths(paths, ("*.json",), "OpenTTGames events JSON")
    mapping = _homography(homography, ball_markup, files)
    frames, dropped, flagged, notes, rows = [], Counter(), Counter(), [], 0
    for path in files:
        events = _read_events(path)
        rows += len(events)
        frames.append(_strokes(events, path, frame_rate, mapping, dropped, flagged, notes))
    strokes = pd.concat(frames, ignore_index=True)
    if strokes.duplicated(["match_id", "rally_id", "stroke_index"]).any():
        raise LoaderError(f"{files[0]}: two input files have the same name; expected one file per video.")
    notes = [OUTCOME_RULE, "player ids are the video sides; positions in pixels are not table coordinates",
             *dict.fromkeys(notes)]
    settings = {"frame_rate": float(frame_rate), "homography": mapping is not None}
    return finish(strokes, source=SOURCE, files=[str(f) for f in files], rows_read=rows, dropped=dropped,
                  flagged=flagged, notes=notes, settings=settings)


# --- helpers -------------------------------------------------------------------------

def _read_events(path: Path) -> pd.DataFrame:
    """Read a ``{frame: label}`` JSON into frames (int) and labels, sorted by frame."""
    data = read_json(path, "OpenTTGames events JSON")
    if not isinstance(data, dict) or not data:
        raise LoaderError(f"{path}: expected a JSON object mapping frame numbers to event labels.")
    keys = pd.Series(list(data.keys()), dtype=object).astype(str).str.strip()
    bad = ~keys.str.fullmatch(r"\d{1,9}")
    if bad.any():
        raise LoaderError(f"{path}: key {keys[bad].iloc[0]!r}: expected a frame number.")
    labels = pd.Series(list(data.values()), dtype=object)
    not_text = ~labels.map(lambda v: isinstance(v, str))
    if not_text.any():
        raise LoaderError(f"{path}: frame {keys[not_text].iloc[0]}: expected an event label (text), "
                          f"got {labels[not_text].iloc[0]!r}.")
    events = pd.DataFrame({"frame": keys.astype(np.int64), "label": labels.astype(str).str.strip().str.lower()})
    events = events.sort_values("frame", kind="stable").reset_index(drop=True)
    kinds = events["label"].str.extract(_STROKE)
    outcome = events["label"].str.extract(_OUTCOME)
    events["stroke_side"], events["hand"], events["technique"] = kinds[0], kinds[1], kinds[2]
    events["lean"], events["feet"] = kinds[3], kinds[4]
    events["loser"], events["kind"] = outcome[0], outcome[1]
    if not (events["stroke_side"].notna() | events["loser"].notna()).any():
        raise LoaderError(f"{path}: holds no stroke or outcome labels; expected an OpenTTGames events file "
                          f"(frame → 'left_forehand_loop …', 'bounce', 'right_out' …).")
    return events


def _strokes(events: pd.DataFrame, path: Path, fps: float, mapping, dropped: Counter, flagged: Counter,
             notes: list[str]) -> pd.DataFrame:
    """Segment one file's events into rallies and turn strokes into stroke-table rows."""
    is_stroke = events["stroke_side"].notna().to_numpy()
    is_outcome = events["loser"].notna().to_numpy()
    is_bounce = (events["label"] == "bounce").to_numpy()
    is_crossing = (events["label"] == "net").to_numpy()
    if not is_outcome.any():
        raise LoaderError(f"{path}: holds no outcome events (left_out, right_winner …); expected an OpenTTGames "
                          f"events file (extended_events files hold strokes and play/pause only).")
    rally = np.cumsum(is_stroke & (events["technique"] == "serve").to_numpy()) - 1
    seen_outcome = pd.Series(is_outcome).groupby(rally).cumsum().to_numpy() - is_outcome
    in_rally = (rally >= 0) & (seen_outcome == 0)
    ends = pd.Series(is_outcome & in_rally).groupby(rally).transform("any").to_numpy()
    keep = in_rally
    unended = pd.Series(~ends[in_rally]).groupby(rally[in_rally]).first()
    if unended.any():
        notes.append(f"{path.name}: {int(unended.sum())} rallies without an outcome event have an unknown outcome "
                     f"(no winner; won/lost unavailable)")
    used = keep & (is_stroke | is_outcome | is_bounce | is_crossing)
    dropped.add("event before the file's first serve", int((rally < 0).sum()))
    dropped.add("event after its rally's outcome, before the next serve", int(((rally >= 0) & ~in_rally).sum()))
    dropped.add("event of another kind (empty_event, point, other …) within a rally", int((keep & ~used).sum()))
    events = events[used].assign(rally=rally[used]).reset_index(drop=True)
    is_stroke, is_outcome = events["stroke_side"].notna().to_numpy(), events["loser"].notna().to_numpy()

    # Failed returns: the outcome names the receiver, with its own net/out, so the receiver hit it.
    last_side = events["stroke_side"].where(is_stroke).groupby(events["rally"]).ffill()
    receiver_failed = is_outcome & (events["loser"] != last_side).to_numpy() & \
        events["kind"].isin(["net", "out"]).to_numpy()
    if receiver_failed.any():
        notes.append(f"{path.name}: {int(receiver_failed.sum())} failed returns added as strokes")
    strokes_mask = is_stroke | receiver_failed
    stroke_of_event = np.cumsum(strokes_mask) - 1
    crossed = pd.Series(np.where(strokes_mask, 0, events["label"].eq("net").to_numpy())).groupby(
        stroke_of_event).cumsum().to_numpy() > 0
    bounce = (events["label"].eq("bounce").to_numpy() & crossed)
    first = pd.DataFrame({"s": stroke_of_event[bounce], "f": events["frame"].to_numpy()[bounce]}) \
        .drop_duplicates("s").set_index("s")["f"]
    rows = events[strokes_mask].reset_index(drop=True)
    bounce_frame = pd.Series(first).reindex(np.arange(len(rows))).to_numpy(dtype=float)

    side = np.where(rows["stroke_side"].notna(), rows["stroke_side"], np.where(rows["loser"] == "left", "left",
                                                                              "right"))
    other = np.where(side == "left", "right", "left")
    outcome_rows = events[is_outcome]
    loser = outcome_rows.set_index("rally")["loser"]
    kind = outcome_rows.set_index("rally")["kind"]
    rally_loser = loser.reindex(rows["rally"]).to_numpy()
    last = np.r_[rows["rally"].to_numpy()[1:] != rows["rally"].to_numpy()[:-1], True]
    rally_kind = kind.reindex(rows["rally"]).to_numpy()
    ended = pd.notna(rally_loser)
    outcome = np.where(~last, "in", np.where(~ended, "unknown", np.where(
        rally_loser == side, np.where(rally_kind == "net", "net", "out"), "winner")))
    match = path.stem
    bx, by = _bounce_positions(mapping, bounce_frame)
    off = ~bounce_on_table(bx, by)
    flagged.add("bounce farther than 0.15 m off the table (set to NaN)", int(off.sum()))
    bx[off], by[off] = np.nan, np.nan
    return pd.DataFrame({
        "match_id": match, "rally_id": rows.groupby("rally")["frame"].transform("first").astype(str).to_numpy(),
        "stroke_index": rows.groupby("rally").cumcount().to_numpy(),
        "hitter": match + "/" + side, "receiver": match + "/" + other, "t_hit": rows["frame"].to_numpy() / fps,
        "hit_x": np.nan, "hit_y": np.nan, "hit_z": np.nan, "vx": np.nan, "vy": np.nan, "vz": np.nan,
        "bounce_x": bx, "bounce_y": by, "t_bounce": bounce_frame / fps, "outcome": outcome,
        "rally_winner": np.where(ended, match + "/" + np.where(rally_loser == "left", "right", "left"), None),
        "technique": (rows["hand"] + " " + rows["technique"]).to_numpy(), "lean": rows["lean"].to_numpy(),
        "feet": rows["feet"].to_numpy(), "frame": rows["frame"].to_numpy(),
    })


def _homography(homography, ball_markup, files: list[Path]):
    """Give (3×3 matrix, frame → pixel table) when both are given, None when neither is."""
    if homography is None and ball_markup is None:
        return None
    if homography is None or ball_markup is None:
        raise LoaderError("homography and ball_markup: expected both (pixels → table needs the ball's pixels "
                          "and the mapping) or neither.")
    if len(files) != 1:
        raise LoaderError(f"{files[0]}: a ball markup belongs to one video; expected one events file with it.")
    matrix = np.asarray(homography, dtype=float)
    if matrix.shape != (3, 3) or not np.isfinite(matrix).all():
        raise LoaderError(f"homography: expected a finite 3 × 3 matrix, got shape {matrix.shape}.")
    markup = read_json(Path(ball_markup), "OpenTTGames ball markup JSON")
    if not isinstance(markup, dict):
        raise LoaderError(f"{ball_markup}: expected a JSON object mapping frames to {{'x': u, 'y': v}}.")
    try:
        table = pd.DataFrame.from_dict(markup, orient="index")[["x", "y"]].astype(float)
        table.index = table.index.astype(np.int64)
    except (TypeError, ValueError, KeyError) as exc:
        raise LoaderError(f"{ball_markup}: expected frame numbers mapped to {{'x': u, 'y': v}} pixels.") from exc
    table.columns = ["u", "v"]
    return matrix, table


def _bounce_positions(mapping, bounce_frame: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Map the ball's pixel at each bounce frame onto the table plane (NaN without a mapping or pixel)."""
    n = len(bounce_frame)
    if mapping is None:
        return np.full(n, np.nan), np.full(n, np.nan)
    matrix, table = mapping
    known = np.isfinite(bounce_frame)
    pixels = table.reindex(np.where(known, bounce_frame, -1).astype(np.int64))
    u, v = pixels["u"].to_numpy(), pixels["v"].to_numpy()
    visible = (u >= 0) & (v >= 0)  # the source writes -1 when the ball is not visible
    h = matrix @ np.vstack([u, v, np.ones(n)])
    with np.errstate(invalid="ignore", divide="ignore"):
        x, y = h[0] / h[2], h[1] / h[2]
    return np.where(visible, x, np.nan), np.where(visible, y, np.nan)

"""Sony Ace robot-versus-human event CSV → stroke table.

The source (SonyResearch ``ace_public``, ``data/match_data.csv``) holds one row per ball
event: a shot, a table bounce or a net touch, with the ball's position, velocity and spin
just after it, in a frame that already is the project frame (origin at the centre of the
playing surface, +x toward the human, z up, metres). The robot (``p1``) plays from x < 0
and every human (``p2``) from x > 0.

One stroke per shot: its position, velocity and spin, and the first bounce on the
receiver's half before the next shot (for a serve, its second bounce). The source has no
winner column, so each rally's end is derived from its last shot (:data:`WINNER_RULE`).
"""

from __future__ import annotations

import os

import numpy as np
import pandas as pd

from ..errors import LoaderError
from ._common import bounce_on_table, expand_paths, numbers, read_csv, require_text
from .report import Counter, LoadResult, finish

SOURCE = "sony-ace"
COLUMNS = ("player_id", "rally_id", "type", "timestamp", "ball_pos", "ball_vel_out", "ball_spin_out")
EVENT_TYPES = ("shot_p1", "shot_p2", "bounce_p1", "bounce_p2", "net")
DEFAULT_ROBOT_ID = "robot"

WINNER_RULE = (
    "rally ends derived from the events after each rally's last shot (by player X to receiver Y): "
    "a bounce on Y's half → the shot is a 'winner' and X wins (Y did not return it); otherwise a "
    "net event → 'net', else 'out' (the source records every table bounce; none followed, so the ball never "
    "reached Y's half), and Y wins; a serve that touched the net and landed on Y's half is a let (replayed, "
    "not a point: kept, marked, no winner)")

_FLOAT = r"[-+]?(?:(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|nan)"
_VECTOR = rf"^\s*\[\s*({_FLOAT})[\s,]+({_FLOAT})[\s,]+({_FLOAT})\s*,?\s*\]\s*$"
_RALLY = r"^\s*/?game_(\d+)/rally_(\d+)/event(\d+)\s*$"


def load_sony_ace(paths: str | os.PathLike | list, *, robot_id: str = DEFAULT_ROBOT_ID) -> LoadResult:
    """Give the strokes of Sony Ace event CSVs (files or folders of ``*.csv``) and the load report.

    ``robot_id`` names the robot player (every human keeps the source's ``player_id``).
    Each human's games form one match (``match_id`` = the human's id); rallies are
    ``game_G/rally_R``. Spin is kept (``spin_x/y/z``); a ``net_cord`` column tells which
    strokes touched the net on their way. Raises :class:`LoaderError` naming the file,
    line and field when a file is not a Sony Ace event CSV.
    """
    files = expand_paths(paths, ("*.csv",), "Sony Ace event CSV")
    frames, dropped, notes, rows = [], Counter(), [], 0
    flagged = Counter()
    for path in files:
        events = _read_events(path)
        rows += len(events)
        frames.append(_strokes(events, robot_id, path, dropped, flagged, notes))
    strokes = pd.concat(frames, ignore_index=True)
    if strokes.duplicated(["match_id", "rally_id", "stroke_index"]).any():
        raise LoaderError(f"{files[0]}: the same rally appears in two input files; expected each "
                          f"Sony Ace rally once.")
    notes = [f"robot is player '{robot_id}' at x < 0; each human plays from x > 0 (source frame = project frame)",
             WINNER_RULE, *dict.fromkeys(notes)]
    return finish(strokes, source=SOURCE, files=[str(f) for f in files], rows_read=rows, dropped=dropped,
                  flagged=flagged, notes=notes, settings={"robot_id": robot_id})


# --- helpers -------------------------------------------------------------------------

def _read_events(path) -> pd.DataFrame:
    """Read and type one event CSV: ids, event type, time, and three vectors of three floats."""
    raw, _ = read_csv(path, COLUMNS, "Sony Ace event CSV")
    player = require_text(raw, "player_id", path)
    kind = require_text(raw, "type", path).str.lower()
    bad = ~kind.isin(EVENT_TYPES)
    if bad.any():
        row = int(np.flatnonzero(bad.to_numpy())[0])
        raise LoaderError(f"{path}: column 'type', line {row + 2}: expected one of {', '.join(EVENT_TYPES)}, "
                          f"got {raw['type'].iloc[row]!r}.")
    ids = require_text(raw, "rally_id", path).astype(str).str.extract(_RALLY)
    bad = ids.isna().any(axis=1)
    if bad.any():
        row = int(np.flatnonzero(bad.to_numpy())[0])
        raise LoaderError(f"{path}: column 'rally_id', line {row + 2}: expected '/game_G/rally_R/eventN', "
                          f"got {raw['rally_id'].iloc[row]!r}.")
    time = numbers(raw, "timestamp", path, required=True)
    events = pd.DataFrame({
        "player": player.astype(str).to_numpy(), "game": _integers(ids[0], "rally_id", path),
        "rally": _integers(ids[1], "rally_id", path), "event": _integers(ids[2], "rally_id", path),
        "type": kind.astype(str).to_numpy(), "t": time,
    })
    for column, prefix in (("ball_pos", "p"), ("ball_vel_out", "v"), ("ball_spin_out", "w")):
        vector = _vectors(raw, column, path)
        for k, axis in enumerate("xyz"):
            events[f"{prefix}{axis}"] = vector[:, k]
    return events


def _strokes(events: pd.DataFrame, robot_id: str, path, dropped: Counter, flagged: Counter,
             notes: list[str]) -> pd.DataFrame:
    """Turn one file's events into strokes (vectorised over events; no loop over rallies)."""
    if (events["player"] == robot_id).any():
        raise LoaderError(f"{path}: column 'player_id': a human is named {robot_id!r}, the robot's id; "
                          f"expected another robot_id.")
    events = events.sort_values(["player", "game", "rally", "event"], kind="stable").reset_index(drop=True)
    if events.duplicated(["player", "game", "rally", "event"]).any():
        row = int(np.flatnonzero(events.duplicated(["player", "game", "rally", "event"]).to_numpy())[0])
        raise LoaderError(f"{path}: column 'rally_id': event {events['event'].iloc[row]} of game "
                          f"{events['game'].iloc[row]} rally {events['rally'].iloc[row]} of "
                          f"{events['player'].iloc[row]!r} appears twice; expected each event once.")
    rally = pd.factorize(pd.MultiIndex.from_frame(events[["player", "game", "rally"]]))[0]
    is_shot = events["type"].str.startswith("shot").to_numpy()
    seen = pd.Series(is_shot).groupby(rally).cummax().to_numpy()
    before = ~seen
    dropped.add("event before the rally's first recorded shot", int(before.sum()))
    missing_serve = pd.Series(before).groupby(rally).any().to_numpy()  # index: rally code
    no_shot = ~pd.Series(is_shot).groupby(rally).any().to_numpy()
    if no_shot.any():
        notes.append(f"{int(no_shot.sum())} rallies without any shot were dropped")
    events, rally, is_shot = events[seen].reset_index(drop=True), rally[seen], is_shot[seen]

    stroke_of_event = np.cumsum(is_shot) - 1  # every event belongs to the latest shot
    shots = events[is_shot].reset_index(drop=True)
    shot_rally = rally[is_shot]
    hitter_side = np.where(shots["type"] == "shot_p1", 1, 2)
    side_of_event = events["type"].str[-1].map({"1": 1, "2": 2}).to_numpy(dtype=float)  # NaN for net
    receiver_half = (events["type"].str.startswith("bounce").to_numpy()
                     & (side_of_event != hitter_side[stroke_of_event]))
    first_bounce = (pd.DataFrame({"s": stroke_of_event[receiver_half], "i": np.flatnonzero(receiver_half)})
                    .drop_duplicates("s").set_index("s")["i"])
    bounce_row = np.full(len(shots), -1)
    bounce_row[first_bounce.index.to_numpy()] = first_bounce.to_numpy()
    landed = bounce_row >= 0
    net_cord = np.zeros(len(shots), dtype=bool)
    net_cord[np.unique(stroke_of_event[(events["type"] == "net").to_numpy()])] = True

    index_in_rally = pd.Series(shot_rally).groupby(shot_rally).cumcount().to_numpy()
    starts_late = missing_serve[shot_rally]
    if starts_late.any():
        notes.append("rallies whose serve shot is not recorded (their first events are bounces) keep their "
                     "recorded strokes from stroke_index 1")
    last = np.r_[shot_rally[1:] != shot_rally[:-1], True]
    outcome = np.where(~last, "in", np.where(landed, "winner", np.where(net_cord, "net", "out")))
    human = shots["player"].to_numpy(dtype=object)
    hitter = np.where(hitter_side == 1, robot_id, human)
    receiver = np.where(hitter_side == 1, human, robot_id)
    rally_last = pd.Series(np.arange(len(shots))).groupby(shot_rally).transform("max").to_numpy()
    winner_is_hitter = outcome[rally_last] == "winner"
    rally_winner = np.where(winner_is_hitter, hitter[rally_last], receiver[rally_last]).astype(object)
    serve = (index_in_rally == 0) & ~starts_late
    let_rally = np.zeros(int(shot_rally.max()) + 1 if len(shot_rally) else 0, dtype=bool)
    let_rally[shot_rally[serve & net_cord & landed]] = True
    let = let_rally[shot_rally]
    rally_winner[let] = None

    take = np.where(landed, bounce_row, 0)
    bx = np.where(landed, events["px"].to_numpy()[take], np.nan)
    by = np.where(landed, events["py"].to_numpy()[take], np.nan)
    tb = np.where(landed, events["t"].to_numpy()[take], np.nan)
    off = ~bounce_on_table(bx, by)
    flagged.add("bounce farther than 0.15 m off the table (bounce set to NaN)", int(off.sum()))
    bx[off], by[off], tb[off] = np.nan, np.nan, np.nan
    return pd.DataFrame({
        "match_id": human.astype(str), "rally_id": "game_" + shots["game"].astype(str) + "/rally_"
        + shots["rally"].astype(str), "stroke_index": index_in_rally + starts_late.astype(int),
        "hitter": hitter.astype(str), "receiver": receiver.astype(str), "t_hit": shots["t"].to_numpy(),
        "hit_x": shots["px"].to_numpy(), "hit_y": shots["py"].to_numpy(), "hit_z": shots["pz"].to_numpy(),
        "vx": shots["vx"].to_numpy(), "vy": shots["vy"].to_numpy(), "vz": shots["vz"].to_numpy(),
        "bounce_x": bx, "bounce_y": by, "t_bounce": tb, "outcome": outcome,
        "rally_winner": rally_winner,
        "spin_x": shots["wx"].to_numpy(), "spin_y": shots["wy"].to_numpy(), "spin_z": shots["wz"].to_numpy(),
        "game": shots["game"].to_numpy(), "net_cord": net_cord, "let": let,
    })


def _vectors(raw: pd.DataFrame, column: str, path) -> np.ndarray:
    """Parse a column of numpy-printed 3-vectors ('[ 1.8 -0.45  0.25]') into an (n, 3) array."""
    text = require_text(raw, column, path).astype(str)
    parts = text.str.extract(_VECTOR)
    bad = parts.isna().any(axis=1).to_numpy()
    if bad.any():
        row = int(np.flatnonzero(bad)[0])
        raise LoaderError(f"{path}: column '{column}', line {row + 2}: expected a vector of three numbers "
                          f"like '[ 1.82 -0.45  0.25]' (or nan), got {raw[column].iloc[row]!r}.")
    values = parts.astype(float).to_numpy()  # 'nan' (the source's missing value) stays NaN
    infinite = np.isinf(values).any(axis=1)
    if infinite.any():
        row = int(np.flatnonzero(infinite)[0])
        raise LoaderError(f"{path}: column '{column}', line {row + 2}: expected finite numbers or nan, "
                          f"got {raw[column].iloc[row]!r}.")
    return values


def _integers(text: pd.Series, column: str, path) -> np.ndarray:
    """Give digit strings as int64, refusing ones too long to be an index."""
    too_long = text.str.len() > 12
    if too_long.any():
        row = int(np.flatnonzero(too_long.to_numpy())[0])
        raise LoaderError(f"{path}: column '{column}', line {row + 2}: expected game, rally and event "
                          f"numbers of at most 12 digits, got {text.iloc[row]!r}.")
    return text.astype(np.int64).to_numpy()

"""Lyon (Centrale Lyon) hand-annotated match CSVs → stroke table.

One CSV row per stroke, French column names, three schema families: *enriched*
(ball hit and bounce positions plus both players' tracked positions
``pos_joueur_{0,1}_{debut,frappe,fin}_{x,y}``), *tracking* (players' positions as
``distance_{x,y}_j{A,B}``, no ball positions) and *plain* (no tracking). Files are UTF-8
or Latin-1; a sibling ``<match>_game.json`` gives the players' handedness.

Frame: the source's coordinates are cm from the table centre, x across the width and y
along the length, and they form a *left-handed* frame with z up: a right-handed player's
forehand contacts lie at the player's −x side when it stands at y < 0, and the source's
own zone letters (``d`` = the receiver's right) agree. The project frame is therefore
x = y_source / 100, y = x_source / 100 (a reflection of the swapped axes, not a rotation;
a rotation would put every forehand on the backhand side). Frames become seconds with
``frame_rate``, default :data:`DEFAULT_FRAME_RATE`.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pandas as pd

from ..errors import LoaderError
from ._common import bounce_on_table, expand_paths, in_playing_area, numbers, read_csv, read_json, texts
from .report import Counter, LoadResult, finish

SOURCE = "lyon"
DEFAULT_FRAME_RATE = 25.0
"""Frames per second assumed for the annotations' frame numbers. The source does not state it;
consecutive hits within a point are a median 13 frames apart and elite players hit about every
0.5 s, which fits 25 fps (broadcast video)."""
ENCODINGS = ("utf-8-sig", "latin-1")
REQUIRED = ("nom", "debut", "fin", "set", "type_service", "faute")

OUTCOMES = {"pt_gagne": "winner", "filet": "net", "out": "out"}
"""The source's ``faute`` (how the point ended) → the stroke's outcome."""
HANDEDNESS = {"droitier": "right", "gaucher": "left"}
SIDES = {"coup_droit": "forehand", "revers": "backhand"}
EFFECTS = {"topspin": "topspin", "poussette": "push", "bloc": "block", "flip": "flip", "coupe": "chop"}
ZONE_DEPTH = {"1": "short", "2": "mid", "3": "long"}
"""``zone_jeu`` digit: thirds of the receiver's half from the net (verified on the bounce positions)."""
ZONE_RIGHT, ZONE_LEFT = "d", "g"
"""``zone_jeu`` letters: the receiver's right (droite) and left (gauche); ``m`` is the middle."""

MAX_PLAYER_SPEED = 5.0
"""Receiver speed [m/s] above which a tracked velocity is a tracking error (flagged, set to NaN):
table-tennis footwork stays below about 3–4 m/s, and 5 m/s over a stroke is metres of travel."""

_PHASES = ("debut", "frappe", "fin")


def load_lyon(paths: str | os.PathLike | list, *, frame_rate: float = DEFAULT_FRAME_RATE,
              game_json: str | os.PathLike | None = None) -> LoadResult:
    """Give the strokes of Lyon annotation CSVs (files or folders of ``*.csv``) and the load report.

    ``frame_rate`` [frames/s] turns the source's frame numbers into seconds. ``game_json``
    names the match JSON (handedness); by default a CSV uses the ``<prefix>_game.json``
    beside it whose prefix starts the CSV's name. ``match_id`` is the CSV's file stem and
    ``rally_id`` the point number. Raises :class:`LoaderError` naming the file, line and
    field when a file is not a Lyon annotation CSV.
    """
    if not (isinstance(frame_rate, (int, float)) and np.isfinite(frame_rate) and frame_rate > 0):
        raise LoaderError(f"frame_rate: expected a positive number of frames per second, got {frame_rate!r}.")
    files = expand_paths(paths, ("*.csv",), "Lyon annotation CSV")
    frames, dropped, flagged, notes, rows = [], Counter(), Counter(), [], 0
    for path in files:
        raw, encoding = read_csv(path, REQUIRED, "Lyon annotation CSV", ENCODINGS)
        rows += len(raw)
        if encoding == "latin-1":
            notes.append(f"{path.name}: read as Latin-1 (not UTF-8)")
        meta = _game_json(path, game_json)
        frames.append(_strokes(raw, path, frame_rate, meta, dropped, flagged, notes))
    strokes = pd.concat(frames, ignore_index=True)
    if strokes.duplicated(["match_id", "rally_id", "stroke_index"]).any():
        raise LoaderError(f"{files[0]}: two input files have the same name; expected one file per match.")
    notes = [f"frames → seconds at {frame_rate:g} frames/s (not stated by the source)",
             "source cm (x across, y along, a left-handed frame) → project m: x = y/100, y = x/100",
             "serve velocities: mean horizontal velocity from the hit to the first bounce; vz, hit_z and "
             "every other stroke's velocity are not in the source",
             "bounce_cell from zone_jeu: digit 1/2/3 = short/mid/long, letter d/g = the receiver's right/left "
             "(forehand/backhand by its handedness, right-handed when unknown)",
             "rally_winner: the source's winner column where present, else the hitter of a last stroke "
             "marked pt_gagne and the receiver of one marked filet/out", *dict.fromkeys(notes)]
    return finish(strokes, source=SOURCE, files=[str(f) for f in files], rows_read=rows, dropped=dropped,
                  flagged=flagged, notes=notes, settings={"frame_rate": float(frame_rate)})


# --- helpers -------------------------------------------------------------------------

def _game_json(path: Path, given: str | os.PathLike | None) -> dict:
    """Give the match JSON for a CSV: the one given, else the sibling whose prefix starts the name."""
    if given is not None:
        candidate = Path(given)
    else:
        options = [p for p in path.parent.glob("*_game.json") if path.stem.startswith(p.stem[: -len("_game")])]
        if not options:
            return {}
        candidate = max(options, key=lambda p: len(p.stem))
    meta = read_json(candidate, "Lyon match JSON", ENCODINGS)
    if not isinstance(meta, dict):
        raise LoaderError(f"{candidate}: expected a JSON object with playerA, playerB and handedness.")
    return meta


def _strokes(raw: pd.DataFrame, path: Path, fps: float, meta: dict, dropped: Counter, flagged: Counter,
             notes: list[str]) -> pd.DataFrame:
    """Turn one file's rows into strokes: points, players, times, positions, outcomes."""
    hitter = texts(raw, "joueur_frappe").fillna(texts(raw, "nom"))
    if hitter.isna().any():
        row = int(np.flatnonzero(hitter.isna().to_numpy())[0])
        raise LoaderError(f"{path}: column 'nom', line {row + 2}: expected the hitter's name, got an empty field.")
    fault = texts(raw, "faute")
    unknown = fault.notna() & ~fault.isin(list(OUTCOMES))
    if unknown.any():
        row = int(np.flatnonzero(unknown.to_numpy())[0])
        raise LoaderError(f"{path}: column 'faute', line {row + 2}: expected one of {', '.join(OUTCOMES)} "
                          f"or empty, got {raw['faute'].iloc[row]!r}.")
    point, keep = _points(raw, path, fault, dropped)
    players = _players(raw, meta, hitter)
    receiver = texts(raw, "joueur_sur")
    if receiver.isna().any() and len(players) == 2:
        other = hitter.map({players[0]: players[1], players[1]: players[0]})
        receiver = receiver.fillna(other)
    same = (receiver == hitter) | receiver.isna()
    dropped.add("row whose receiver is missing or is the hitter", int((same & keep).sum()))
    keep &= ~same.to_numpy()

    debut = numbers(raw, "debut", path, required=True)
    fin = numbers(raw, "fin", path, required=True)
    hit_frame = numbers(raw, "time_frappe", path)
    t_hit = np.where(np.isfinite(hit_frame), hit_frame, debut) / fps
    if "time_frappe" not in raw.columns:
        notes.append(f"{path.name}: no hit frame (time_frappe): t_hit is the annotated segment's start (debut)")
    hit_x, hit_y = _project(raw, "coor_frappe_x", "coor_frappe_y", path)
    outside = ~in_playing_area(hit_x, hit_y) & keep
    flagged.add("hit position outside the ITTF playing area (set to NaN)", int(outside.sum()))
    hit_x[outside], hit_y[outside] = np.nan, np.nan
    bounce_x, bounce_y = _project(raw, "coor_balle_x", "coor_balle_y", path)
    off = ~bounce_on_table(bounce_x, bounce_y) & keep
    flagged.add("bounce farther than 0.15 m off the table (set to NaN)", int(off.sum()))
    bounce_x[off], bounce_y[off] = np.nan, np.nan

    # The serve's first bounce (own half) with its frame gives a horizontal velocity.
    first_x, first_y = _project(raw, "premier_rebond_x", "premier_rebond_y", path)
    dt = (numbers(raw, "time_premier_rebond", path) - hit_frame) / fps
    with np.errstate(invalid="ignore", divide="ignore"):
        good = np.isfinite(dt) & (dt > 0) & np.isfinite(first_x + hit_x)
        vx = np.where(good, (first_x - hit_x) / dt, np.nan)
        vy = np.where(good, (first_y - hit_y) / dt, np.nan)

    side = np.where(np.abs(hit_x) > 0, np.sign(hit_x), -np.sign(bounce_x))  # hitter's end (NaN: unknown)
    positions = _positions(raw, path, side, debut, fin, fps, flagged, keep, notes)
    hand = _handedness(raw, meta)
    zone = texts(raw, "zone_jeu")
    receiver_hand = receiver.map(hand)
    frame = pd.DataFrame({
        "match_id": path.stem, "rally_id": point.astype(str), "hitter": hitter.astype(str),
        "receiver": receiver.astype(str), "t_hit": t_hit, "hit_x": hit_x, "hit_y": hit_y, "hit_z": np.nan,
        "vx": vx, "vy": vy, "vz": np.nan, "bounce_x": bounce_x, "bounce_y": bounce_y, "t_bounce": np.nan,
        "outcome": fault.map(OUTCOMES).fillna("in").to_numpy(), **positions,
        "hitter_handedness": hitter.map(hand).to_numpy(), "receiver_handedness": receiver_hand.to_numpy(),
        "technique": _technique(raw).to_numpy(), "zone": zone.to_numpy(),
        "bounce_cell": _zone_cell(zone, receiver_hand).to_numpy(),
        "game": pd.array(np.round(numbers(raw, "set", path)), dtype="Int64"), "_point": point,
    })[keep].reset_index(drop=True)
    frame.insert(2, "stroke_index", frame.groupby("_point", sort=False).cumcount().to_numpy())
    frame["rally_winner"] = _winners(frame, texts(raw, "winner")[keep].reset_index(drop=True), path, notes)
    return frame.drop(columns="_point")


def _points(raw: pd.DataFrame, path: Path, fault: pd.Series, dropped: Counter) -> tuple[np.ndarray, np.ndarray]:
    """Give each row's point number and which rows belong to a complete point (serve … faute)."""
    if "num_point" in raw.columns:
        point = numbers(raw, "num_point", path, required=True).astype(np.int64)
        changes = np.r_[True, point[1:] != point[:-1]]
    else:
        changes = texts(raw, "type_service").notna().to_numpy()  # a serve starts a point
        point = np.cumsum(changes) - 1
    ended = fault.notna().to_numpy()
    # A row after the point's fault (before the next point) cannot belong to it.
    previous_ended = np.r_[False, ended[:-1]] & ~changes
    after_end = pd.Series(previous_ended).groupby(np.cumsum(changes)).cummax().to_numpy()
    keep = (point >= 0) & ~after_end
    dropped.add("stroke before the file's first serve", int((point < 0).sum()))
    dropped.add("stroke after its point's end (faute) and before the next serve", int(((point >= 0) & after_end).sum()))
    has_end = pd.Series(ended & keep).groupby(point).transform("any").to_numpy()
    dropped.add("stroke of a point without a recorded end (faute)", int((keep & ~has_end).sum()))
    return point, keep & has_end


def _players(raw: pd.DataFrame, meta: dict, hitter: pd.Series) -> list[str]:
    """Give the match's two players: from joueurA/joueurB columns, the JSON, or the hitters."""
    for a, b in (("joueurA", "joueurB"),):
        if a in raw.columns and b in raw.columns:
            pair = [texts(raw, a).dropna(), texts(raw, b).dropna()]
            if len(pair[0]) and len(pair[1]):
                return [pair[0].iloc[0], pair[1].iloc[0]]
    if isinstance(meta.get("playerA"), str) and isinstance(meta.get("playerB"), str):
        return [meta["playerA"], meta["playerB"]]
    return list(dict.fromkeys(hitter.dropna()))


def _handedness(raw: pd.DataFrame, meta: dict) -> dict[str, str]:
    """Map player names to right/left from the match JSON or the tracking family's columns."""
    hand: dict[str, str] = {}
    for key in ("A", "B"):
        name, given = meta.get(f"player{key}"), meta.get(f"droitier_gaucher_joueur{key}")
        if isinstance(name, str) and isinstance(given, str) and given.strip().lower() in HANDEDNESS:
            hand[name] = HANDEDNESS[given.strip().lower()]
        names, values = texts(raw, f"joueur{key}"), texts(raw, f"droitier_gaucher_joueur{key}")
        pairs = pd.DataFrame({"n": names, "h": values.str.lower()}).dropna()
        for name, given in pairs.drop_duplicates("n").itertuples(index=False):  # one row per player
            if given in HANDEDNESS:
                hand.setdefault(name, HANDEDNESS[given])
    return hand


def _project(raw: pd.DataFrame, column_x: str, column_y: str, path: Path) -> tuple[np.ndarray, np.ndarray]:
    """Give source (x across, y along, cm) as project (x along, y across, m)."""
    return numbers(raw, column_y, path, scale=0.01), numbers(raw, column_x, path, scale=0.01)


def _positions(raw: pd.DataFrame, path: Path, side: np.ndarray, debut: np.ndarray, fin: np.ndarray,
               fps: float, flagged: Counter, keep: np.ndarray, notes: list[str]) -> dict[str, np.ndarray]:
    """Give hitter/receiver positions at the hit and the receiver's velocity, by the end each slot is at.

    The source's two tracked-player slots are not tied to players (they swap between
    points), so a slot is the hitter's when it stands at the hitter's end of the table.
    """
    n = len(raw)
    out = {name: np.full(n, np.nan) for name in ("hitter_x", "hitter_y", "receiver_x", "receiver_y",
                                                 "receiver_vx", "receiver_vy")}
    if "pos_joueur_0_frappe_x" in raw.columns:
        slots = {phase: [_project(raw, f"pos_joueur_{k}_{phase}_x", f"pos_joueur_{k}_{phase}_y", path)
                         for k in (0, 1)] for phase in _PHASES}
    elif "distance_x_jA" in raw.columns:
        slots = {"frappe": [_project(raw, f"distance_x_j{k}", f"distance_y_j{k}", path) for k in "AB"]}
    else:
        return out
    for phase in slots:
        for x, y in slots[phase]:
            outside = ~in_playing_area(x, y)
            flagged.add("player position outside the ITTF playing area (set to NaN)", int((outside & keep).sum()))
            x[outside], y[outside] = np.nan, np.nan
    (x0, y0), (x1, y1) = slots["frappe"]
    at_hitter = [np.sign(x) == side for x in (x0, x1)]
    at_receiver = [np.sign(x) == -side for x in (x0, x1)]
    h = np.where(at_hitter[0] & ~at_hitter[1], 0, np.where(at_hitter[1] & ~at_hitter[0], 1, -1))
    r = np.where(at_receiver[0] & ~at_receiver[1], 0, np.where(at_receiver[1] & ~at_receiver[0], 1, -1))
    unknown = keep & ~np.isfinite(side) & (np.isfinite(x0) | np.isfinite(x1))
    if unknown.any():
        notes.append(f"{path.name}: {int(unknown.sum())} strokes' tracked players could not be told apart "
                     f"(no ball position gives the hitter's end); kept as tracked_a_*, tracked_b_*")
        for tag, (x, y) in zip("ab", slots["frappe"]):
            out[f"tracked_{tag}_x"], out[f"tracked_{tag}_y"] = x.copy(), y.copy()

    def pick(pair, which):
        return np.where(which == 0, pair[0], np.where(which == 1, pair[1], np.nan))

    out["hitter_x"], out["hitter_y"] = pick((x0, x1), h), pick((y0, y1), h)
    out["receiver_x"], out["receiver_y"] = pick((x0, x1), r), pick((y0, y1), r)
    if "debut" in slots:
        duration = (fin - debut) / fps
        for axis, k in (("vx", 0), ("vy", 1)):
            start = pick((slots["debut"][0][k], slots["debut"][1][k]), r)
            end = pick((slots["fin"][0][k], slots["fin"][1][k]), r)
            with np.errstate(invalid="ignore", divide="ignore"):
                out[f"receiver_{axis}"] = np.where(duration > 0, (end - start) / duration, np.nan)
        fast = np.hypot(out["receiver_vx"], out["receiver_vy"]) > MAX_PLAYER_SPEED
        flagged.add(f"receiver speed above {MAX_PLAYER_SPEED:g} m/s, a tracking error (velocity set to NaN)",
                    int((fast & keep).sum()))
        out["receiver_vx"][fast], out["receiver_vy"][fast] = np.nan, np.nan
    return out


def _technique(raw: pd.DataFrame) -> pd.Series:
    """Give 'forehand topspin', 'backhand push', 'forehand serve' … from lateralite and effet_coup."""
    side = texts(raw, "lateralite").map(lambda v: SIDES.get(v, v) if isinstance(v, str) else v)
    effect = texts(raw, "effet_coup").map(lambda v: EFFECTS.get(v, v) if isinstance(v, str) else v)
    effect = effect.where(texts(raw, "type_service").isna(), "serve")
    joined = (side.astype(object).fillna("") + " " + effect.astype(object).fillna("")).str.strip()
    return joined.where(joined != "", np.nan)


def _zone_cell(zone: pd.Series, receiver_hand: pd.Series) -> pd.Series:
    """Give the cell label (short_fh … long_bh) of each ``zone_jeu`` code, by the receiver's handedness."""
    letter, digit = zone.str[0].str.lower(), zone.str[1:]
    left_handed = receiver_hand.eq("left").to_numpy()
    right_side = np.where(left_handed, "bh", "fh")
    left_side = np.where(left_handed, "fh", "bh")
    side = np.where(letter == ZONE_RIGHT, right_side, np.where(letter == ZONE_LEFT, left_side,
                                                                np.where(letter == "m", "mid", "")))
    depth = digit.map(ZONE_DEPTH)
    valid = depth.notna().to_numpy() & (side != "") & (zone.str.len() == 2).to_numpy()
    return pd.Series(np.where(valid, depth.fillna("").to_numpy() + "_" + side, None), index=zone.index,
                     dtype=object)


def _winners(frame: pd.DataFrame, source_winner: pd.Series, path: Path, notes: list[str]) -> np.ndarray:
    """Give each stroke's rally winner: the source's winner column, else derived from the last stroke."""
    last = frame.groupby("_point", sort=False).tail(1)
    derived = pd.Series(np.where(last["outcome"] == "winner", last["hitter"], last["receiver"]),
                        index=last["_point"].to_numpy())
    given = source_winner.groupby(frame["_point"].to_numpy(), sort=False).first()
    winner = given.reindex(derived.index).fillna(derived)
    players = pd.concat([last.set_index("_point")["hitter"], last.set_index("_point")["receiver"]], axis=1)
    stranger = (winner != players.iloc[:, 0]) & (winner != players.iloc[:, 1])
    if stranger.any():
        point = stranger.index[int(np.flatnonzero(stranger.to_numpy())[0])]
        raise LoaderError(f"{path}: column 'winner', point {point}: expected one of the point's two players, "
                          f"got {winner[point]!r}.")
    disagree = int((winner != derived).sum())
    if disagree:
        notes.append(f"{path.name}: {disagree} points' source winner disagrees with the last stroke's faute "
                     f"(the source's winner is kept)")
    return winner.reindex(frame["_point"].to_numpy()).to_numpy().astype(str)

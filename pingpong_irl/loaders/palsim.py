"""PaLSim rally JSON → stroke table (players, techniques, placement zones, outcomes; no geometry).

Each file is one annotated rally of a professional match: ``meta_info`` (match, game,
rally, the two players, who served, who won) and ``rally_info.strokeN`` (hitter,
technique, placement zone). Placement zones are nine cells of the receiver's half,
``{F,M,B}{S,H,L}`` = forehand/middle/backhand × short/half/long (``encoding_format.json``
of the source), plus ``SP`` (no cell). The source has no positions, velocities or stroke
times, so the geometric features are unavailable; placements enter the cell features
through ``bounce_cell``.
"""

from __future__ import annotations

import os
import re
from pathlib import Path

import numpy as np
import pandas as pd

from ..errors import LoaderError
from ._common import expand_paths, read_json
from .report import Counter, LoadResult, finish

SOURCE = "palsim"
COMPANION_FILES = ("encoding_format.json", "mappings.json")
"""The source's format descriptions, which sit beside the rallies and are skipped in folders."""
PLACEMENT_SIDE = {"F": "fh", "M": "mid", "B": "bh"}
PLACEMENT_DEPTH = {"S": "short", "H": "mid", "L": "long"}
FAILED_RULE = ("a rally's last stroke is a 'winner' when its hitter's side won (winSide), else it failed; "
               "the source does not say whether a failed stroke went into the net or out: it is 'out'")

_STROKE_KEY = re.compile(r"^stroke(\d+)$")


def load_palsim(paths: str | os.PathLike | list) -> LoadResult:
    """Give the strokes of PaLSim rally JSON files (files or folders of ``*.json``) and the load report.

    ``match_id`` is the source's ``matchName``, ``rally_id`` ``G<game>_R<rally>``; player
    ids are the players' names. Raises :class:`LoaderError` naming the file and field when
    a file is not a PaLSim rally.
    """
    files = expand_paths(paths, ("*.json",), "PaLSim rally JSON")
    given_files = {Path(p).resolve() for p in ([paths] if isinstance(paths, (str, os.PathLike)) else paths)}
    rallies, dropped, notes, rows, used = [], Counter(), [], 0, []
    for path in files:
        if path.name in COMPANION_FILES and path.resolve() not in given_files:
            continue  # a format description found in a folder, not a rally
        data = read_json(path, "PaLSim rally JSON")
        frame, n = _rally(data, path, dropped, notes)
        rallies.append(frame)
        rows += n
        used.append(str(path))
    if not rallies:
        raise LoaderError(f"{files[0]}: holds no PaLSim rally files; expected rally JSON beside the format files.")
    strokes = pd.concat(rallies, ignore_index=True)
    if strokes.duplicated(["match_id", "rally_id", "stroke_index"]).any():
        row = int(np.flatnonzero(strokes.duplicated(["match_id", "rally_id", "stroke_index"]).to_numpy())[0])
        raise LoaderError(f"{used[0]}: rally {strokes['rally_id'].iloc[row]!r} of match "
                          f"{strokes['match_id'].iloc[row]!r} appears in two files; expected each rally once.")
    notes = [FAILED_RULE, "bounce_cell from ballPlacement: F/M/B = the receiver's forehand/middle/backhand, "
             "S/H/L = short/half/long; SP and empty placements have no cell", *dict.fromkeys(notes)]
    return finish(strokes, source=SOURCE, files=used, rows_read=rows, dropped=dropped, notes=notes)


def placement_cell(codes: pd.Series) -> pd.Series:
    """Give the cell label (short_fh … long_bh) of each PaLSim placement code; NaN where none."""
    text = codes.astype(object).where(codes.notna(), "").astype(str).str.upper()
    side = text.str[0].map(PLACEMENT_SIDE)
    depth = text.str[1:].map(PLACEMENT_DEPTH)
    label = depth + "_" + side
    return label.where(side.notna() & depth.notna() & (text.str.len() == 2), np.nan)


# --- helpers -------------------------------------------------------------------------

def _rally(data, path: Path, dropped: Counter, notes: list[str]) -> tuple[pd.DataFrame, int]:
    """Give one rally file's strokes and the number of stroke records it holds."""
    meta = _field(data, "meta_info", dict, path)
    info = _field(data, "rally_info", dict, path)
    names = {}
    for key in ("player0", "player1"):
        player = _field(meta, key, dict, path, f"meta_info.{key}")
        names[key] = _text(player.get("name"), path, f"meta_info.{key}.name")
    if names["player0"] == names["player1"]:
        raise LoaderError(f"{path}: field 'meta_info.player1.name': expected a player other than player0, "
                          f"got {names['player1']!r}.")
    win = _text(meta.get("winSide"), path, "meta_info.winSide")
    if win not in names:
        raise LoaderError(f"{path}: field 'meta_info.winSide': expected player0 or player1, got {win!r}.")
    match = _text(meta.get("matchName"), path, "meta_info.matchName")
    game, rally = _integer(meta.get("gameNo"), path, "gameNo"), _integer(meta.get("rallyNo"), path, "rallyNo")
    keyed = []
    for key, stroke in info.items():
        found = _STROKE_KEY.match(str(key))
        if not found or not isinstance(stroke, dict):
            raise LoaderError(f"{path}: field 'rally_info.{key}': expected strokeN objects with player, "
                              f"strokeTech and ballPlacement.")
        keyed.append((int(found.group(1)), key, stroke))
    if not keyed:
        raise LoaderError(f"{path}: field 'rally_info': expected at least one strokeN, got none.")
    keyed.sort()
    hitter_key = [_text(s.get("player"), path, f"rally_info.{k}.player") for _, k, s in keyed]
    bad = [k for k in hitter_key if k not in names]
    if bad:
        raise LoaderError(f"{path}: field 'rally_info.*.player': expected player0 or player1, got {bad[0]!r}.")
    start = meta.get("startPlayer")
    if start in names and hitter_key[0] != start:
        notes.append(f"{path.name}: the first stroke is not by startPlayer")
    n = len(keyed)
    zone = pd.Series([_optional_text(s.get("ballPlacement")) for _, _, s in keyed], dtype=object)
    other = {"player0": "player1", "player1": "player0"}
    outcome = np.full(n, "in", dtype=object)
    outcome[-1] = "winner" if hitter_key[-1] == win else "out"
    if outcome[-1] == "winner" and pd.isna(zone.iloc[-1]):
        notes.append(f"{path.name}: the winning last stroke has no placement")
    unplaced = int(zone.iloc[:-1].isna().sum())
    if unplaced:
        notes.append(f"{path.name}: {unplaced} strokes before the last have no placement")
    frame = pd.DataFrame({
        "match_id": match, "rally_id": f"G{game}_R{rally}", "stroke_index": np.arange(n),
        "hitter": [names[k] for k in hitter_key], "receiver": [names[other[k]] for k in hitter_key],
        "t_hit": np.nan, "hit_x": np.nan, "hit_y": np.nan, "hit_z": np.nan, "vx": np.nan, "vy": np.nan,
        "vz": np.nan, "bounce_x": np.nan, "bounce_y": np.nan, "t_bounce": np.nan, "outcome": outcome,
        "rally_winner": names[win],
        "technique": [_optional_text(s.get("strokeTech")) for _, _, s in keyed],
        "zone": zone.to_numpy(), "bounce_cell": placement_cell(zone).to_numpy(),
        "game": game, "rally_start_s": _seconds(meta.get("startTime")),
        "rally_end_s": _seconds(meta.get("endTime")),
    })
    return frame, n


def _field(container, name: str, kind: type, path: Path, label: str | None = None):
    label = label or name
    if not isinstance(container, dict) or not isinstance(container.get(name), kind):
        raise LoaderError(f"{path}: field '{label}': expected a JSON {'object' if kind is dict else kind.__name__}"
                          f"; this is not a PaLSim rally file.")
    return container[name]


def _text(value, path: Path, label: str) -> str:
    if not isinstance(value, str) or not value.strip():
        raise LoaderError(f"{path}: field '{label}': expected a non-empty text, got {value!r}.")
    return value.strip()


def _optional_text(value):
    return value.strip() if isinstance(value, str) and value.strip() else np.nan


def _integer(value, path: Path, label: str) -> int:
    if (isinstance(value, bool) or not isinstance(value, (int, float)) or not np.isfinite(value)
            or value != int(value)):
        raise LoaderError(f"{path}: field 'meta_info.{label}': expected an integer, got {value!r}.")
    return int(value)


def _seconds(value) -> float:
    return float(value) if isinstance(value, (int, float)) and not isinstance(value, bool) else np.nan

"""The stroke table: the one data structure every part shares (docs/design.md §3).

A stroke table is a pandas DataFrame with one row per stroke. :func:`validate_strokes`
checks a frame against the schema and gives a normalised copy (canonical dtypes and
column order, unknown columns kept); :func:`read_strokes` and :func:`write_strokes`
move it to and from Parquet or CSV without loss. Rows are counted from 0 in messages.
"""

from __future__ import annotations

import csv
import io
import json
import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from .errors import StrokeTableError, first_line
from .fileio import atomic_output
from .table import HALF_LENGTH, HALF_WIDTH

OUTCOMES = ("in", "winner", "net", "out", "unknown")
"""`in`: returned and play went on; `winner`: the receiver did not return a good ball (missed it, or its
return failed); `net`/`out`: the stroke failed; `unknown`: the last recorded stroke of a rally whose end the
source does not show (its ``won``/``lost`` are unavailable, and the rally has no winner)."""
HANDEDNESS = ("right", "left")
CELL_LABELS = tuple(f"{d}_{s}" for d in ("short", "mid", "long") for s in ("fh", "mid", "bh"))
"""Values of the optional ``bounce_cell`` column (a source's placement zone as a cell)."""

BOUNCE_TOLERANCE = 0.15
"""How far outside the playing surface [m] a recorded bounce may lie (measurement error)."""
PARQUET_METADATA_KEY = b"pingpong_irl"


@dataclass(frozen=True)
class Column:
    """One documented column: its kind (how it is checked and stored) and meaning."""

    name: str
    kind: str  # "id", "optional_id", "index", "float", "outcome", "handedness", "cell", "text"
    description: str


REQUIRED_COLUMNS: dict[str, Column] = {c.name: c for c in (
    Column("match_id", "id", "match identifier"),
    Column("rally_id", "id", "rally identifier, unique within its match"),
    Column("stroke_index", "index", "0-based index of the stroke within its rally (0 = serve)"),
    Column("hitter", "id", "player id of the hitter"),
    Column("receiver", "id", "player id of the receiver"),
    Column("t_hit", "float", "time of the hit [s]"),
    Column("hit_x", "float", "ball x at the hit [m]"),
    Column("hit_y", "float", "ball y at the hit [m]"),
    Column("hit_z", "float", "ball z at the hit [m], above the playing surface"),
    Column("vx", "float", "ball x velocity just after the hit [m/s]"),
    Column("vy", "float", "ball y velocity just after the hit [m/s]"),
    Column("vz", "float", "ball z velocity just after the hit [m/s]"),
    Column("bounce_x", "float", "x of the bounce on the receiver's half [m]; NaN when none"),
    Column("bounce_y", "float", "y of the bounce on the receiver's half [m]; NaN when none"),
    Column("t_bounce", "float", "time of that bounce [s]; NaN when none"),
    Column("outcome", "outcome", "in, winner, net or out"),
    Column("rally_winner", "optional_id", "player id of who won the rally; empty when the source does not show it"),
)}

OPTIONAL_COLUMNS: dict[str, Column] = {c.name: c for c in (
    Column("spin_x", "float", "ball angular velocity about x after the hit [rad/s]"),
    Column("spin_y", "float", "ball angular velocity about y after the hit [rad/s]"),
    Column("spin_z", "float", "ball angular velocity about z after the hit [rad/s]"),
    Column("hitter_x", "float", "hitter's x at the hit [m]"),
    Column("hitter_y", "float", "hitter's y at the hit [m]"),
    Column("receiver_x", "float", "receiver's x at the hit [m]"),
    Column("receiver_y", "float", "receiver's y at the hit [m]"),
    Column("receiver_vx", "float", "receiver's x velocity at the hit [m/s]"),
    Column("receiver_vy", "float", "receiver's y velocity at the hit [m/s]"),
    Column("receiver_elbow_y", "float", "y of the receiver's playing elbow at the hit [m]"),
    Column("hitter_handedness", "handedness", "right or left"),
    Column("receiver_handedness", "handedness", "right or left"),
    Column("technique", "text", "the source's stroke technique"),
    Column("zone", "text", "the source's own placement code"),
    Column("bounce_cell", "cell", "the source's placement as a cell label (short_fh … long_bh)"),
    Column("source", "text", "name of the loader (or simulator) that produced the stroke"),
    Column("let", "flag", "the stroke's rally is a let (replayed, not a point): no winner, won/lost unavailable"),
)}

DOCUMENTED_COLUMNS: dict[str, Column] = {**REQUIRED_COLUMNS, **OPTIONAL_COLUMNS}
ID_COLUMNS = ("match_id", "rally_id", "stroke_index", "hitter", "receiver")
"""Columns that identify a stroke (kept beside features and windows)."""

_STRING = pd.StringDtype("pyarrow")
_CATEGORIES = {
    "outcome": pd.CategoricalDtype(list(OUTCOMES)),
    "handedness": pd.CategoricalDtype(list(HANDEDNESS)),
    "cell": pd.CategoricalDtype(list(CELL_LABELS)),
}


def validate_strokes(frame: pd.DataFrame, source: str | os.PathLike = "stroke table", *,
                     first_line: int | None = None) -> pd.DataFrame:
    """Give a validated, normalised copy of ``frame``; raise :class:`StrokeTableError` if invalid.

    ``source`` names the input in messages (a file name, or a description). ``first_line``
    is the file line of the frame's first row (2 for a CSV with a header): messages then
    name rows by file line, as a person finds them in an editor; otherwise by row from 0.
    """
    where = _Place(str(source), first_line)
    if not isinstance(frame, pd.DataFrame):
        raise StrokeTableError(f"{where}: expected a pandas DataFrame of strokes, got {type(frame).__name__}.")
    missing = [name for name in REQUIRED_COLUMNS if name not in frame.columns]
    if missing:
        raise StrokeTableError(
            f"{where}: missing required column '{missing[0]}'"
            + (f" (and {len(missing) - 1} more: {', '.join(missing[1:])})" if len(missing) > 1 else "")
            + "; expected the columns of the stroke table schema."
        )
    if frame.columns.duplicated().any():
        dup = frame.columns[frame.columns.duplicated()][0]
        raise StrokeTableError(f"{where}: column '{dup}' appears twice; expected unique column names.")
    frame = frame.reset_index(drop=True)
    out: dict[str, Any] = {}
    for name in frame.columns:
        column = DOCUMENTED_COLUMNS.get(name)
        kind = column.kind if column else _extra_kind(frame[name])
        out[name] = _coerce(frame[name], name, kind, where)
    table = pd.DataFrame(out, index=pd.RangeIndex(len(frame)))
    _check_rows(table, where)
    order = [c for c in DOCUMENTED_COLUMNS if c in table.columns]
    order += [c for c in frame.columns if c not in DOCUMENTED_COLUMNS]
    return table[order]


def read_strokes(path: str | os.PathLike) -> pd.DataFrame:
    """Read and validate a stroke table from a ``.parquet`` or ``.csv`` file."""
    path = Path(path)
    if not path.is_file():
        raise StrokeTableError(f"{path}: no such file; expected a stroke table (.parquet or .csv).")
    suffix = path.suffix.lower()
    if suffix in (".parquet", ".pq"):
        try:
            frame = pd.read_parquet(path)
        except Exception as exc:  # pyarrow raises several types for a damaged file
            raise StrokeTableError(f"{path}: cannot be read as Parquet ({first_line(exc)}).") from exc
    elif suffix == ".csv":
        frame = _read_csv(path)
        if len(frame) == 0:
            raise StrokeTableError(f"{path}: has a header but no data rows; expected at least one stroke.")
        return validate_strokes(frame, path, first_line=2)
    else:
        raise StrokeTableError(f"{path}: unknown file type '{suffix}'; expected .parquet or .csv.")
    return validate_strokes(frame, path)


def read_metadata(path: str | os.PathLike) -> dict[str, Any]:
    """Give the metadata dictionary stored in a stroke table's Parquet file ({} if none)."""
    import pyarrow.parquet as pq

    raw = pq.read_schema(path).metadata or {}
    blob = raw.get(PARQUET_METADATA_KEY)
    return json.loads(blob) if blob else {}


def write_strokes(frame: pd.DataFrame, path: str | os.PathLike, *, force: bool = False,
                  metadata: dict[str, Any] | None = None, inputs: tuple = ()) -> Path:
    """Validate ``frame`` and write it atomically as Parquet or CSV (by the file's suffix).

    ``metadata`` (JSON-serialisable) is stored in the Parquet file's schema metadata.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".parquet", ".pq", ".csv"):
        raise StrokeTableError(f"{path}: unknown file type '{suffix}'; expected .parquet or .csv.")
    table = validate_strokes(frame)
    with atomic_output(path, force=force, inputs=inputs) as tmp:
        if suffix == ".csv":
            table.to_csv(tmp, index=False, na_rep="")
        else:
            write_parquet(table, tmp, metadata=metadata)
    return path


def write_parquet(frame: pd.DataFrame, path: str | os.PathLike,
                  metadata: dict[str, Any] | None = None) -> None:
    """Write any frame as Parquet, with ``metadata`` stored under the project's key."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    arrow = pa.Table.from_pandas(frame, preserve_index=False)
    if metadata is not None:
        merged = dict(arrow.schema.metadata or {})
        merged[PARQUET_METADATA_KEY] = json.dumps(metadata, sort_keys=True).encode()
        arrow = arrow.replace_schema_metadata(merged)
    pq.write_table(arrow, path)


def rally_codes(strokes: pd.DataFrame) -> np.ndarray:
    """Give every stroke's rally as an integer code, 0, 1, … in order of first appearance.

    A rally is a (``match_id``, ``rally_id``) pair: rally ids repeat across matches.
    """
    return pd.factorize(strokes["match_id"].astype(str) + "\x1f" + strokes["rally_id"].astype(str))[0]


# --- helpers -------------------------------------------------------------------------

class _Place(str):
    """The input's name in messages, which also names a row: by file line, or by row from 0."""

    first_line: int | None

    def __new__(cls, name: str, first_line: int | None = None) -> _Place:
        place = super().__new__(cls, name)
        place.first_line = first_line
        return place

    def row(self, row: int) -> str:
        return f"row {row}" if self.first_line is None else f"line {row + self.first_line}"


def _read_csv(path: Path) -> pd.DataFrame:
    """Read a CSV with every field as text; typing happens in validation.

    A wrong encoding, a wrong delimiter, a row with more fields than the header and a
    truncated last line are each named in one sentence, with the file's line.
    """
    raw = path.read_bytes()
    if not raw.strip():
        raise StrokeTableError(f"{path}: is empty; expected a CSV with a header row.")
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = raw[:exc.start].count(b"\n") + 1
        raise StrokeTableError(f"{path}: is not UTF-8 text (line {line}, byte {exc.start}); expected a UTF-8 CSV "
                               f"(re-save it as UTF-8).") from exc
    header = text.splitlines()[0]
    try:
        frame = pd.read_csv(io.StringIO(text), dtype=str, keep_default_na=False, na_values=[])
    except pd.errors.ParserError as exc:
        fields = re.search(r"Expected (\d+) fields in line (\d+), saw (\d+)", str(exc))
        if fields:
            expected, line, saw = fields.groups()
            raise StrokeTableError(f"{path}: line {line} has {saw} fields; expected {expected}, as in the "
                                   f"header.") from exc
        raise StrokeTableError(f"{path}: cannot be parsed as CSV ({first_line(exc)}).") from exc
    if len(frame.columns) == 1 and "match_id" not in frame.columns:
        for sep in (";", "\t", "|"):
            if sep in header:
                raise StrokeTableError(f"{path}: the header is one field holding {sep!r}; expected fields "
                                       f"separated by ',', not {sep!r}.")
    if not text.endswith(("\n", "\r")) and len(frame):
        last = next(csv.reader([text.splitlines()[-1]]), [])  # splitlines: a lone "\r" ends a line too
        if len(last) < len(frame.columns):
            raise StrokeTableError(f"{path}: appears truncated: its last line (line {len(frame) + 1}) has "
                                   f"{len(last)} of {len(frame.columns)} fields and no line end; expected a "
                                   f"complete CSV.")
    return frame


def _extra_kind(series: pd.Series) -> str:
    """Decide how to store an unknown column: numbers stay numbers, anything else is text."""
    if pd.api.types.is_bool_dtype(series) or pd.api.types.is_numeric_dtype(series):
        return "keep"
    text = series.astype(_STRING).str.strip()
    present = text.notna() & (text != "")
    if not present.any():
        return "text"
    if present.all() and text.str.fullmatch(r"[+-]?\d{1,18}").all():
        return "integer"
    parsed = pd.to_numeric(text.where(present), errors="coerce")
    return "number" if parsed[present].notna().all() else "text"


def _coerce(series: pd.Series, name: str, kind: str, where: _Place) -> pd.Series:
    """Give ``series`` in its canonical dtype, raising on the first value that does not fit."""
    if kind == "keep":
        return series
    if kind in ("float", "number", "index", "integer"):
        return _coerce_number(series, name, kind, where)
    text = series.astype(_STRING).str.strip()
    missing = text.isna() | (text == "")
    if kind == "id":
        if missing.any():
            row = int(np.flatnonzero(missing.to_numpy())[0])
            raise StrokeTableError(
                f"{where}: column '{name}', {where.row(row)}: expected a non-empty identifier, got a missing value.")
        return text
    if kind == "flag":
        return _coerce_flag(series, name, where)
    if kind in ("text", "optional_id"):
        return text.mask(missing)
    dtype = _CATEGORIES[kind]
    text = text.mask(missing)
    if kind in ("outcome", "handedness"):
        text = text.str.lower()
    bad = text.notna() & ~text.isin(dtype.categories)
    if kind == "outcome":
        bad |= text.isna()
    if bad.any():
        row = int(np.flatnonzero(bad.to_numpy())[0])
        got = series.iloc[row]
        raise StrokeTableError(
            f"{where}: column '{name}', {where.row(row)}: expected one of {', '.join(dtype.categories)}, got {got!r}.")
    return text.astype(object).astype(dtype)


def _coerce_flag(series: pd.Series, name: str, where: _Place) -> pd.Series:
    """Give a yes/no column as booleans (missing → False), rejecting any other value."""
    if pd.api.types.is_bool_dtype(series):
        return series.fillna(False).astype(bool)
    text = series.astype(_STRING).str.strip().str.lower().fillna("")
    known = {"true": True, "1": True, "false": False, "0": False, "": False, "1.0": True, "0.0": False}
    bad = ~text.isin(list(known))
    if bad.any():
        row = int(np.flatnonzero(bad.to_numpy())[0])
        raise StrokeTableError(f"{where}: column '{name}', {where.row(row)}: expected true or false, "
                               f"got {series.iloc[row]!r}.")
    return text.map(known).astype(bool)


def _coerce_number(series: pd.Series, name: str, kind: str, where: _Place) -> pd.Series:
    """Give a numeric column as float64 (int64 for ``stroke_index``), rejecting non-numbers."""
    if pd.api.types.is_bool_dtype(series):
        raise StrokeTableError(f"{where}: column '{name}', {where.row(0)}: expected a number, got a boolean column.")
    if pd.api.types.is_numeric_dtype(series):
        values = series.astype(float)
    else:
        text = series.astype(_STRING).str.strip()
        empty = text.isna() | (text == "") | text.str.lower().isin(["nan", "na", "null", "none"])
        values = pd.to_numeric(text.mask(empty), errors="coerce").astype(float)
        bad = values.isna() & ~empty
        if bad.any():
            row = int(np.flatnonzero(bad.to_numpy())[0])
            raise StrokeTableError(
                f"{where}: column '{name}', {where.row(row)}: expected a number, got {series.iloc[row]!r}.")
    array = values.to_numpy(dtype=float)
    if kind == "integer":
        return pd.Series(array.astype(np.int64), index=series.index, name=name)
    if kind == "index":
        bad = ~np.isfinite(array) | (array < 0) | (array != np.round(array))
        if bad.any():
            row = int(np.flatnonzero(bad)[0])
            raise StrokeTableError(
                f"{where}: column '{name}', {where.row(row)}: expected a non-negative integer, "
                f"got {series.iloc[row]!r}.")
        return pd.Series(array.astype(np.int64), index=series.index, name=name)
    infinite = np.isinf(array)
    if infinite.any():
        row = int(np.flatnonzero(infinite)[0])
        raise StrokeTableError(
            f"{where}: column '{name}', {where.row(row)}: expected a finite number or an empty value, "
            f"got {array[row]}.")
    return pd.Series(array, index=series.index, name=name)


def _check_rows(table: pd.DataFrame, where: _Place) -> None:
    """Check the rules that involve several columns or rows."""
    limits = {"bounce_x": HALF_LENGTH + BOUNCE_TOLERANCE, "bounce_y": HALF_WIDTH + BOUNCE_TOLERANCE}
    for name, limit in limits.items():
        values = table[name].to_numpy()
        far = np.abs(values) > limit
        if far.any():
            row = int(np.flatnonzero(far)[0])
            raise StrokeTableError(
                f"{where}: column '{name}', {where.row(row)}: expected a bounce on the table "
                f"(|{name}| ≤ {limit:.4g} m), got {values[row]:.4g}.")
    hitter = table["hitter"].to_numpy(dtype=object)
    receiver = table["receiver"].to_numpy(dtype=object)
    same = hitter == receiver
    if same.any():
        row = int(np.flatnonzero(same)[0])
        raise StrokeTableError(
            f"{where}: column 'receiver', {where.row(row)}: expected a player other than the hitter, "
            f"got {receiver[row]!r}.")
    shown = table["rally_winner"].notna().to_numpy()
    winner = table["rally_winner"].fillna("").to_numpy(dtype=object)
    stranger = shown & (winner != hitter) & (winner != receiver)
    if stranger.any():
        row = int(np.flatnonzero(stranger)[0])
        raise StrokeTableError(
            f"{where}: column 'rally_winner', {where.row(row)}: expected the hitter or the receiver, "
            f"got {winner[row]!r}.")
    rally = table.assign(rally_winner=winner).groupby(["match_id", "rally_id"], sort=False,
                                                      observed=True)["rally_winner"]
    changes = (rally.transform("nunique") > 1).to_numpy()
    if changes.any():
        row = int(np.flatnonzero(changes)[0])
        raise StrokeTableError(
            f"{where}: column 'rally_winner', {where.row(row)}: expected one winner per rally, got several in "
            f"rally {table['rally_id'].iloc[row]!r} of match {table['match_id'].iloc[row]!r}.")
    key = rally_codes(table)
    index = table["stroke_index"].to_numpy(dtype=np.int64)
    is_last = index == pd.Series(index).groupby(key).transform("max").to_numpy()
    unknown = (table["outcome"] == "unknown").to_numpy()
    early = unknown & ~is_last
    if early.any():
        row = int(np.flatnonzero(early)[0])
        raise StrokeTableError(
            f"{where}: column 'outcome', {where.row(row)}: expected 'unknown' only on a rally's last stroke, got it "
            f"on stroke {index[row]} of rally {table['rally_id'].iloc[row]!r} of match "
            f"{table['match_id'].iloc[row]!r}.")
    claimed = np.zeros(key.max() + 1 if len(key) else 0, dtype=bool)
    claimed[key[unknown]] = True
    if "let" in table.columns:
        claimed[key[table["let"].to_numpy(dtype=bool)]] = True
    claimed = claimed[key] & shown
    if claimed.any():
        row = int(np.flatnonzero(claimed)[0])
        raise StrokeTableError(
            f"{where}: column 'rally_winner', {where.row(row)}: expected no winner in a let or a rally whose last "
            f"outcome is unknown, got {winner[row]!r}.")
    duplicated = table.duplicated(["match_id", "rally_id", "stroke_index"])
    if duplicated.any():
        row = int(np.flatnonzero(duplicated.to_numpy())[0])
        raise StrokeTableError(
            f"{where}: column 'stroke_index', {where.row(row)}: expected each stroke_index once per rally, "
            f"got {table['stroke_index'].iloc[row]} again in rally {table['rally_id'].iloc[row]!r} "
            f"of match {table['match_id'].iloc[row]!r}.")

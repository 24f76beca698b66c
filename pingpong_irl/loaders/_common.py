"""Reading helpers the loaders share: paths, text encodings, CSV and JSON, numbers.

Every failure becomes a :class:`~pingpong_irl.LoaderError` whose message is one
sentence naming the file, the field and what was expected; nothing here lets a parser's
own exception (or a traceback) reach the user.
"""

from __future__ import annotations

import csv
import io
import json
import os
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from ..errors import LoaderError, first_line
from ..strokes import BOUNCE_TOLERANCE
from ..table import HALF_LENGTH, HALF_WIDTH

PathInput = str | os.PathLike | Sequence[str | os.PathLike]

PLAYING_AREA_HALF_LENGTH = 7.0
"""Half the length [m] of the ITTF minimum playing space, 14 m × 7 m (ITTF Handbook, regulations
for international competitions, playing conditions); a player recorded farther along x is an outlier."""
PLAYING_AREA_HALF_WIDTH = 3.5
"""Half the width [m] of the ITTF minimum playing space; a player farther across y is an outlier."""


def expand_paths(paths: PathInput, patterns: Iterable[str], what: str) -> list[Path]:
    """Give the files named by ``paths``: files as given, directories expanded by ``patterns``.

    ``what`` describes the expected files in messages ("Sony Ace CSV", …).
    """
    if isinstance(paths, (str, os.PathLike)):
        paths = [paths]
    files: list[Path] = []
    for given in paths:
        path = Path(given)
        if path.is_dir():
            found = sorted({p for pattern in patterns for p in path.glob(pattern) if p.is_file()})
            if not found:
                raise LoaderError(f"{path}: the folder holds no {what} files ({', '.join(patterns)}).")
            files.extend(found)
        elif path.is_file():
            files.append(path)
        else:
            raise LoaderError(f"{path}: no such file or folder; expected {what} files.")
    if not files:
        raise LoaderError(f"no input given; expected {what} files.")
    return files


def read_text(path: Path, encodings: Sequence[str] = ("utf-8-sig",), what: str = "text") -> tuple[str, str]:
    """Give a file's text and the encoding that decoded it (tried in order)."""
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise LoaderError(f"{path}: cannot be read ({exc.strerror or exc}); "
                          f"expected {article(what)} {what} file.") from exc
    if not raw.strip():
        raise LoaderError(f"{path}: is empty; expected {article(what)} {what} file.")
    error: UnicodeDecodeError | None = None
    for encoding in encodings:
        try:
            return raw.decode(encoding), encoding
        except UnicodeDecodeError as exc:
            error = error or exc
    assert error is not None
    names = {"utf-8-sig": "UTF-8", "utf-8": "UTF-8", "latin-1": "Latin-1"}
    raise LoaderError(f"{path}: is not {' or '.join(names.get(e, e) for e in encodings)} text "
                      f"(byte {error.start}); expected {article(what)} {what} file.")


def read_csv(path: Path, required: Sequence[str], what: str,
             encodings: Sequence[str] = ("utf-8-sig",)) -> tuple[pd.DataFrame, str]:
    """Read a CSV as text fields (empty fields missing) and check it holds ``required`` columns.

    Gives the frame and the encoding used. A wrong delimiter, a truncated last line, a
    header without data and a missing column are each reported in one sentence.
    """
    text, encoding = read_text(path, encodings, what)
    if "\x00" in text:
        raise LoaderError(f"{path}: holds NUL bytes, so it is binary, not a {what} file.")
    try:
        frame = pd.read_csv(io.StringIO(text), dtype=str, keep_default_na=False, na_values=[""],
                            skipinitialspace=False, engine="c")
    except pd.errors.EmptyDataError as exc:
        raise LoaderError(f"{path}: holds no header row; expected {article(what)} {what} file.") from exc
    except (pd.errors.ParserError, ValueError, OverflowError, csv.Error) as exc:
        raise LoaderError(f"{path}: cannot be parsed as CSV ({first_line(exc)}); "
                          f"expected {article(what)} {what} file.") from exc
    frame.columns = [str(c).strip() for c in frame.columns]
    missing = [c for c in required if c not in frame.columns]
    if missing:
        header = text.splitlines()[0] if text.splitlines() else ""
        hint = ""
        if len(frame.columns) == 1:
            for sep in (";", "\t", "|"):
                if sep in header:
                    hint = f" (the header is one field; is the delimiter {sep!r} instead of ',')"
                    break
        raise LoaderError(f"{path}: missing column '{missing[0]}'{hint}; expected the {what} columns "
                          f"{', '.join(required)}.")
    if len(frame) == 0:
        raise LoaderError(f"{path}: has a header but no data rows; expected at least one {what} row.")
    _check_truncation(path, text, len(frame.columns), what)
    return frame, encoding


def read_json(path: Path, what: str, encodings: Sequence[str] = ("utf-8-sig",)) -> Any:
    """Read a JSON file, naming the file and the position of a syntax error."""
    text, _ = read_text(path, encodings, what)
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise LoaderError(f"{path}: is not valid JSON ({exc.msg} at line {exc.lineno}, column {exc.colno}); "
                          f"expected {article(what)} {what} file.") from exc
    except RecursionError as exc:
        raise LoaderError(f"{path}: is nested too deeply to be a {what} file.") from exc


def numbers(frame: pd.DataFrame, column: str, path: Path, *, required: bool = False,
            scale: float = 1.0) -> np.ndarray:
    """Give a text column as floats (missing → NaN), raising on the first non-number.

    ``required`` makes a missing value an error too. Rows are named by file line
    (the header is line 1).
    """
    if column not in frame.columns:
        return np.full(len(frame), np.nan)
    text = frame[column].astype("string").str.strip()
    missing = (text.isna() | (text == "") | text.str.lower().isin(["nan", "na"])).to_numpy(dtype=bool)
    parsed = pd.to_numeric(text.mask(missing), errors="coerce")
    values = parsed.to_numpy(dtype=float, na_value=np.nan)
    bad = ~missing & ~np.isfinite(values)
    if bad.any():
        row = int(np.flatnonzero(bad)[0])
        raise LoaderError(f"{path}: column '{column}', line {row + 2}: expected a number, "
                          f"got {frame[column].iloc[row]!r}.")
    if required and missing.any():
        row = int(np.flatnonzero(missing)[0])
        raise LoaderError(f"{path}: column '{column}', line {row + 2}: expected a number, got an empty field.")
    return values * scale


def texts(frame: pd.DataFrame, column: str) -> pd.Series:
    """Give a text column stripped, as objects; missing, empty (or absent) values are NaN."""
    if column not in frame.columns:
        return pd.Series(np.nan, index=frame.index, dtype=object)
    text = frame[column].astype("string").str.strip()
    text = text.mask(text == "")
    return text.astype(object).where(text.notna(), np.nan)


def require_text(frame: pd.DataFrame, column: str, path: Path) -> pd.Series:
    """Give a text column, raising on the first missing value."""
    values = texts(frame, column)
    missing = values.isna().to_numpy()
    if missing.any():
        row = int(np.flatnonzero(missing)[0])
        raise LoaderError(f"{path}: column '{column}', line {row + 2}: expected a value, got an empty field.")
    return values


def bounce_on_table(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Tell which bounces (project frame, m) lie within the stroke table's tolerance of the surface.

    NaN bounces count as plausible (nothing to exclude).
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    far = (np.abs(x) > HALF_LENGTH + BOUNCE_TOLERANCE) | (np.abs(y) > HALF_WIDTH + BOUNCE_TOLERANCE)
    return ~far


def in_playing_area(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Tell which positions (project frame, m) lie inside the ITTF minimum playing space; NaN counts as inside."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    return ~((np.abs(x) > PLAYING_AREA_HALF_LENGTH) | (np.abs(y) > PLAYING_AREA_HALF_WIDTH))


def article(word: str) -> str:
    """Give 'a' or 'an' for ``word``."""
    return "an" if word[:1].lower() in "aeiou" else "a"


def describe(files: Sequence[Path]) -> str:
    """Name a set of input files in one message."""
    return str(files[0]) if len(files) == 1 else f"{files[0]} (and {len(files) - 1} more files)"


def _check_truncation(path: Path, text: str, n_columns: int, what: str) -> None:
    """Raise when the file's last line ends without a newline and holds fewer fields than the header."""
    if text.endswith(("\n", "\r")):
        return
    last = text.rsplit("\n", 1)[-1]
    try:
        fields = next(csv.reader([last]), [])
    except csv.Error:
        fields = []
    if len(fields) < n_columns:
        raise LoaderError(f"{path}: appears truncated (its last line has {len(fields)} of {n_columns} fields "
                          f"and no line end); expected a complete {what} file.")

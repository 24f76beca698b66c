"""What a loader read, produced, dropped and cannot supply: the load report.

Every loader gives a :class:`LoadResult`, the validated stroke table with its
:class:`LoadReport`. The report counts the source's records (``rows_read``), the strokes
written, every record dropped (by reason: nothing is dropped without one), every value
excluded as implausible (``flagged``: the stroke is kept, the value becomes NaN), and the
documented features the source cannot supply (from :func:`~pingpong_irl.compute_features`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import pandas as pd

from ..errors import LoaderError, StrokeTableError
from ..features import compute_features
from ..strokes import credit_forced_errors, rally_codes, validate_strokes


@dataclass(frozen=True)
class LoadReport:
    """Counts and notes of one load: what was read, written, dropped, flagged, unavailable."""

    source: str
    """Loader name (the CLI's FORMAT), also written to the strokes' ``source`` column."""
    files: tuple[str, ...]
    """The files read, in the order read."""
    rows_read: int
    """Records read from the source: CSV rows, JSON events or strokes, track samples."""
    strokes: int
    """Rows of the stroke table written."""
    rallies: int
    """Rallies in the stroke table."""
    dropped: Mapping[str, int] = field(default_factory=dict)
    """Source records not turned into strokes, by reason."""
    flagged: Mapping[str, int] = field(default_factory=dict)
    """Values excluded as implausible (set to NaN; the stroke is kept), by reason."""
    unavailable_features: Mapping[str, str] = field(default_factory=dict)
    """Documented features this source cannot supply, with the reason."""
    notes: tuple[str, ...] = ()
    """Rules and assumptions the loader applied (how winners were derived, frame rate …)."""
    settings: Mapping[str, Any] = field(default_factory=dict)
    """The loader's parameters as used."""

    def __post_init__(self) -> None:
        for name in ("rows_read", "strokes", "rallies"):
            value = getattr(self, name)
            if not isinstance(value, int) or value < 0:
                raise ValueError(f"LoadReport.{name}: expected a non-negative integer, got {value!r}.")
        for name in ("dropped", "flagged"):
            counts = getattr(self, name)
            bad = [k for k, v in counts.items() if not isinstance(v, int) or v <= 0]
            if bad:
                raise ValueError(f"LoadReport.{name}: expected positive counts, got {bad[0]!r}: {counts[bad[0]]!r}.")
            object.__setattr__(self, name, dict(sorted(counts.items())))
        object.__setattr__(self, "files", tuple(str(f) for f in self.files))
        object.__setattr__(self, "notes", tuple(self.notes))
        object.__setattr__(self, "unavailable_features", dict(self.unavailable_features))
        object.__setattr__(self, "settings", dict(self.settings))

    @property
    def dropped_total(self) -> int:
        """Number of source records dropped, all reasons together."""
        return sum(self.dropped.values())

    def to_dict(self) -> dict[str, Any]:
        """Give the report as plain data (the JSON that ``pingpong-irl load --report`` writes)."""
        return {
            "source": self.source, "files": list(self.files), "rows_read": self.rows_read,
            "strokes": self.strokes, "rallies": self.rallies, "dropped": dict(self.dropped),
            "flagged": dict(self.flagged), "unavailable_features": dict(self.unavailable_features),
            "notes": list(self.notes), "settings": dict(self.settings),
        }

    def summary(self) -> str:
        """Give a few lines a person can read."""
        lines = [f"{self.source}: {self.rows_read} records read from {len(self.files)} file(s) -> "
                 f"{self.strokes} strokes in {self.rallies} rallies"]
        lines += [f"  dropped {count}: {reason}" for reason, count in self.dropped.items()]
        lines += [f"  flagged {count}: {reason}" for reason, count in self.flagged.items()]
        lines += [f"  unavailable: {name} ({why})" for name, why in self.unavailable_features.items()]
        return "\n".join(lines)


class LoadResult(NamedTuple):
    """A loader's output: the validated stroke table and its report (unpacks as a pair)."""

    strokes: pd.DataFrame
    report: LoadReport


class Counter(dict):
    """Counts by reason; ``add`` ignores zero counts so that reports list only what happened."""

    def add(self, reason: str, count: int | bool = 1) -> None:
        count = int(count)
        if count:
            self[reason] = self.get(reason, 0) + count


def finish(frame: pd.DataFrame, *, source: str, files: Sequence[str], rows_read: int,
           dropped: Mapping[str, int], flagged: Mapping[str, int] = {}, notes: Sequence[str] = (),
           settings: Mapping[str, Any] | None = None) -> LoadResult:
    """Validate a loader's stroke frame, find its unavailable features and build the result.

    Strokes are sorted by match, rally and stroke index (rallies in order of first
    appearance); the ``source`` column is set to the loader's name.
    """
    where = files[0] if len(files) == 1 else f"{files[0]} (and {len(files) - 1} more files)"
    if len(frame) == 0:
        why = f" (every record was dropped, most as: {max(dropped, key=dropped.get)})" if dropped else ""
        raise LoaderError(f"{where}: holds no strokes{why}; expected at least one {source} stroke.")
    frame = frame.copy()
    frame["source"] = source
    order = pd.DataFrame({
        "m": pd.factorize(frame["match_id"])[0],
        "r": rally_codes(frame),
        "i": frame["stroke_index"].to_numpy(),
    })
    frame = frame.iloc[order.sort_values(["m", "r", "i"], kind="stable").index].reset_index(drop=True)
    frame, credited = credit_forced_errors(frame)
    if credited:
        notes = (*notes, f"{credited} strokes whose return failed (net/out) are 'winner' strokes: the receiver "
                         f"did not return a good ball")
    try:
        strokes = validate_strokes(frame, where)
    except StrokeTableError as exc:  # a loader bug or a source contradiction: still one sentence
        raise LoaderError(f"{str(exc).rstrip('.')} (in the strokes the {source} loader built).") from exc
    features = compute_features(strokes, validate=False)
    rallies = int(strokes.groupby(["match_id", "rally_id"], sort=False, observed=True).ngroups)
    report = LoadReport(source=source, files=tuple(files), rows_read=int(rows_read), strokes=len(strokes),
                        rallies=rallies, dropped=dict(dropped), flagged=dict(flagged),
                        unavailable_features=features.unavailable, notes=tuple(notes),
                        settings=dict(settings or {}))
    return LoadResult(strokes, report)

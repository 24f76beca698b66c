"""What a loader read, produced, dropped and cannot supply: the load report.

Every loader gives a :class:`LoadResult`, the validated stroke table with its
:class:`LoadReport`. The report counts the source's records (``rows_read``), the strokes
written, every record dropped (by reason: nothing is dropped without one), every value
excluded as implausible (``flagged``: the stroke is kept, the value becomes NaN), and the
documented features the source cannot supply (from :func:`~pingpong_irl.compute_features`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any, NamedTuple

import pandas as pd

from ..errors import LoaderError, StrokeTableError
from ..features import compute_features
from ..rallies import credit_forced_errors
from ..strokes import rally_codes, validate_strokes
from .identity import drop_repeated_matches, rename_players, spelling_aliases
from .scores import game_scores, score_summary, score_text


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
    unknown_outcomes: int = 0
    """Rallies whose end the source does not show: no winner, ``won``/``lost`` unavailable."""
    lets: int = 0
    """Rallies that are lets (replayed, not points): kept, marked, no winner."""
    games: tuple[Mapping[str, Any], ...] = ()
    """Per game (where the source has games): the score rebuilt from rally winners and whether it can be final
    (see :func:`~pingpong_irl.loaders.scores.game_scores`)."""
    duplicates: tuple[str, ...] = ()
    """Matches read twice (from several files) and the copy kept."""
    aliases: Mapping[str, str] = field(default_factory=dict)
    """Player names replaced, old → new (the source's own and the user's)."""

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
        object.__setattr__(self, "games", tuple(dict(g) for g in self.games))
        object.__setattr__(self, "duplicates", tuple(self.duplicates))
        object.__setattr__(self, "aliases", dict(self.aliases))

    @property
    def impossible_games(self) -> tuple[Mapping[str, Any], ...]:
        """The games whose rebuilt score no complete game ends with."""
        return tuple(g for g in self.games if g["status"] == "impossible")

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
            "unknown_outcomes": self.unknown_outcomes, "lets": self.lets,
            "games": [dict(g) for g in self.games], "impossible_games": [dict(g) for g in self.impossible_games],
            "duplicates": list(self.duplicates), "aliases": dict(self.aliases),
        }

    def summary(self) -> str:
        """Give a few lines a person can read."""
        lines = [f"{self.source}: {self.rows_read} records read from {len(self.files)} file(s) -> "
                 f"{self.strokes} strokes in {self.rallies} rallies"]
        lines += [f"  dropped {count}: {reason}" for reason, count in self.dropped.items()]
        lines += [f"  flagged {count}: {reason}" for reason, count in self.flagged.items()]
        lines += [f"  unavailable: {name} ({why})" for name, why in self.unavailable_features.items()]
        if self.unknown_outcomes:
            lines.append(f"  unknown outcome: {self.unknown_outcomes} rallies (no winner; won/lost unavailable)")
        if self.lets:
            lines.append(f"  lets: {self.lets} rallies (replayed, not points; kept, no winner)")
        if self.games:
            final = sum(g["status"] == "final" for g in self.games)
            lines.append(f"  games: {final} of {len(self.games)} end with a final score")
            lines += [f"  {g['status']} game: {g['match_id']} game {g['game']} {score_text(g)} ({g['why']})"
                      for g in self.games if g["status"] != "final"]
        lines += [f"  duplicate: {line}" for line in self.duplicates]
        lines += [f"  alias: {old} -> {new}" for old, new in self.aliases.items()]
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


OUTCOME_RULE = ("outcomes only where the source shows them: a rally whose end it does not show has an 'unknown' "
                "last outcome and no winner (won/lost unavailable), never a guessed 'winner'; a let is kept, "
                "marked and has no winner")


def finish(frame: pd.DataFrame, *, source: str, files: Sequence[str], rows_read: int,
           dropped: Mapping[str, int], flagged: Mapping[str, int] = {}, notes: Sequence[str] = (),
           settings: Mapping[str, Any] | None = None, duplicates: Sequence[str] = (),
           aliases: Mapping[str, str] | None = None) -> LoadResult:
    """Validate a loader's stroke frame, find its unavailable features, rebuild game scores and build the result.

    Strokes are sorted by match, rally and stroke index (rallies in order of first
    appearance); the ``source`` column is set to the loader's name.
    """
    where = files[0] if len(files) == 1 else f"{files[0]} (and {len(files) - 1} more files)"
    if len(frame) == 0:
        why = f" (every record was dropped, most as: {max(dropped, key=dropped.get)})" if dropped else ""
        raise LoaderError(f"{where}: holds no strokes{why}; expected at least one {source} stroke.")
    frame, repeats, left_out = drop_repeated_matches(frame)
    dropped = Counter(dropped)
    dropped.add("stroke of a match read twice (the copy with more values is kept)", left_out)
    renames, maybe = spelling_aliases(frame)
    frame = rename_players(frame, renames, where)
    renames.update(aliases or {})
    frame = rename_players(frame, aliases or {}, where)
    notes = [*notes, *[f"player {old!r} spelt {new!r} elsewhere in the source: merged as {new!r}"
                       for old, new in renames.items() if old not in (aliases or {})], *maybe,
             *[f"player {old!r} renamed {new!r} (alias given)" for old, new in (aliases or {}).items()]]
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
    unknown = int((strokes["outcome"] == "unknown").sum())
    lets = int(strokes.loc[strokes["let"], ["match_id", "rally_id"]].drop_duplicates().shape[0]) \
        if "let" in strokes.columns else 0
    games = game_scores(strokes)
    notes = [OUTCOME_RULE, *notes, *features.notes]
    if unknown:
        notes.append(f"{unknown} of {rallies} rallies have an unknown outcome")
    if games:
        notes.append(score_summary(games))
    report = LoadReport(source=source, files=tuple(files), rows_read=int(rows_read), strokes=len(strokes),
                        rallies=rallies, dropped=dict(dropped), flagged=dict(flagged),
                        unavailable_features=features.unavailable, notes=tuple(dict.fromkeys(notes)),
                        settings=dict(settings or {}), unknown_outcomes=unknown, lets=lets, games=tuple(games),
                        duplicates=(*duplicates, *repeats), aliases=renames)
    return LoadResult(strokes, report)


def with_aliases(result: LoadResult, aliases: Mapping[str, str], flag: str = "player_aliases") -> LoadResult:
    """Give a load's result with players renamed (old → new) in its strokes and report.

    Names the strokes do not hold are an error (``flag`` names the option in the message):
    a mistyped alias would otherwise do nothing.
    """
    strokes, report = result
    where = describe_files(report.files)
    present = set(strokes["hitter"].astype(str)) | set(strokes["receiver"].astype(str))
    unknown = [old for old in aliases if old not in present]
    if unknown:
        raise LoaderError(f"{where}: {flag} {unknown[0]}: no such player; expected one of "
                          f"{', '.join(sorted(present))}.")
    renamed = validate_strokes(rename_players(strokes, aliases, where), where)
    notes = (*report.notes, *[f"player {old!r} renamed {new!r} (alias given)" for old, new in aliases.items()])
    games = tuple(game_scores(renamed))
    return LoadResult(renamed, replace(report, notes=notes, aliases={**report.aliases, **aliases}, games=games))


def describe_files(files: Sequence[str]) -> str:
    """Name a load's input files in one message."""
    return files[0] if len(files) == 1 else f"{files[0]} (and {len(files) - 1} more files)"

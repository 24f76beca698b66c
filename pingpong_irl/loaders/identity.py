"""Who is who and what is what across a load: matches read twice, and player names.

A match read twice (two files of one match, such as a plain and an enriched annotation)
is kept once: two matches are the same when they have the same players and the same
rallies, told by their rally start times where both record times, else by each rally's
stroke count and winner. Player names are merged within a source only where the source
shows they are one person: spellings that differ only in case, accents, spaces or
hyphens. Names that merely could be one person (``LEBRUN`` beside ``ALEXIS-LEBRUN``) are
reported, not merged; a user who knows says so with an alias (``--player-alias OLD=NEW``).
"""

from __future__ import annotations

import re
import unicodedata
from collections.abc import Mapping

import numpy as np
import pandas as pd

from ..errors import LoaderError
from ..strokes import rally_codes

PLAYER_COLUMNS = ("hitter", "receiver", "rally_winner")


def drop_repeated_matches(frame: pd.DataFrame, files_of: Mapping[str, str] | None = None
                          ) -> tuple[pd.DataFrame, list[str], int]:
    """Give the strokes with each match read twice kept once, a report line per copy left out, and its strokes.

    Of two copies the one holding more values is kept (the first read on a tie).
    ``files_of`` names each match's file in the report lines.
    """
    if frame.empty:
        return frame, [], 0
    key = rally_codes(frame)
    first = np.unique(key, return_index=True)[1]
    rallies = frame.iloc[np.sort(first)]
    sizes = pd.Series(key).value_counts()
    players = (pd.concat([frame["match_id"], frame["hitter"]], axis=1).drop_duplicates()
               .groupby("match_id", sort=False)["hitter"].agg(lambda h: "\x1f".join(sorted(map(str, h)))))
    start = rallies.groupby("match_id", sort=False)["t_hit"].agg(
        lambda t: "" if t.isna().any() else ",".join(f"{v:.2f}" for v in t))
    winners = rallies.assign(n=sizes.reindex(rally_codes(rallies)).to_numpy()).groupby("match_id", sort=False).apply(
        lambda r: ",".join(f"{n}:{w}" for n, w in zip(r["n"], r["rally_winner"].astype(str))), include_groups=False)
    values = frame.notna().groupby(frame["match_id"], sort=False).sum().sum(axis=1)
    table = pd.DataFrame({"players": players, "start": start, "winners": winners, "values": values})
    table["order"] = np.arange(len(table))
    keep, lines, left_out = set(table.index), [], 0
    for by in ("start", "winners"):
        usable = table[(table[by] != "") & table.index.isin(keep)] if by == "start" else table[table.index.isin(keep)]
        for _, group in usable.groupby(["players", by], sort=False):  # a loop over repeated matches only
            if len(group) < 2:
                continue
            best = group.sort_values(["values", "order"], ascending=[False, True]).index[0]
            for match in group.index.drop(best):
                keep.discard(match)
                count = int((frame["match_id"] == match).sum())
                left_out += count
                what = "rally start times" if by == "start" else "stroke counts and winners of every rally"
                lines.append(f"match {_named(match, files_of)} repeats match {_named(best, files_of)} (same players, "
                             f"same {what}): kept {best!r} (more values), left out {match!r} ({count} strokes)")
    return frame[frame["match_id"].isin(keep)].reset_index(drop=True), lines, left_out


def spelling_aliases(frame: pd.DataFrame) -> tuple[dict[str, str], list[str]]:
    """Give the renames of names spelt two ways within the source, and notes of names that may be one person.

    A name is spelt two ways when the spellings agree up to case, accents, spaces and
    hyphens; the more frequent spelling is kept. A name whose words all appear in a longer
    name (``LEBRUN``, ``ALEXIS-LEBRUN``) may be one person: noted, never merged.
    """
    names = pd.concat([frame[c] for c in ("hitter", "receiver")]).dropna().astype(str).value_counts()
    keys = {name: _key(name) for name in names.index}
    renames: dict[str, str] = {}
    for _, group in pd.Series(keys).groupby(lambda n: "".join(keys[n])):  # a loop over player names
        if len(group) > 1:
            kept = max(group.index, key=lambda n: (names[n], n))
            renames.update({n: kept for n in group.index if n != kept})
    kept_names = [n for n in names.index if n not in renames and "/" not in n]
    notes = []
    for short in kept_names:
        for long in kept_names:
            words = set(keys[short])
            if short != long and words and words < set(keys[long]) and not any(w.isdigit() for w in words):
                notes.append(f"players {short!r} and {long!r} may be one person (the source does not show it): "
                             f"not merged; --player-alias {short}={long} merges them")
    return renames, notes


def rename_players(frame: pd.DataFrame, renames: Mapping[str, str], where: str) -> pd.DataFrame:
    """Give the strokes with player names replaced (hitter, receiver, rally winner); refuse a self-rally."""
    if not renames:
        return frame
    frame = frame.copy()
    for column in PLAYER_COLUMNS:
        if column in frame.columns:
            text = frame[column].astype(object)
            frame[column] = text.where(~text.isin(list(renames)), text.map(renames))
    same = (frame["hitter"].astype(str) == frame["receiver"].astype(str)).to_numpy()
    if same.any():
        row = int(np.flatnonzero(same)[0])
        raise LoaderError(f"{where}: player aliases make {frame['hitter'].iloc[row]!r} play against itself in rally "
                          f"{frame['rally_id'].iloc[row]!r}; expected aliases that keep a rally's two players apart.")
    return frame


def parse_aliases(items: list[str] | tuple[str, ...] | Mapping[str, str] | None, flag: str) -> dict[str, str]:
    """Give ``OLD=NEW`` texts as a mapping; ``flag`` names the option in messages."""
    if not items:
        return {}
    if isinstance(items, Mapping):
        pairs = list(items.items())
    else:
        pairs = []
        for item in items:
            old, sep, new = str(item).partition("=")
            if not sep or not old.strip() or not new.strip():
                raise LoaderError(f"{flag} {item!r}: expected OLD=NEW, two player names.")
            pairs.append((old.strip(), new.strip()))
    out: dict[str, str] = {}
    for old, new in pairs:
        if not isinstance(old, str) or not isinstance(new, str) or not old or not new or old == new:
            raise LoaderError(f"{flag} {old!r}={new!r}: expected two different, non-empty player names.")
        if out.get(old, new) != new:
            raise LoaderError(f"{flag} {old}: given twice, as {out[old]!r} and {new!r}; expected one name each.")
        out[old] = new
    chained = [old for old, new in out.items() if new in out]
    if chained:
        raise LoaderError(f"{flag} {chained[0]}={out[chained[0]]}: its new name is renamed again; expected "
                          f"each alias to give a final name.")
    return out


def _key(name: str) -> tuple[str, ...]:
    """Give a name's words without case, accents or punctuation."""
    plain = unicodedata.normalize("NFKD", name).encode("ascii", "ignore").decode().upper()
    return tuple(w for w in re.split(r"[^A-Z0-9]+", plain) if w)


def _named(match: str, files_of: Mapping[str, str] | None) -> str:
    return f"{match!r} ({files_of[match]})" if files_of and match in files_of else repr(match)

"""The players of a stroke table: strokes, rallies, matches and handedness where the table shows it.

What ``pingpong-irl players`` prints and the report's first table. Handedness comes from
the ``hitter_handedness`` of a player's own strokes and the ``receiver_handedness`` of
the strokes played to it; a player with neither is ``unknown`` (counted, never guessed)
and one recorded both ways is ``mixed``, with the counts.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from .strokes import rally_codes

PLAYER_COLUMNS = ("player", "strokes", "rallies", "matches", "handedness", "right", "left", "rallies_won",
                  "match_ids")
"""Columns of :func:`player_table`."""


def player_table(strokes: pd.DataFrame) -> pd.DataFrame:
    """Give one row per player (hitters and receivers), sorted by id.

    ``strokes`` are the strokes the player hit; ``rallies`` and ``matches`` count those it
    played in (hitting or receiving); ``right`` and ``left`` count the strokes whose
    recorded handedness of the player says so; ``rallies_won`` counts rallies whose
    recorded winner is the player (rallies without a recorded winner count for no one).
    """
    rally = rally_codes(strokes)
    hit = pd.DataFrame({"player": strokes["hitter"].astype(str), "rally": rally,
                        "match": strokes["match_id"].astype(str), "hand": _hands(strokes, "hitter_handedness"),
                        "hits": 1})
    got = pd.DataFrame({"player": strokes["receiver"].astype(str), "rally": rally,
                        "match": strokes["match_id"].astype(str), "hand": _hands(strokes, "receiver_handedness"),
                        "hits": 0})
    both = pd.concat([hit, got], ignore_index=True)
    both = both[both["player"].str.len() > 0]
    grouped = both.groupby("player", sort=True)
    hands = pd.crosstab(both["player"], both["hand"]).reindex(columns=["right", "left"], fill_value=0)
    table = pd.DataFrame({
        "strokes": grouped["hits"].sum(),
        "rallies": grouped["rally"].nunique(),
        "matches": grouped["match"].nunique(),
        "right": hands["right"],
        "left": hands["left"],
        "match_ids": grouped["match"].unique().map(sorted),
    })
    table["handedness"] = np.select([(table["right"] > 0) & (table["left"] > 0), table["right"] > 0,
                                     table["left"] > 0], ["mixed", "right", "left"], "unknown")
    winners = pd.DataFrame({"rally": rally, "winner": strokes["rally_winner"].astype(str)}).drop_duplicates("rally")
    won = winners[winners["winner"].str.len() > 0].groupby("winner")["rally"].nunique()
    table["rallies_won"] = won.reindex(table.index).fillna(0).astype(int)
    table = table.reset_index()
    return table[list(PLAYER_COLUMNS)]


def players_summary(strokes: pd.DataFrame) -> dict:
    """Give the player table as plain data (the JSON of ``pingpong-irl players``), with the unknowns counted."""
    table = player_table(strokes)
    players = {row["player"]: {k: (int(v) if isinstance(v, (np.integer, int)) else v)
                               for k, v in row.items() if k != "player"}
               for row in table.to_dict(orient="records")}
    rallies = int(np.unique(rally_codes(strokes)).size)
    return {"players": players, "strokes": int(len(strokes)), "rallies": rallies,
            "matches": int(strokes["match_id"].astype(str).nunique()),
            "handedness_unknown": int((table["handedness"] == "unknown").sum()),
            "handedness_mixed": int((table["handedness"] == "mixed").sum())}


def format_player_table(table: pd.DataFrame) -> str:
    """Give the player table as aligned text for the terminal."""
    shown = table.assign(match_ids=table["match_ids"].map(lambda m: ", ".join(m)))
    shown = shown.rename(columns={"match_ids": "match ids", "rallies_won": "won"})
    return shown.drop(columns=["right", "left"]).to_string(index=False)


def _hands(strokes: pd.DataFrame, column: str) -> pd.Series:
    """Give a handedness column as strings ('' where missing or absent)."""
    if column not in strokes.columns:
        return pd.Series("", index=strokes.index)
    return strokes[column].astype(object).where(strokes[column].notna(), "").astype(str)

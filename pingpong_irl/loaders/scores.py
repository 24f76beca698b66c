"""Game scores rebuilt from rally winners, and which of them no complete game can end with.

A game goes to 11 points with a lead of 2 (ITTF Handbook, Laws of Table Tennis 2.11):
11–x with x ≤ 9, or from 10–10 on, until one player leads by 2. A rebuilt score that
overshoots its end (12–0, 12–9: the game was over at 11–0, 11–9), stops short of one
(11–10, 10–10) or counts a rally that cannot be a point shows that the source holds rallies
that are not points (lets), misses some, or that a winner rule misreads rally ends. Lets
and rallies of unknown outcome are no points and are counted apart.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pandas as pd

from ..strokes import rally_codes

GAME_POINTS = 11
"""Points that win a game (with a lead of two)."""


def game_scores(strokes: pd.DataFrame) -> list[dict[str, Any]]:
    """Give, per (match, game) of a stroke table with a ``game`` column, its score and whether it can be final.

    Each entry: ``match_id``, ``game``, ``rallies``, ``points`` (rallies with a winner),
    ``lets``, ``unknown`` (rallies without a winner that are not lets), ``score`` (player →
    points, the game's two players), ``status`` and ``why`` (what is wrong, or ""). Status
    ``final``: the score is one a complete game ends with, reached at the last point;
    ``impossible``: points follow the game's end, or the game is unfinished yet a later game
    of the match follows; ``unfinished``: the match's last game stops before its end (the
    source may hold only part of it).
    """
    if "game" not in strokes.columns or strokes.empty:
        return []
    key = rally_codes(strokes)
    first = np.unique(key, return_index=True)[1]
    rallies = strokes.iloc[first]
    games = rallies["game"]
    known = games.notna().to_numpy()
    rallies = rallies[known]
    let = rallies["let"].to_numpy(dtype=bool) if "let" in rallies.columns else np.zeros(len(rallies), dtype=bool)
    frame = pd.DataFrame({"match_id": rallies["match_id"].astype(str).to_numpy(),
                          "game": rallies["game"].astype(str).to_numpy(), "let": let,
                          "winner": rallies["rally_winner"].astype(object).where(rallies["rally_winner"].notna(),
                                                                                 None).to_numpy(),
                          "a": rallies["hitter"].astype(str).to_numpy(),
                          "b": rallies["receiver"].astype(str).to_numpy()})
    out = []
    last_game = frame.groupby("match_id", sort=False)["game"].last()
    for (match, game), part in frame.groupby(["match_id", "game"], sort=False):  # a loop over games, not strokes
        players = list(dict.fromkeys([*part["a"], *part["b"]]))[:2]
        points = part[part["winner"].notna() & ~part["let"]]
        won_a = (points["winner"] == players[0]).to_numpy().astype(int)
        a, b = np.cumsum(won_a), np.cumsum(1 - won_a)
        score = {players[0]: int(a[-1]) if len(a) else 0, players[-1]: int(b[-1]) if len(b) else 0}
        why = _why(a, b, players)
        status = "final" if not why else "impossible" if why.startswith("the game was over") else "unfinished"
        if status == "unfinished" and game != last_game[match]:
            status, why = "impossible", why + ", yet the match's next game follows"
        unknown = int((part["winner"].isna() & ~part["let"]).sum())
        if unknown and why:
            why += f" ({unknown} rallies of unknown outcome are not counted)"
        out.append({"match_id": match, "game": _number(game), "rallies": len(part), "points": len(points),
                    "lets": int(part["let"].sum()), "unknown": unknown, "score": score, "status": status,
                    "why": why})
    return out


def score_summary(games: list[dict[str, Any]]) -> str:
    """Give one line: how many games end with a score a complete game can end with."""
    if not games:
        return ""
    bad = [g for g in games if g["status"] != "final"]
    text = (f"game scores rebuilt from rally winners: {len(games) - len(bad)} of {len(games)} games end with a "
            f"final score")
    if bad:
        text += "; not: " + "; ".join(f"{g['match_id']} game {g['game']} {score_text(g)} ({g['status']}: "
                                      f"{g['why']})" for g in bad)
    return text


def _why(a: np.ndarray, b: np.ndarray, players: list[str]) -> str:
    """Say why the running score (a, b) is not that of one complete game, or give ""."""
    if not len(a):
        return "no points"
    lead = np.abs(a - b)
    over = (np.maximum(a, b) >= GAME_POINTS) & (lead >= 2)
    if not over.any():
        return f"no one reached {GAME_POINTS} with a lead of 2"
    end = int(np.argmax(over))
    if end < len(a) - 1:
        return (f"the game was over at {a[end]}–{b[end]} after {end + 1} points, yet {len(a) - end - 1} "
                f"more points follow")
    return ""


def score_text(game: dict[str, Any]) -> str:
    """Give a game's score as 'A 11–9 B'."""
    (a, x), (b, y) = (list(game["score"].items()) * 2)[:2]
    return f"{a} {x}–{y} {b}"


def _number(value: str) -> int | str:
    try:
        number = float(value)
    except ValueError:
        return value
    return int(number) if number.is_integer() else value

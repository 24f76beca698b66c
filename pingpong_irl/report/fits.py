"""The fits a report runs itself: each player's reward, and the experts' against the novices per method.

Each player is fitted alone with relative-entropy IRL (sampled alternatives at its own
states, so no baseline player is needed) and a small rally bootstrap for the intervals.
With experts named, the experts together are also fitted against the novices (or every
other player) with every method. A fit that cannot be made is reported with its reason,
never replaced by a guess.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Sequence

import pandas as pd
from joblib import delayed

from ..errors import FitError, ReportError
from ..parallel import runner

MIN_STROKES = 30
"""A player who hit fewer strokes is not fitted (the report says so)."""
GROUP_METHODS = (("re", "RE"), ("mms", "MMS"), ("mmg", "MMG"))
"""The methods of the experts-against-novices fits, with their labels."""


def check_players(strokes: pd.DataFrame, ids: Sequence[str] | None, flag: str) -> list[str] | None:
    """Give ``ids`` after checking that every one hits in the table (the error names the CLI ``flag``)."""
    if ids is None:
        return None
    hitters = sorted(set(strokes["hitter"].astype(str)))
    for player in ids:
        if player not in hitters:
            raise ReportError(f"{flag}: player '{player}' hits no stroke in the stroke table; expected one of "
                              f"{', '.join(hitters)}.")
    return list(dict.fromkeys(ids))


def fit_players(strokes: pd.DataFrame, players: Sequence[str] | None = None, *, horizon: int = 1,
                bootstrap: int = 50, random_state: int = 0, n_jobs: int | None = None,
                progress: Callable | None = None) -> tuple[dict[str, dict], dict[str, str]]:
    """Fit each player alone; give (fits by player as ``IRLResult.to_dict()``, reasons for players not fitted).

    ``players`` defaults to every hitter; those with fewer than :data:`MIN_STROKES`
    strokes are not fitted.
    """
    counts = strokes["hitter"].astype(str).value_counts()
    chosen = sorted(counts.index) if players is None else list(players)
    fits, not_fitted = {}, {}
    todo = []
    for player in chosen:
        if counts.get(player, 0) < MIN_STROKES:
            not_fitted[player] = f"{counts.get(player, 0)} strokes, fewer than {MIN_STROKES}"
        else:
            todo.append(player)
    # One task per player (bootstraps inside run serially): the fits are seeded, so where they run does not matter.
    outcomes = runner(n_jobs)(delayed(_player_fit)(strokes, player, horizon, bootstrap, random_state)
                              for player in (progress(todo) if progress else todo))
    for player, (fit, reason) in zip(todo, outcomes, strict=True):
        if fit is not None:
            fits[player] = fit
        else:
            not_fitted[player] = reason
    return fits, not_fitted


def _player_fit(strokes: pd.DataFrame, player: str, horizon: int, bootstrap: int,
                random_state: int) -> tuple[dict | None, str | None]:
    """Give (the fit of ``player`` alone, None) or (None, why it could not be made)."""
    from ..irl import RelativeEntropyIRL

    estimator = RelativeEntropyIRL(horizon=horizon, bootstrap=bootstrap, random_state=random_state, n_jobs=1)
    try:
        return _quiet_fit(estimator, strokes, [player], None), None
    except FitError as exc:
        return None, str(exc).rstrip(".")


def fit_groups(strokes: pd.DataFrame, experts: Sequence[str], novices: Sequence[str] | None = None, *,
               horizon: int = 1, bootstrap: int = 50, random_state: int = 0, n_jobs: int | None = None,
               progress: Callable | None = None) -> tuple[dict[str, dict], dict[str, str]]:
    """Fit the experts together against the novices (default: every other player) with every method.

    Gives (fits by method label, reasons for methods that could not be fitted).
    """
    from ..irl import make_estimator

    fits, failed = {}, {}
    for method, label in (progress(list(GROUP_METHODS)) if progress else GROUP_METHODS):
        estimator = make_estimator(method, horizon=horizon, bootstrap=bootstrap, random_state=random_state,
                                   n_jobs=n_jobs)
        try:
            fits[label] = _quiet_fit(estimator, strokes, list(experts), None if novices is None else list(novices))
        except FitError as exc:
            failed[label] = str(exc).rstrip(".")
    return fits, failed


def receiver_hand(strokes: pd.DataFrame, player: str) -> str | None:
    """Give the handedness of every receiver of ``player``'s strokes when it is one and the same, else None."""
    if "receiver_handedness" not in strokes.columns:
        return None
    hands = strokes.loc[strokes["hitter"].astype(str) == player, "receiver_handedness"]
    known = set(hands.dropna().astype(str))
    return known.pop() if len(known) == 1 and hands.notna().all() else None


def _quiet_fit(estimator, strokes: pd.DataFrame, experts: list[str], baseline) -> dict:
    """Fit and give the result dict; the fit's warnings are kept in its diagnostics, not printed."""
    from ..errors import FitWarning

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FitWarning)
        return estimator.fit(strokes, experts, baseline).result_.to_dict()

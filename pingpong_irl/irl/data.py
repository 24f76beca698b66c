"""A stroke table turned into the arrays a fit needs: chosen features, windows, who is expert and who baseline."""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import pandas as pd

from ..errors import FitError, FitWarning
from ..features import check_feature_names, compute_features
from ..strokes import rally_codes, validate_strokes
from ..windows import window_means, window_members

MOSTLY_MISSING = 0.5
"""Share of the fitted players' rally strokes above which a missing feature is left out of a default fit."""
MISSING_WARNING = 0.2
"""Share of the experts' strokes left out for missing feature values above which a fit warns."""


@dataclass
class StrokeData:
    """A stroke table turned into arrays for a fit: selected features, windows, who is who."""

    strokes: pd.DataFrame
    names: tuple[str, ...]
    values: np.ndarray
    """(n, d) raw features of every stroke."""
    members: np.ndarray
    """(n, H) rows of each stroke's window (−1 past its end)."""
    windows: np.ndarray
    """(n, d) raw mean features of each stroke's window."""
    rally: np.ndarray
    """(n,) integer code of each stroke's rally (for the rally bootstrap)."""
    expert_rows: np.ndarray
    baseline_rows: np.ndarray
    experts: tuple[str, ...]
    baseline: tuple[str, ...]
    info: dict


def prepare_strokes(strokes: pd.DataFrame, experts, baseline, horizon: int, features=None, *,
                    needs_baseline: bool = True, windows: bool = True) -> StrokeData:
    """Turn the full stroke table into the arrays a fit needs (see :class:`StrokeData`).

    Raises :class:`FitError` for unknown players, an expert who is also in the baseline,
    no baseline strokes (when ``needs_baseline``), fewer than two usable expert windows,
    or a horizon no expert window reaches.
    """
    table = validate_strokes(strokes)
    computed = compute_features(table, validate=False)
    names = _chosen_features(features, computed.values.columns, computed.unavailable)
    experts, baseline = resolve_players(table, experts, baseline, needs_baseline)
    fitted = np.isin(table["hitter"].to_numpy(dtype=object), experts + baseline)
    left_out = {}
    if features is None:  # default: every available feature, but not those most fitted strokes lack
        names, left_out = _drop_mostly_missing(computed.values, names, fitted & (table["stroke_index"].to_numpy() > 0))
    values = computed.values[list(names)].to_numpy(dtype=float)
    members = window_members(table, horizon if windows else 1)
    means = window_means(values, members)
    finite = np.isfinite(means).all(axis=1)
    hitter = table["hitter"].to_numpy(dtype=object)
    is_expert = np.isin(hitter, experts)
    is_baseline = np.isin(hitter, baseline)
    expert_rows = np.flatnonzero(is_expert & finite)
    baseline_rows = np.flatnonzero(is_baseline & finite)
    dropped = int(((is_expert | is_baseline) & ~finite).sum())
    missing = _missing_note(means, is_expert, names)
    if len(expert_rows) < 2:
        raise _about("experts", f"{len(expert_rows)} usable stroke(s) of {', '.join(experts)} "
                       f"({int(is_expert.sum())} in the table, {int((is_expert & ~finite).sum())} with missing "
                       f"features{missing}); expected at least 2.")
    if (is_expert & ~finite).sum() > MISSING_WARNING * is_expert.sum():
        warnings.warn(f"experts: {int((is_expert & ~finite).sum())} of {int(is_expert.sum())} strokes left out for "
                      f"missing feature values{missing}.", FitWarning, stacklevel=3)
    if needs_baseline and len(baseline_rows) == 0:
        raise _about("baseline", f"no usable baseline strokes (players: {', '.join(baseline) or 'none'}); "
                       f"expected strokes of players other than the experts.")
    if windows and horizon > 1 and not ((members[expert_rows, 1:] >= 0).any()):
        raise FitError(f"horizon {horizon}: none of the experts' {len(expert_rows)} usable strokes has a later "
                       f"usable stroke of the same player in its rally ({int((is_expert & ~finite).sum())} left out "
                       f"for missing features{missing}); too few strokes for this horizon.")
    rally = rally_codes(table)
    info = {"unavailable": dict(computed.unavailable), "left_out_mostly_missing": left_out,
            "dropped_windows": dropped,
            "n_strokes": len(table), "feature_notes": list(computed.notes)}
    return StrokeData(table, names, values, members, means, rally, expert_rows, baseline_rows, experts, baseline,
                      info)


def _drop_mostly_missing(values: pd.DataFrame, names, rows: np.ndarray) -> tuple[tuple[str, ...], dict]:
    """Give the features without those missing on more than :data:`MOSTLY_MISSING` of ``rows``, and a note of each.

    A feature a source records only for some strokes (Lyon's hit position, hence
    ``angle_lateral``, only for serves) would otherwise leave out every stroke without it.
    """
    if not rows.any():
        return tuple(names), {}
    missing = values.loc[rows, list(names)].isna().mean()
    dropped = {name: f"missing for {share:.0%} of the fitted players' rally strokes" for name, share in
               missing.items() if share > MOSTLY_MISSING}
    kept = tuple(n for n in names if n not in dropped)
    if not kept:
        return tuple(names), {}
    for name, reason in dropped.items():
        warnings.warn(f"feature '{name}' is {reason}: left out of the fit (--features {name} fits it on the strokes "
                      f"that have it).", FitWarning, stacklevel=4)
    return kept, dropped


def _missing_note(means: np.ndarray, rows: np.ndarray, names) -> str:
    """Give ", most often <feature> (n)" for the feature most often missing in the windows on ``rows``, or ""."""
    counts = (~np.isfinite(means[rows])).sum(axis=0)
    if counts.max(initial=0) == 0:
        return ""
    worst = int(np.argmax(counts))
    return f", most often '{names[worst]}' ({int(counts[worst])}; --features chooses the features)"


def resolve_players(strokes: pd.DataFrame, experts, baseline, needs_baseline: bool = True
                    ) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """Give (experts, baseline) as tuples of player ids who hit in ``strokes``, checked."""
    hitters = sorted(set(strokes["hitter"].astype(str)))
    experts = player_list(experts, "experts")
    if not experts:
        raise _about("experts", "no player id given; expected one or more ids of players who hit in the table.")
    for player in experts:
        if player not in hitters:
            raise _about("experts", f"player '{player}' hits no stroke in the stroke table; expected one of "
                           f"{', '.join(hitters)}.")
    if baseline is None:
        baseline = tuple(p for p in hitters if p not in experts)
    else:
        baseline = player_list(baseline, "baseline")
        for player in baseline:
            if player in experts:
                raise _about("baseline", f"player '{player}' is also an expert; expected disjoint experts and "
                               f"baseline.")
            if player not in hitters:
                raise _about("baseline", f"player '{player}' hits no stroke in the stroke table; expected one of "
                               f"{', '.join(hitters)}.")
    if needs_baseline and not baseline:
        raise _about("baseline", "no baseline strokes, since every player who hits is an expert; expected "
                       "strokes of at least one other player.")
    return experts, tuple(baseline)


def _about(argument: str, text: str) -> FitError:
    """Give the error about a player-list argument, named as the API has it and as the command line's flag."""
    return FitError(f"{argument}: {text}", cli=f"--{argument}: {text}")


def as_window_matrix(values, names, where: str, ndim: int = 2) -> tuple[np.ndarray, tuple[str, ...]]:
    """Give precomputed windows as a finite float matrix and their feature names (a DataFrame's columns or given)."""
    if isinstance(values, pd.DataFrame):
        names = tuple(values.columns) if names is None else tuple(names)
        matrix = values[list(names)].to_numpy(dtype=float)
    else:
        matrix = np.asarray(values, dtype=float)
        if matrix.ndim != ndim:
            raise FitError(f"{where}: expected a {ndim}-d array ({'rows × ' * (ndim - 1)}features), got shape "
                           f"{matrix.shape}.")
        names = tuple(f"f{i}" for i in range(matrix.shape[-1])) if names is None else tuple(names)
    if matrix.shape[-1] != len(names):
        raise FitError(f"{where}: {matrix.shape[-1]} columns but {len(names)} feature names; expected one name each.")
    if len(matrix) == 0:
        raise FitError(f"{where}: no rows; expected at least one window.")
    if not np.isfinite(matrix).all():
        raise FitError(f"{where}: holds NaN or infinite values; expected finite features.")
    return matrix, names


def player_list(ids, where: str) -> tuple[str, ...]:
    """Give player ids (a list or a comma-separated string) as a tuple of unique strings."""
    if isinstance(ids, str):
        ids = [p for p in (s.strip() for s in ids.split(",")) if p]
    try:
        out = tuple(dict.fromkeys(str(p) for p in ids))
    except TypeError:
        raise FitError(f"{where}: expected player ids (a list or a comma-separated string), got {ids!r}.") from None
    return out


def _chosen_features(requested, available, unavailable: Mapping[str, str]) -> tuple[str, ...]:
    """Give the features to fit: the requested ones (all available by default) that the data supplies."""
    available = tuple(available)
    if requested is None:
        return available
    names = check_feature_names([requested] if isinstance(requested, str) else requested)
    for name in names:
        if name not in available:
            warnings.warn(f"feature '{name}' is not available in this stroke table "
                          f"({unavailable.get(name, 'no values')}): left out.", FitWarning, stacklevel=4)
    chosen = tuple(n for n in names if n in available)
    if not chosen:
        raise FitError("features: none of the requested features is available in this stroke table; expected "
                       f"some of {', '.join(available)}.")
    return chosen

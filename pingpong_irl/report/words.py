"""Plain-words statements of what a fit says a player prefers, how sure that is, and what the data cannot say.

A weight is a preference when its 95 % interval excludes 0 ("clear"); when the interval
covers 0 the honest answer is "cannot tell"; without an interval (no bootstrap) the
direction is stated with "how sure is unknown". Statements never go beyond the fit: a
feature the fit left out is not mentioned as a preference, and the limits of the data
(features it cannot supply, few strokes, assumed handedness, fit warnings) are listed.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from .shapes import CLEAR, NO_INTERVAL, UNCERTAIN, weight_frame

FEW_STROKES = 250
"""Below this many fitted strokes a player's intervals are wide, and the report says so."""

_DEPTH = {"short": "short (near the net)", "mid": "half-long", "long": "long (near the end line)"}
_SIDE = {"fh": "the forehand", "mid": "the middle", "bh": "the backhand"}

PHRASES: dict[str, tuple[str, str]] = {
    **{f"cell_{d}_{s}": (f"prefers balls to {_SIDE[s]}, {_DEPTH[d]}", f"avoids balls to {_SIDE[s]}, {_DEPTH[d]}")
       for d in _DEPTH for s in _SIDE},
    "edge_side": ("keeps balls away from the side lines", "plays wide, close to the side lines"),
    "edge_end": ("plays short of the end line", "plays deep, close to the end line"),
    "opp_distance": ("plays away from the receiver, making it move", "plays close to the receiver"),
    "opp_motion": ("plays the way the receiver is already moving", "plays against the receiver's movement"),
    "ball_speed": ("prefers fast balls", "prefers slow balls"),
    "angle_lateral": ("angles balls toward the receiver's backhand side",
                      "angles balls toward the receiver's forehand side"),
    "angle_elevation": ("prefers high, arching balls", "prefers flat balls"),
    "elbow_distance": ("plays away from the receiver's elbow", "plays at the receiver's elbow"),
    "smash": ("likes to smash", "avoids smashing"),
    "won": ("values winning the point with the shot", "weighs winning the point negatively (unexpected)"),
    "lost": ("weighs losing the point positively (unexpected)", "avoids errors (net and out balls)"),
}
"""What a positive and a negative weight on each documented feature mean, in words."""

SURE = {CLEAR: "clear: interval excludes 0", UNCERTAIN: "cannot tell: interval covers 0",
        NO_INTERVAL: "no interval computed: how sure is unknown"}


@dataclass(frozen=True)
class Statement:
    """One feature's preference in words, with the numbers it rests on."""

    feature: str
    text: str
    """The statement with how sure it is, e.g. "prefers fast balls (clear: interval excludes 0)"."""
    phrase: str
    """The direction alone ("prefers fast balls"), empty when it cannot be told."""
    certainty: str
    """:data:`~pingpong_irl.report.shapes.CLEAR`, ``UNCERTAIN`` or ``NO_INTERVAL``."""
    per_std: float
    low: float
    high: float


def feature_statement(feature: str, per_std: float, low: float = np.nan, high: float = np.nan) -> Statement:
    """Give one weight in words: its direction (from the sign) and how sure (from the interval)."""
    from .shapes import interval_status

    certainty = str(interval_status(np.array([low]), np.array([high]))[0])
    positive, negative = PHRASES.get(feature, (f"prefers more {feature}", f"prefers less {feature}"))
    phrase = positive if per_std > 0 else negative if per_std < 0 else ""
    if certainty == UNCERTAIN:
        phrase, text = "", f"{feature}: cannot tell (interval {low:+.2f} to {high:+.2f} covers 0)"
    elif not phrase:
        text = f"{feature}: no preference found (weight 0, no interval)"
    else:
        text = f"{phrase} ({SURE[certainty]})"
    return Statement(feature, text, phrase, certainty, float(per_std), float(low), float(high))


def fit_statements(fit: Mapping) -> list[Statement]:
    """Give every fitted feature's statement, strongest clear preferences first, then the rest by |weight|."""
    frame = weight_frame(fit).dropna(subset=["per_std"])
    rank = {CLEAR: 0, NO_INTERVAL: 1, UNCERTAIN: 2}
    frame = frame.assign(_rank=frame["status"].map(rank), _size=-frame["per_std"].abs())
    frame = frame.sort_values(["_rank", "_size"], kind="stable")
    return [feature_statement(name, row["per_std"], row["low"], row["high"]) for name, row in frame.iterrows()]


def describe_player(player: str, fit: Mapping, *, top: int = 5) -> dict:
    """Give a player's summary sentence and its clear, directional and cannot-tell statements."""
    statements = fit_statements(fit)
    clear = [s for s in statements if s.certainty == CLEAR]
    unsure = [s for s in statements if s.certainty == UNCERTAIN]
    directional = [s for s in statements if s.certainty == NO_INTERVAL and s.per_std != 0]
    diagnostics = fit.get("diagnostics") or {}
    strokes = diagnostics.get("n_windows")
    what = f"{str(fit.get('method', '')).upper()}, horizon {fit.get('horizon')}"
    if strokes is not None:
        what += f", {strokes} strokes fitted"
    if clear:
        said = "; ".join(s.phrase for s in clear[:top])
        more = f"; and {len(clear) - top} more" if len(clear) > top else ""
        sentence = f"{player} ({what}) — clear ({SURE[CLEAR].split(': ')[1]}): {said}{more}."
    elif directional:
        said = "; ".join(s.phrase for s in directional[:top])
        sentence = f"{player} ({what}) — {SURE[NO_INTERVAL]}: {said}."
    else:
        sentence = f"{player} ({what}): the data cannot tell any preference apart from 0."
    if unsure:
        sentence += f" Cannot tell for {len(unsure)} of {len(statements)} features (their intervals cover 0)."
    return {"player": player, "sentence": sentence, "clear": clear, "directional": directional,
            "cannot_tell": unsure, "strokes": strokes}


def data_limits(*, unavailable: Mapping[str, str] | None = None, fits: Mapping[str, Mapping] | None = None,
                not_fitted: Mapping[str, str] | None = None, notes: Sequence[str] = (),
                handedness_unknown: Sequence[str] = (), few_strokes: int = FEW_STROKES) -> list[str]:
    """Give sentences on what the data cannot say: unavailable features, thin fits, players not fitted, assumptions."""
    lines = [f"The data cannot supply {name} ({why}): it is left out of every fit, not filled in."
             for name, why in (unavailable or {}).items()]
    for player, fit in (fits or {}).items():
        diagnostics = fit.get("diagnostics") or {}
        strokes = diagnostics.get("n_windows")
        if strokes is not None and strokes < few_strokes:
            lines.append(f"{player}: only {strokes} strokes fitted (fewer than {few_strokes}): intervals are wide, "
                         f"and a preference not called clear may still be real.")
        lines += [f"{player}: {warning}" for warning in diagnostics.get("warnings", [])]
    lines += [f"{player}: not fitted ({why})." for player, why in (not_fitted or {}).items()]
    if handedness_unknown:
        lines.append(f"Handedness unknown for {len(handedness_unknown)} player(s) ({', '.join(handedness_unknown)}): "
                     f"forehand and backhand cells of balls played to them assume a right-handed receiver.")
    lines += [f"Assumption: {note}." for note in notes]
    return lines

"""The documented reward features (docs/design.md §4), vectorised over a stroke table.

Every feature is a function of one stroke's state and action, computed in the hitter's
frame (see :mod:`pingpong_irl.table`). :func:`compute_features` gives a
:class:`StrokeFeatures`: one row per stroke, one column per available feature, and a
report of which features the table cannot supply and which assumptions were made.

A ball that failed (``net``, ``out``) has no placement: its cell, edge, opponent and
elbow features are 0 and its failure is carried by ``lost``. A ball that landed but whose
bounce the source did not measure gets NaN there (cells from ``bounce_cell`` if given).
"""

from __future__ import annotations

from collections.abc import Collection, Mapping
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from .errors import FeatureError
from .strokes import CELL_LABELS, ID_COLUMNS, validate_strokes
from .table import HALF_LENGTH, HALF_WIDTH, cell_indices, hitter_side_sign

DEFAULT_SMASH_THRESHOLD = 15.0
"""Ball speed [m/s] from which a stroke counts as a smash."""
DEFAULT_ELBOW_OFFSET = 0.2
"""Lateral offset [m] of the playing elbow from the body, toward the forehand: assumed when not measured,
and where the simulator's players hold it."""


@dataclass(frozen=True)
class FeatureInfo:
    """What one documented feature means: its symbol in the source study, unit and inputs."""

    name: str
    symbol: str
    unit: str
    description: str
    inputs: tuple[str, ...]
    needs_landing: bool = True  # only strokes that land on the receiver's half use the inputs


CELL_FEATURES: tuple[str, ...] = tuple(f"cell_{label}" for label in CELL_LABELS)
"""The nine one-hot table-cell features, short/mid/long × fh/mid/bh."""

_DEPTH_WORD = {"short": "nearest the net", "mid": "middle third", "long": "nearest the end line"}
_SIDE_WORD = {"fh": "forehand", "mid": "middle", "bh": "backhand"}

FEATURES: dict[str, FeatureInfo] = {
    **{
        f"cell_{d}_{s}": FeatureInfo(
            f"cell_{d}_{s}", f"c_{d}_{s}", "1",
            f"1 when the ball lands in the receiver's {_DEPTH_WORD[d]} third, {_SIDE_WORD[s]} side",
            ("bounce_x", "bounce_y"))
        for d in ("short", "mid", "long") for s in ("fh", "mid", "bh")
    },
    "edge_side": FeatureInfo("edge_side", "δtx", "m", "distance of the bounce to the nearest side line",
                             ("bounce_y",)),
    "edge_end": FeatureInfo("edge_end", "δty", "m", "distance of the bounce to the receiver's end line",
                            ("bounce_x",)),
    "opp_distance": FeatureInfo("opp_distance", "δo", "m",
                                "how far the receiver must move sideways to the bounce",
                                ("bounce_y", "receiver_y")),
    "opp_motion": FeatureInfo("opp_motion", "vo", "m/s",
                              "receiver's lateral speed toward the ball (negative: against its movement)",
                              ("bounce_y", "receiver_y", "receiver_vy")),
    "ball_speed": FeatureInfo("ball_speed", "vb", "m/s", "ball speed just after the hit",
                              ("vx", "vy", "vz"), needs_landing=False),
    "angle_lateral": FeatureInfo("angle_lateral", "θz", "rad",
                                 "direction in the table plane from the x axis, positive toward the backhand",
                                 ("vx", "vy"), needs_landing=False),
    "angle_elevation": FeatureInfo("angle_elevation", "θy", "rad",
                                   "elevation of the outgoing ball: flat (0) versus high",
                                   ("vx", "vy", "vz"), needs_landing=False),
    "elbow_distance": FeatureInfo("elbow_distance", "δelbow", "m",
                                  "lateral distance of the ball at the receiver's hitting line to its elbow",
                                  ("hit_x", "hit_y", "bounce_x", "bounce_y", "receiver_y")),
    "smash": FeatureInfo("smash", "smash", "1", "1 when the ball speed reaches the smash threshold",
                         ("vx", "vy", "vz"), needs_landing=False),
    "won": FeatureInfo("won", "won", "1", "1 on the stroke that won the rally (the receiver failed)",
                       ("outcome",), needs_landing=False),
    "lost": FeatureInfo("lost", "lost", "1", "1 on the stroke that lost the rally (net or out)",
                        ("outcome",), needs_landing=False),
}
FEATURE_NAMES: tuple[str, ...] = tuple(FEATURES)
"""Every documented feature, in the documented order."""


@dataclass(frozen=True)
class StrokeFeatures:
    """Features of a stroke table: values, what is unavailable and why, assumptions made."""

    values: pd.DataFrame
    """One row per stroke (same index as the strokes), one column per available feature."""
    unavailable: dict[str, str] = field(default_factory=dict)
    """Documented features the table cannot supply, with the reason."""
    missing_counts: dict[str, int] = field(default_factory=dict)
    """Available features that are NaN on some strokes (inputs missing there): how many."""
    notes: tuple[str, ...] = ()
    """Assumptions made (default handedness, estimated elbow, hitting line)."""
    settings: dict[str, float | str] = field(default_factory=dict)

    @property
    def available(self) -> tuple[str, ...]:
        """Names of the features that were computed."""
        return tuple(self.values.columns)

    def with_ids(self, strokes: pd.DataFrame) -> pd.DataFrame:
        """Give the identifying columns of ``strokes`` followed by the feature columns."""
        ids = strokes.loc[self.values.index, list(ID_COLUMNS)]
        return pd.concat([ids, self.values], axis=1)

    def report(self) -> dict:
        """Give the availability report as plain data (for JSON)."""
        return {
            "available": list(self.available),
            "unavailable": dict(self.unavailable),
            "missing_counts": dict(self.missing_counts),
            "notes": list(self.notes),
            "settings": dict(self.settings),
        }


def compute_features(strokes: pd.DataFrame, *, smash_threshold: float = DEFAULT_SMASH_THRESHOLD,
                     elbow_offset: float = DEFAULT_ELBOW_OFFSET, default_handedness: str = "right",
                     validate: bool = True) -> StrokeFeatures:
    """Give the documented features of every stroke, in the hitter's frame.

    ``smash_threshold`` [m/s] sets the ``smash`` feature; ``elbow_offset`` [m] places the
    receiver's elbow beside its body when the table holds no measured elbow;
    ``default_handedness`` is assumed for receivers whose handedness is missing. Pass
    ``validate=False`` only for a table that :func:`validate_strokes` has already checked.
    """
    if not np.isfinite(smash_threshold) or smash_threshold <= 0:
        raise FeatureError(f"smash_threshold: expected a positive speed in m/s, got {smash_threshold!r}.")
    if not np.isfinite(elbow_offset) or elbow_offset < 0:
        raise FeatureError(f"elbow_offset: expected a non-negative distance in m, got {elbow_offset!r}.")
    if default_handedness not in ("right", "left"):
        raise FeatureError(f"default_handedness: expected 'right' or 'left', got {default_handedness!r}.")
    if validate:
        strokes = validate_strokes(strokes)
    n = len(strokes)
    col = _ColumnReader(strokes)
    notes: list[str] = []
    forehand = _forehand_direction(strokes, default_handedness, notes)
    given_cell = (strokes["bounce_cell"].cat.codes.to_numpy() if "bounce_cell" in strokes.columns
                  else np.full(n, -1))
    columns = {name: col(name) for name in _SHOT_COLUMNS}
    outcome = strokes["outcome"].cat.codes.to_numpy()
    values = shot_features(columns, outcome, forehand, given_cell=given_cell,
                           smash_threshold=smash_threshold, elbow_offset=elbow_offset)

    unknown = outcome == OUTCOME_CODES["unknown"]
    landed = (outcome < 2) | (unknown & np.isfinite(columns["bounce_x"]))
    if "let" in strokes.columns:  # a let is replayed: its rally is no point, won nor lost
        let = strokes["let"].fillna(False).to_numpy(dtype=bool)
        for name in ("won", "lost"):
            if name in values:
                values[name] = np.where(let, np.nan, values[name])
        if let.any():
            notes.append(f"won, lost: unavailable for the {int(let.sum())} strokes of lets (replayed, not points)")
    if unknown.any():
        notes.append(f"won, lost: unavailable for {int(unknown.sum())} last strokes of rallies whose end the "
                     f"source does not show")
    if "elbow_distance" in values:
        no_line = landed & ~np.isfinite(columns["receiver_x"])
        if no_line.any():
            notes.append(f"elbow_distance: receiver_x missing for {int(no_line.sum())} of {n} strokes: "
                         f"hitting line taken at the end line (x = {HALF_LENGTH} m)")
        estimated = landed & ~np.isfinite(columns["receiver_elbow_y"])
        if estimated.any():
            notes.append(f"elbow_distance: elbow not measured for {int(estimated.sum())} of {n} strokes: "
                         f"receiver_y offset {elbow_offset} m toward the forehand side")
    bx = columns["bounce_x"]
    use_given = landed & ~np.isfinite(bx) & (given_cell >= 0)
    unavailable, missing = _availability(strokes, col, values, landed, use_given)
    if "elbow_distance" in unavailable:  # its assumptions describe a feature the table does not get
        notes = [note for note in notes if not note.startswith("elbow_distance:")]
    frame = pd.DataFrame({k: v for k, v in values.items() if k not in unavailable}, index=strokes.index)
    settings = {"smash_threshold": float(smash_threshold), "elbow_offset": float(elbow_offset),
                "default_handedness": default_handedness}
    return StrokeFeatures(frame, unavailable, missing, tuple(notes), settings)


OUTCOME_CODES = {"in": 0, "winner": 1, "net": 2, "out": 3, "unknown": 4}
"""Integer codes of the outcomes, as :func:`shot_features` takes them."""

_SHOT_COLUMNS = ("hit_x", "hit_y", "vx", "vy", "vz", "bounce_x", "bounce_y", "receiver_x", "receiver_y",
                 "receiver_vy", "receiver_elbow_y")


def shot_features(columns: Mapping[str, np.ndarray], outcome: np.ndarray, forehand: np.ndarray | float = 1.0,
                  *, given_cell: np.ndarray | None = None, smash_threshold: float = DEFAULT_SMASH_THRESHOLD,
                  elbow_offset: float = DEFAULT_ELBOW_OFFSET,
                  only: Collection[str] | None = None) -> dict[str, np.ndarray]:
    """Give every documented feature as arrays, from stroke columns in the project frame.

    The array-level core of :func:`compute_features`, for callers that score many
    hypothetical shots (the simulator's planner, sampled alternatives): no pandas, no
    validation, any array shape. ``columns`` maps stroke-table column names to arrays
    (absent ones count as NaN); ``outcome`` holds :data:`OUTCOME_CODES`; ``forehand`` is
    +1 for a right-handed receiver and −1 for a left-handed one; ``given_cell`` holds
    indices into the nine cells (−1: none) used where the bounce was not measured.
    ``only`` names the features wanted (default: all): the planner scores thousands of
    shots on a few weighed features and need not compute the others.
    """
    wanted = set(FEATURE_NAMES if only is None else only)
    outcome = np.asarray(outcome)
    shape = np.broadcast(*columns.values(), outcome).shape

    def get(name: str) -> np.ndarray:
        value = columns.get(name)
        return np.full(shape, np.nan) if value is None else np.broadcast_to(np.asarray(value, dtype=float), shape)

    forehand = np.broadcast_to(np.asarray(forehand, dtype=float), shape)
    sign = hitter_side_sign(get("hit_x"), get("vx"), get("bounce_x"))
    bx, by = sign * get("bounce_x"), sign * get("bounce_y")
    failed = (outcome == 2) | (outcome == 3)
    unended = outcome == 4  # the source does not show how the rally ended
    placed = np.isfinite(bx) & np.isfinite(by) & (bx > 0.0) & ~failed
    bx_in = np.clip(bx, 0.0, HALF_LENGTH)
    by_in = np.clip(by, -HALF_WIDTH, HALF_WIDTH)
    values: dict[str, np.ndarray] = {}

    # Table cells: from the bounce where measured, else from the source's placement cell.
    if not wanted.isdisjoint(CELL_FEATURES):
        depth, side = cell_indices(bx_in, forehand * by_in)
        cell_code = np.where(placed, depth * 3 + side, np.where(failed, -1, -2))
        if given_cell is not None:
            cell_code = np.where((cell_code == -2) & (given_cell >= 0), given_cell, cell_code)
        unknown = cell_code == -2
        for k, name in enumerate(CELL_FEATURES):
            if name in wanted:
                values[name] = np.where(unknown, np.nan, (cell_code == k).astype(float))

    def placement(value: np.ndarray) -> np.ndarray:
        return np.where(placed, value, np.where(failed, 0.0, np.nan))

    if "edge_side" in wanted:
        values["edge_side"] = placement(HALF_WIDTH - np.abs(by_in))
    if "edge_end" in wanted:
        values["edge_end"] = placement(HALF_LENGTH - bx_in)
    ry = sign * get("receiver_y")
    offset = by_in - ry
    if "opp_distance" in wanted:
        values["opp_distance"] = placement(np.abs(offset))
    if "opp_motion" in wanted:
        values["opp_motion"] = placement(sign * get("receiver_vy") * np.sign(offset))
    if not wanted.isdisjoint(("ball_speed", "angle_lateral", "angle_elevation", "smash")):
        vx, vy, vz = sign * get("vx"), sign * get("vy"), get("vz")
        speed = np.sqrt(vx * vx + vy * vy + vz * vz)
        if "ball_speed" in wanted:
            values["ball_speed"] = speed
        if "angle_lateral" in wanted:
            values["angle_lateral"] = -forehand * np.arctan2(vy, vx)
        if "angle_elevation" in wanted:
            values["angle_elevation"] = np.arctan2(vz, np.hypot(vx, vy))
    if "elbow_distance" in wanted:
        values["elbow_distance"] = placement(_elbow_distance(
            sign * get("hit_x"), sign * get("hit_y"), bx_in, by_in, sign * get("receiver_x"), ry,
            sign * get("receiver_elbow_y"), forehand, elbow_offset))
    if "smash" in wanted:
        values["smash"] = np.where(np.isnan(speed), np.nan, (speed >= smash_threshold).astype(float))
    if "won" in wanted:
        values["won"] = np.where(unended, np.nan, (outcome == 1).astype(float))
    if "lost" in wanted:
        values["lost"] = np.where(unended, np.nan, failed.astype(float))
    return values


def receiver_forehand(strokes: pd.DataFrame, default_handedness: str = "right") -> np.ndarray:
    """Give +1 where the receiver's forehand is at +y of the hitter's frame (right-handed), else −1.

    The ``forehand`` argument of :func:`shot_features` for a validated stroke table;
    a missing handedness counts as ``default_handedness``.
    """
    return _forehand_direction(strokes, default_handedness, [])


def feature_table(features: list[str] | tuple[str, ...] | None = None) -> pd.DataFrame:
    """Give the metadata of the documented features (symbol, unit, description) as a table."""
    names = FEATURE_NAMES if features is None else tuple(features)
    unknown = [f for f in names if f not in FEATURES]
    if unknown:
        raise FeatureError(f"features: unknown feature '{unknown[0]}'; expected one of {', '.join(FEATURE_NAMES)}.")
    rows = [{"name": f, "symbol": FEATURES[f].symbol, "unit": FEATURES[f].unit,
             "description": FEATURES[f].description} for f in names]
    return pd.DataFrame(rows).set_index("name")


def check_feature_names(names, where: str = "features") -> tuple[str, ...]:
    """Give ``names`` as a tuple after checking each is a documented feature."""
    names = tuple(names)
    for name in names:
        if name not in FEATURES:
            raise FeatureError(
                f"{where}: unknown feature '{name}'; expected one of {', '.join(FEATURE_NAMES)}.")
    return names


# --- helpers -------------------------------------------------------------------------

class _ColumnReader:
    """Reads optional numeric columns as float arrays, NaN when the column is absent."""

    def __init__(self, strokes: pd.DataFrame):
        self._strokes = strokes
        self._n = len(strokes)
        self._cache: dict[str, np.ndarray] = {}

    def __call__(self, name: str) -> np.ndarray:
        if name not in self._cache:
            if name in self._strokes.columns:
                self._cache[name] = self._strokes[name].to_numpy(dtype=float, na_value=np.nan)
            else:
                self._cache[name] = np.full(self._n, np.nan)
        return self._cache[name]

    def has(self, name: str) -> bool:
        return name in self._strokes.columns


def _forehand_direction(strokes: pd.DataFrame, default: str, notes: list[str]) -> np.ndarray:
    """Give +1 where the receiver's forehand is at +y in the hitter's frame (right-handed), else −1."""
    n = len(strokes)
    if "receiver_handedness" in strokes.columns:
        codes = strokes["receiver_handedness"].cat.codes.to_numpy()  # right=0, left=1, missing=-1
    else:
        codes = np.full(n, -1)
    unknown = int(np.count_nonzero(codes < 0))
    if unknown:
        notes.append(f"receiver handedness missing for {unknown} of {n} strokes: assumed {default}-handed")
        codes = np.where(codes < 0, 0 if default == "right" else 1, codes)
    return np.where(codes == 1, -1.0, 1.0)


def _elbow_distance(hx: np.ndarray, hy: np.ndarray, bx: np.ndarray, by: np.ndarray, line_x: np.ndarray,
                    ry: np.ndarray, elbow: np.ndarray, forehand: np.ndarray, elbow_offset: float) -> np.ndarray:
    """Give the lateral distance, at the receiver's hitting line, of the ball from its elbow.

    All inputs are in the hitter's frame. The ball's path in the table plane is the
    straight line from the hit through the bounce (no lateral force acts on it but drag);
    the hitting line is x = receiver_x, or the end line where that is missing; a missing
    elbow is ``elbow_offset`` from the receiver's body toward its forehand.
    """
    line_x = np.where(np.isfinite(line_x), line_x, HALF_LENGTH)
    run = bx - hx
    with np.errstate(invalid="ignore", divide="ignore"):
        slope = np.where(np.abs(run) > 1e-6, (by - hy) / run, 0.0)
    ball_y = by + slope * (line_x - bx)
    elbow = np.where(np.isfinite(elbow), elbow, ry + forehand * elbow_offset)
    return np.abs(ball_y - elbow)


def _availability(strokes: pd.DataFrame, col: _ColumnReader, values: dict[str, np.ndarray],
                  landed: np.ndarray, given_cell: np.ndarray) -> tuple[dict[str, str], dict[str, int]]:
    """Decide which features the table cannot supply, and count strokes where one is NaN.

    A feature is unavailable when, over the strokes that need its inputs (those that
    landed, for placement features), some input holds no value at all.
    """
    unavailable: dict[str, str] = {}
    missing: dict[str, int] = {}
    everyone = np.ones(len(strokes), dtype=bool)
    for name, info in FEATURES.items():
        rows = landed if info.needs_landing else everyone
        if name in CELL_FEATURES and given_cell.any():
            lacking = []
        else:
            lacking = [c for c in info.inputs if c != "outcome" and not _has_values(col, c, rows)]
        if name == "elbow_distance" and lacking == ["receiver_y"] and _has_values(col, "receiver_elbow_y", rows):
            lacking = []
        if lacking:
            absent = [c for c in lacking if not col.has(c)]
            reason = (f"needs {', '.join(lacking)}, which the table "
                      + ("does not have" if absent else "holds no values of"))
            unavailable[name] = reason
            continue
        nan = int(np.count_nonzero(np.isnan(values[name])))
        if nan:
            missing[name] = nan
    return unavailable, missing


def _has_values(col: _ColumnReader, name: str, rows: np.ndarray) -> bool:
    """Tell whether column ``name`` exists and holds a finite value on ``rows`` (if any need it)."""
    return col.has(name) and (not rows.any() or bool(np.isfinite(col(name)[rows]).any()))

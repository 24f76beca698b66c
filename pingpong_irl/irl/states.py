"""State vectors of strokes (docs/design.md §4): the situation when the hitter strikes, in the hitter's frame.

A stroke's state holds the hit position, the incoming ball (the previous stroke of the
rally, played by the opponent: its speed, its angles and where it bounced, turned into
this hitter's frame), the hitter's and receiver's positions and the receiver's velocity
where the table has them, and an explicit ``serve`` indicator. A serve has no incoming
ball: its incoming columns are NaN, never invented. The estimators compare states by
distance (most similar state, k-NN regression) on :meth:`StrokeStates.standardised`,
where a missing value sits at the column's mean and serves are set far apart from other
strokes so that serves are matched with serves.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from ..table import hitter_side_sign
from ..windows import rally_offset_rows

STATE_COLUMNS: tuple[str, ...] = (
    "hit_x", "hit_y", "hit_z",
    "in_speed", "in_angle_lateral", "in_angle_elevation", "in_bounce_x", "in_bounce_y",
    "hitter_x", "hitter_y", "receiver_x", "receiver_y", "receiver_vx", "receiver_vy",
    "stretch", "moved",
    "serve",
)
"""Every state column, in order. ``in_*`` describe the incoming ball in the hitter's frame:
speed [m/s], lateral angle [rad] from the −x direction (positive toward +y of the hitter's
frame), elevation [rad] at the opponent's hit, and its bounce on the hitter's half [m].
``stretch`` is how far [m] the ball is from the hitter's body sideways at the hit, ``moved``
how far [m] the hitter moved sideways since its own previous stroke of the rally: a stretched
or hurried hitter plays worse shots."""

INCOMING_COLUMNS = ("in_speed", "in_angle_lateral", "in_angle_elevation", "in_bounce_x", "in_bounce_y")
_OPTIONAL = ("hitter_x", "hitter_y", "receiver_x", "receiver_y", "receiver_vx", "receiver_vy")
_Z_LIKE = {"hit_z"}

SERVE_SEPARATION = 100.0
"""Distance, in standard deviations, set between serves and other strokes in standardised states."""


@dataclass(frozen=True)
class StrokeStates:
    """State vectors of a stroke table: values, the columns used, and what was left out and why."""

    values: pd.DataFrame
    """One row per stroke (the table's order), one column per state column used, hitter's frame."""
    unavailable: dict[str, str] = field(default_factory=dict)
    """State columns the table cannot supply, with the reason."""
    notes: tuple[str, ...] = ()

    @property
    def columns(self) -> tuple[str, ...]:
        """Names of the state columns used."""
        return tuple(self.values.columns)

    def scale(self, rows: np.ndarray | None = None) -> StateScale:
        """Give the per-column mean and std of the states on ``rows`` (all if None)."""
        values = self.values.to_numpy(dtype=float)
        if rows is not None:
            values = values[rows]
        return StateScale.of(values, self.columns)

    def standardised(self, scale: StateScale | None = None, rows: np.ndarray | None = None) -> np.ndarray:
        """Give the states on ``rows`` as distances are taken on them (see :class:`StateScale`)."""
        values = self.values.to_numpy(dtype=float)
        if rows is not None:
            values = values[rows]
        scale = StateScale.of(values, self.columns) if scale is None else scale
        return scale.transform(values)

    def report(self) -> dict:
        """Give the columns used, those left out and the notes as plain data (for JSON)."""
        return {"columns": list(self.columns), "unavailable": dict(self.unavailable), "notes": list(self.notes)}


@dataclass(frozen=True)
class StateScale:
    """Standardisation of state columns: z-scores, a missing value at 0, serves set apart."""

    columns: tuple[str, ...]
    mean: np.ndarray
    std: np.ndarray

    @classmethod
    def of(cls, values: np.ndarray, columns: tuple[str, ...]) -> StateScale:
        """Give the scale of ``values`` (rows are strokes), ignoring missing values."""
        values = np.asarray(values, dtype=float)
        finite = np.isfinite(values)
        count = finite.sum(axis=0)
        safe = np.where(finite, values, 0.0)
        mean = np.divide(safe.sum(axis=0), count, out=np.zeros(values.shape[1]), where=count > 0)
        var = np.divide(np.where(finite, (values - mean) ** 2, 0.0).sum(axis=0), count,
                        out=np.zeros(values.shape[1]), where=count > 0)
        return cls(tuple(columns), mean, np.sqrt(var))

    def transform(self, values: np.ndarray) -> np.ndarray:
        """Give z-scores of ``values``: missing values at 0, constant columns 0, serves ±SERVE_SEPARATION/2."""
        values = np.asarray(values, dtype=float)
        spread = np.where(self.std > 0, self.std, 1.0)
        z = np.where(np.isfinite(values), (values - self.mean) / spread, 0.0)
        z[:, self.std <= 0] = 0.0
        if "serve" in self.columns:
            k = self.columns.index("serve")
            z[:, k] = np.where(values[:, k] > 0.5, 0.5, -0.5) * SERVE_SEPARATION
        return z


def stroke_states(strokes: pd.DataFrame) -> StrokeStates:
    """Give the state vector of every stroke of a validated stroke table, in the hitter's frame.

    Optional columns (hitter and receiver positions, receiver velocity) are used where
    the table holds values of them; a stroke whose previous stroke is not in the table
    (other than a serve) gets NaN incoming columns, counted in the notes.
    """
    n = len(strokes)
    col = {name: strokes[name].to_numpy(dtype=float, na_value=np.nan)
           for name in ("hit_x", "hit_y", "hit_z", "vx", "vy", "vz", "bounce_x", "bounce_y")}
    sign = hitter_side_sign(col["hit_x"], col["vx"])
    values: dict[str, np.ndarray] = {"hit_x": sign * col["hit_x"], "hit_y": sign * col["hit_y"],
                                     "hit_z": col["hit_z"]}

    serve = strokes["stroke_index"].to_numpy() == 0
    previous = rally_offset_rows(strokes, (-1,))[:, 0]
    has_previous = previous >= 0
    rows = np.maximum(previous, 0)

    def incoming(name: str) -> np.ndarray:
        return np.where(has_previous, col[name][rows], np.nan)

    in_vx, in_vy, in_vz = sign * incoming("vx"), sign * incoming("vy"), incoming("vz")
    values["in_speed"] = np.sqrt(in_vx**2 + in_vy**2 + in_vz**2)
    values["in_angle_lateral"] = np.arctan2(in_vy, -in_vx)
    values["in_angle_elevation"] = np.arctan2(in_vz, np.hypot(in_vx, in_vy))
    values["in_bounce_x"] = sign * incoming("bounce_x")
    values["in_bounce_y"] = sign * incoming("bounce_y")

    unavailable: dict[str, str] = {}
    notes: list[str] = []
    for name in _OPTIONAL:
        if name not in strokes.columns:
            unavailable[name] = "the table does not have this column"
            continue
        raw = strokes[name].to_numpy(dtype=float, na_value=np.nan)
        if not np.isfinite(raw).any():
            unavailable[name] = "the table holds no values of this column"
            continue
        values[name] = raw if name in _Z_LIKE else sign * raw
        missing = int((~np.isfinite(raw)).sum())
        if missing:
            notes.append(f"{name}: missing for {missing} of {n} strokes (taken at the mean in distances)")
    if "hitter_y" in values:
        body = strokes["hitter_y"].to_numpy(dtype=float, na_value=np.nan)
        values["stretch"] = np.abs(col["hit_y"] - body)
        own_previous = rally_offset_rows(strokes, (-2,))[:, 0]
        values["moved"] = np.where(own_previous >= 0, np.abs(body - body[np.maximum(own_previous, 0)]), np.nan)
    values["serve"] = serve.astype(float)

    orphans = int((~serve & ~has_previous).sum())
    if orphans:
        notes.append(f"incoming ball unknown for {orphans} of {n} strokes whose previous stroke is not in the table")
    if n and not (~serve).any():
        for name in INCOMING_COLUMNS:
            unavailable[name] = "every stroke is a serve"
            values.pop(name)
    order = [c for c in STATE_COLUMNS if c in values]
    frame = pd.DataFrame({c: values[c] for c in order}, index=strokes.index)
    return StrokeStates(frame, unavailable, tuple(notes))

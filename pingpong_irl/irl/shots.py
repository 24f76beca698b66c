"""Shots in the hitter's frame: what the recorded strokes were, and the alternatives a player could have played.

A shot is an aim on the receiver's half (where the ball is meant to bounce) and, where the
data has launches, a launch velocity. :class:`StrokeShots` holds the recorded strokes as
shots; :class:`ShotProposal` draws alternatives uniformly over the aims and the speeds a
player could play from its state, with the launch that lands the ball at the aim when the
flight model explains the recorded launches (``"ballistic"``), or with the elevation drawn
within the recorded range otherwise (``"uniform"``). See ``docs/rewards.md``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd
from sklearn.ensemble import HistGradientBoostingRegressor

from ..errors import FitError
from ..features import OUTCOME_CODES, receiver_forehand
from ..parallel import one_thread
from ..strokes import rally_codes
from ..table import HALF_LENGTH, HALF_WIDTH, hitter_side_sign
from .states import StateScale, stroke_states

PROPOSAL_PERCENTILES = (1.0, 99.0)
"""Percentiles of the fitted strokes' speeds and elevations that bound the proposal."""
TOP_SPEED_QUANTILE = 0.95
"""Quantile of the recorded speeds at similar states taken as the fastest shot a player can play there."""
TOP_SPEED_TREES = {"max_iter": 100, "learning_rate": 0.1, "max_leaf_nodes": 15}
"""Gradient-boosted trees of the quantile regression of the fastest shot on the state. Fewer or smaller trees
are cheaper (a quantile tree's leaves cost a percentile each) but cost MMG about 0.03 of median cosine on the
skilled-opponent grid (50 trees of 8 leaves at rate 0.2, or 100 of 8 at 0.1; ``docs/rewards.md``, fit cost)."""
FLIGHT_MODEL_TOLERANCE = 0.15
"""Median distance [m] from recorded bounces to the flight model's landings up to which launches are trusted."""
TOPSPIN_LIMITS = (-200.0, 300.0)
"""Topspin range [rad/s] of the launch table."""
ELEVATION_METHODS = ("auto", "ballistic", "uniform")
_RECEIVER_COLUMNS = ("hit_x", "hit_y", "hit_z", "receiver_x", "receiver_y", "receiver_vy", "receiver_elbow_y")


@dataclass(frozen=True)
class AimedShots:
    """Shots at n strokes, k each, in the hitter's frame: aims (n, k), speed, launch velocity (n, k, 3), usable."""

    aim_x: np.ndarray
    aim_y: np.ndarray
    speed: np.ndarray
    velocity: np.ndarray
    valid: np.ndarray
    net_clearance: np.ndarray | None = None
    """(n, k) height [m] above the net of ballistic launches (−inf: none reaches the aim); None without them."""

    def actions(self) -> np.ndarray:
        """Give (n, k, 4): aim x, aim y, speed and elevation (NaN where the data has no launches)."""
        v = self.velocity
        elevation = np.arctan2(v[..., 2], np.hypot(v[..., 0], v[..., 1]))
        return np.stack([self.aim_x, self.aim_y, self.speed, elevation], axis=-1)


@dataclass(frozen=True)
class StrokeShots:
    """The recorded strokes of a table as shots, with what the models of their outcomes need."""

    strokes: pd.DataFrame
    sign: np.ndarray
    """+1 where the project frame is the hitter's frame, −1 where it is turned."""
    hit: np.ndarray
    """(n, 3) hit position, hitter's frame."""
    velocity: np.ndarray
    """(n, 3) launch velocity, hitter's frame (NaN where not recorded)."""
    landing: np.ndarray
    """(n, 2) where the ball came down, hitter's frame: the recorded bounce, for a failed ball the flight model's
    landing of its launch when launches are trusted, the centre of the source's placement cell where only that
    is recorded; NaN where unknown."""
    landing_box: np.ndarray
    """(n, 4) x low, x high, y low, y high of the placement cell where only the cell is recorded (NaN elsewhere)."""
    outcome: np.ndarray
    """Outcome codes (:data:`pingpong_irl.features.OUTCOME_CODES`)."""
    states: np.ndarray
    """(n, p) standardised state vectors (:mod:`.states`)."""
    state_columns: tuple[str, ...]
    folds: np.ndarray
    """Cross-fitting fold of each stroke (by rally)."""
    forehand: np.ndarray
    players: np.ndarray
    """(n, 2) codes of the hitter and the receiver (NaN for a player the fit did not see)."""
    has_launch: bool
    trusted_launch: bool

    @classmethod
    def of(cls, strokes: pd.DataFrame, rows: np.ndarray | None, n_folds: int, trusted_launch: bool, *,
           state_scale: StateScale | None = None, state_columns: tuple[str, ...] | None = None,
           player_codes: dict[str, int] | None = None) -> StrokeShots:
        """Give the strokes as shots; states are standardised by ``state_scale`` (default: on ``rows``)."""
        col = {c: strokes[c].to_numpy(dtype=float, na_value=np.nan) if c in strokes.columns
               else np.full(len(strokes), np.nan) for c in ("hit_x", "hit_y", "hit_z", "vx", "vy", "vz",
                                                              "bounce_x", "bounce_y", "spin_x", "spin_y")}
        sign = hitter_side_sign(col["hit_x"], col["vx"], col["bounce_x"])
        hit = np.stack([sign * col["hit_x"], sign * col["hit_y"], col["hit_z"]], axis=-1)
        velocity = np.stack([sign * col["vx"], sign * col["vy"], col["vz"]], axis=-1)
        landing = np.stack([sign * col["bounce_x"], sign * col["bounce_y"]], axis=-1)
        box = _cell_boxes(strokes, receiver_forehand(strokes))
        by_cell = ~np.isfinite(landing).all(axis=1) & np.isfinite(box).all(axis=1)
        landing[by_cell] = np.column_stack([box[by_cell, :2].mean(axis=1), box[by_cell, 2:].mean(axis=1)])
        box[~by_cell] = np.nan
        outcome = strokes["outcome"].cat.codes.to_numpy()
        has_launch = bool(np.isfinite(velocity if rows is None else velocity[rows]).all(axis=1).any())
        if trusted_launch:
            from ..ballistics import landing as fly_to_table

            failed = (np.isin(outcome, (OUTCOME_CODES["net"], OUTCOME_CODES["out"]))
                      & np.isfinite(velocity).all(axis=1) & np.isfinite(hit).all(1))
            if failed.any():
                down, _, _ = fly_to_table(hit[failed], velocity[failed], np.clip(
                    _topspin(velocity[failed], sign[failed, None] * np.stack([col["spin_x"], col["spin_y"]], -1)[
                        failed]), *TOPSPIN_LIMITS))
                landing[failed] = down
        states = stroke_states(strokes)
        columns = states.columns if state_columns is None else tuple(state_columns)
        values = states.values.reindex(columns=list(columns)).to_numpy(dtype=float)
        scale = StateScale.of(values if rows is None else values[rows], columns) if state_scale is None \
            else state_scale
        folds = rally_codes(strokes) % max(int(n_folds), 1)
        return cls(strokes, sign, hit, velocity, landing, box, outcome, scale.transform(values), columns, folds,
                   receiver_forehand(strokes), _player_codes(strokes, player_codes), has_launch, trusted_launch)

    @property
    def speed(self) -> np.ndarray:
        return np.linalg.norm(self.velocity, axis=1)

    @property
    def failed(self) -> np.ndarray:
        return np.isin(self.outcome, (OUTCOME_CODES["net"], OUTCOME_CODES["out"]))

    def spin_per_speed(self, rows: np.ndarray) -> np.ndarray:
        """Give each stroke's topspin [rad/s] per m/s of speed (0 where spin is not recorded)."""
        strokes = self.strokes.iloc[rows]
        spin = np.stack([strokes[c].to_numpy(dtype=float, na_value=np.nan) if c in strokes.columns
                         else np.zeros(len(rows)) for c in ("spin_x", "spin_y")], axis=-1)
        ratio = _topspin(self.velocity[rows], self.sign[rows, None] * spin) / np.where(
            self.speed[rows] > 0, self.speed[rows], 1.0)
        return np.where(np.isfinite(ratio), ratio, 0.0)

    def receiver_columns(self, rows: np.ndarray) -> dict[str, np.ndarray]:
        """Give the stroke columns the placement features need at ``rows``, shaped (n, 1), project frame."""
        return {c: self.strokes[c].to_numpy(dtype=float, na_value=np.nan)[rows][:, None]
                if c in self.strokes.columns else np.full((len(rows), 1), np.nan) for c in _RECEIVER_COLUMNS}

    def observed(self, rows: np.ndarray) -> AimedShots:
        """Give the recorded strokes on ``rows`` as one shot each (aim = where the ball came down)."""
        v = self.velocity[rows][:, None, :]
        valid = np.isfinite(self.landing[rows]).all(axis=1)[:, None]
        return AimedShots(self.landing[rows, :1], self.landing[rows, 1:], self.speed[rows][:, None], v, valid)


@dataclass
class ShotProposal:
    """Uniform over the aims on the receiver's half and the speeds a player can play from its state.

    The speed runs from the recorded 1st percentile up to the fastest shot played at similar
    states (:data:`TOP_SPEED_QUANTILE`, a quantile regression on the state), since a player
    who cannot hit hard from where it stands did not turn the hard shots down.
    """

    elevation: str
    speed_range: tuple[float, float] | None
    elevation_range: tuple[float, float] | None
    random_state: int = 0

    def fit(self, shots: StrokeShots, rows: np.ndarray, own_rows: np.ndarray | None = None) -> ShotProposal:
        """Learn the speed and elevation ranges from the strokes on ``rows``; give self.

        The fastest shot by state is learned from ``own_rows`` (the fitted players' own strokes) when given.
        """
        if self.elevation not in ("ballistic", "uniform"):
            raise FitError(f"elevation: expected 'ballistic' or 'uniform', got {self.elevation!r}.")
        self.has_launch_ = shots.has_launch
        self.top_speed_ = None
        if not shots.has_launch:
            return self
        speed = shots.speed[rows]
        v = shots.velocity[rows]
        elevation = np.arctan2(v[:, 2], np.hypot(v[:, 0], v[:, 1]))
        ok = np.isfinite(speed) & (speed > 0)
        low, high = (np.percentile(speed[ok], PROPOSAL_PERCENTILES) if self.speed_range is None
                     else self.speed_range)
        self.speed_range_ = (float(low), float(high))
        self.elevation_range_ = tuple(float(x) for x in (np.percentile(elevation[ok], PROPOSAL_PERCENTILES)
                                                          if self.elevation_range is None else self.elevation_range))
        top_rows = rows[ok] if own_rows is None else np.asarray(own_rows)[np.isfinite(shots.speed[own_rows])]
        if self.speed_range is None and len(top_rows) >= 50:
            with one_thread("openmp"):
                self.top_speed_ = HistGradientBoostingRegressor(
                    loss="quantile", quantile=TOP_SPEED_QUANTILE, **TOP_SPEED_TREES,
                    random_state=self.random_state).fit(shots.states[top_rows], shots.speed[top_rows])
        return self

    def top_speed(self, shots: StrokeShots, rows: np.ndarray) -> np.ndarray:
        """Give the fastest shot [m/s] the proposal draws at each stroke on ``rows``."""
        low, high = self.speed_range_
        if self.top_speed_ is None:
            return np.full(len(rows), high)
        with one_thread("openmp"):
            return np.clip(self.top_speed_.predict(shots.states[rows]), low + 1.0, high)

    def sample(self, shots: StrokeShots, rows: np.ndarray, k: int, rng: np.random.Generator,
               top: np.ndarray | None = None, elevation_range: np.ndarray | None = None) -> AimedShots:
        """Draw ``k`` alternative shots at each stroke on ``rows`` (speeds up to ``top``, default the proposal's)."""
        n = len(rows)
        aim_x, aim_y = rng.uniform(0.0, HALF_LENGTH, (n, k)), rng.uniform(-HALF_WIDTH, HALF_WIDTH, (n, k))
        if not self.has_launch_:
            return AimedShots(aim_x, aim_y, np.full((n, k), np.nan), np.full((n, k, 3), np.nan), np.ones((n, k), bool))
        low = self.speed_range_[0]
        top = self.top_speed(shots, rows) if top is None else top
        speed = low + rng.random((n, k)) * (top - low)[:, None]
        elevation = None
        if self.elevation == "uniform":
            bounds = (np.broadcast_to(np.asarray(self.elevation_range_), (n, 2)) if elevation_range is None
                      else elevation_range)
            elevation = bounds[:, :1] + rng.random((n, k)) * (bounds[:, 1:] - bounds[:, :1])
        return self.launch(shots, rows, aim_x, aim_y, speed, elevation)

    def launch(self, shots: StrokeShots, rows: np.ndarray, aim_x: np.ndarray, aim_y: np.ndarray,
               speed: np.ndarray, elevation: np.ndarray | None) -> AimedShots:
        """Give the shots to the aims at these speeds: ballistic launches, or toward the aim at ``elevation``."""
        hit = shots.hit[rows]
        if self.elevation == "uniform":
            run_x, run_y = aim_x - hit[:, :1], aim_y - hit[:, 1:2]
            norm = np.hypot(run_x, run_y)
            norm = np.where(norm > 0, norm, 1.0)
            flat = speed * np.cos(elevation)
            v = np.stack([flat * run_x / norm, flat * run_y / norm, speed * np.sin(elevation)], axis=-1)
            return AimedShots(aim_x, aim_y, speed, v, np.isfinite(v).all(axis=-1))
        from ..ballistics import launch_between

        topspin = np.clip(shots.spin_per_speed(rows)[:, None] * speed, *TOPSPIN_LIMITS)
        flight = launch_between(hit[:, :1], hit[:, 1:2], hit[:, 2:3], aim_x, aim_y, speed, topspin)
        valid = flight.feasible & np.isfinite(flight.velocity).all(axis=-1)
        return AimedShots(aim_x, aim_y, speed, np.where(valid[..., None], flight.velocity, 0.0), valid,
                     np.where(valid, flight.net_clearance, -np.inf))

    def describe(self) -> dict:
        """Give the proposal as plain data."""
        out = {"aim_x_range": [0.0, HALF_LENGTH], "aim_y_range": [-HALF_WIDTH, HALF_WIDTH],
               "elevation": self.elevation if self.has_launch_ else "none (no launches recorded)"}
        if self.has_launch_:
            out.update(speed_range=list(self.speed_range_),
                       top_speed=(f"quantile {TOP_SPEED_QUANTILE} of the recorded speeds at similar states"
                                  if self.top_speed_ is not None else "the upper end of the speed range"))
            if self.elevation == "uniform":
                out["elevation_range"] = list(self.elevation_range_)
        return out


def _cell_boxes(strokes: pd.DataFrame, forehand: np.ndarray) -> np.ndarray:
    """Give (n, 4) bounds of each stroke's recorded placement cell in the hitter's frame (NaN without a cell).

    Cells are thirds of the receiver's half along x (short = nearest the net) and across y,
    side 0 the receiver's forehand (:func:`pingpong_irl.table.cell_indices`).
    """
    box = np.full((len(strokes), 4), np.nan)
    if "bounce_cell" not in strokes.columns:
        return box
    code = strokes["bounce_cell"].cat.codes.to_numpy()
    known = code >= 0
    depth, side = code // 3, code % 3
    third_x, third_y = HALF_LENGTH / 3.0, 2.0 * HALF_WIDTH / 3.0
    # fh·y lies in [W − (side + 1)·third, W − side·third]: y = fh·(that) (fh = −1 turns the interval round).
    upper, lower = HALF_WIDTH - side * third_y, HALF_WIDTH - (side + 1) * third_y
    y_low = np.where(forehand > 0, lower, -upper)
    y_high = np.where(forehand > 0, upper, -lower)
    box[known] = np.column_stack([depth * third_x, (depth + 1) * third_x, y_low, y_high])[known]
    return box


def player_codes(strokes: pd.DataFrame) -> dict[str, int]:
    """Give a code per player who hits or receives in ``strokes`` (sorted ids, so a table's order does not matter)."""
    ids = sorted(set(strokes["hitter"].astype(str)) | set(strokes["receiver"].astype(str)))
    return {player: code for code, player in enumerate(ids)}


def _player_codes(strokes: pd.DataFrame, codes: dict[str, int] | None) -> np.ndarray:
    codes = player_codes(strokes) if codes is None else codes
    return np.column_stack([strokes[c].astype(str).map(codes).to_numpy(dtype=float, na_value=np.nan)
                            for c in ("hitter", "receiver")])


def serves(strokes: pd.DataFrame) -> np.ndarray:
    """Give which strokes are serves (``stroke_index`` 0, the stroke table's convention)."""
    return strokes["stroke_index"].to_numpy() == 0


def _topspin(velocity: np.ndarray, spin_xy: np.ndarray) -> np.ndarray:
    """Give the topspin [rad/s] about the horizontal axis across the flight, from spin (x, y), hitter's frame."""
    vx, vy = velocity[..., 0], velocity[..., 1]
    flat = np.hypot(vx, vy)
    topspin = (-vy * spin_xy[..., 0] + vx * spin_xy[..., 1]) / np.where(flat > 0, flat, 1.0)
    return np.where(np.isfinite(topspin), topspin, 0.0)

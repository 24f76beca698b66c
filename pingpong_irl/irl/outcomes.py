"""What a shot leads to: the chance that the receiver fails to return it, and the chance that it fails itself.

A shot that was never played has no outcome, so its ``won`` and ``lost`` are estimated from
the recorded strokes, cross-fitted by rally folds (a stroke's own outcome never informs the
estimates at its own state). Two questions are answered apart, since they are learned from
different evidence:

* **won**: the receiver fails to return a ball that landed at a given place, at that speed,
  from this state — a classifier (gradient-boosted trees) of the recorded landed balls,
  on the shot's placement and launch features, the state and who hits and who receives
  (players differ: pooled, a player who errs more than the others looked as if it chose to);
* **lost**: the shot fails. A player aims and misses by an execution error, so an aim near
  a line or a low net crossing fails more often. The error is Gaussian with a spread σ
  that depends on the state and the speed; σ is calibrated so that the recorded landings,
  as aims, go out as often as a classifier of the recorded out rate at that state and speed
  implies (no shape of σ is assumed; a failed ball's own aim, near where it failed, counts
  as failing half the time). Balls into the net: when launches are trusted, a shot
  crossing the net with clearance c fails with 1 − Φ(c / σ_net), σ_net calibrated the same
  way on the recorded shots' clearances and net rate; otherwise the recorded net rate at
  that state and speed.

Why not regress outcomes on the launch directly: a failed ball's launch determines its
failure, so a flexible learner reads the risk of the *realised* shot, not of the aimed
one, and the fit then takes failures for choices (``docs/rewards.md``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.special import ndtr
from sklearn.ensemble import HistGradientBoostingClassifier

from ..features import OUTCOME_CODES, shot_features
from ..parallel import one_thread
from ..table import HALF_LENGTH, HALF_WIDTH
from .shots import AimedShots, StrokeShots

PLACEMENT_INPUTS = ("edge_side", "edge_end", "opp_distance", "opp_motion", "elbow_distance")
LAUNCH_INPUTS = ("ball_speed", "angle_lateral", "angle_elevation")
"""Shot features the chance of a winner is learned on, besides the state: where the ball lands and how it was
hit. (Left out when launches are untrusted, the winners' placement alone, the fit read the players' care near
the lines as a dislike of winning: Sony Ace players fitted alone had won < 0 for six of eight.)"""
UNTRUSTED_LAUNCH_INPUTS = ("ball_speed", "angle_lateral")
"""The launch inputs when the flight model does not explain the recorded launches: the alternatives' elevations
are then drawn apart from their aim and speed, so trees that learned the elevation on real flights extrapolate
on them (with it, the Sony Ace robot fitted alone had won < lost by MMG and won < 0 by every method)."""
MIN_CLASSIFIER_STROKES = 60
"""Fewest strokes (and 5 of each class) a classifier is trained on; fewer: a smoothed constant rate."""
TREE_SETTINGS = {"learning_rate": 0.1, "max_iter": 200, "max_leaf_nodes": 15, "min_samples_leaf": 20,
                 "early_stopping": True, "validation_fraction": 0.15, "n_iter_no_change": 10}
"""Gradient-boosted trees of the outcome classifiers, stopped early on a held-out share of their strokes. (8-leaf
trees at rate 0.2 cost half as much but lost the DPM-IRL styles of ``tests/test_cluster_scenarios.py``.)"""
_SIGMA_GRID = np.geomspace(0.003, 3.0, 240)


@dataclass
class OutcomeModel:
    """P(winner) and P(own failure) of shots at recorded strokes' states (see the module docstring)."""

    n_folds: int = 3
    random_state: int = 0

    def fit(self, shots: StrokeShots, rows: np.ndarray, clearance: np.ndarray | None = None) -> OutcomeModel:
        """Learn from the strokes on ``rows``; give self.

        ``clearance`` (trusted launches only) holds the net clearance [m] of the recorded landed shots on
        ``rows`` (NaN elsewhere), the evidence the net-failure model is calibrated on.
        """
        rows = np.asarray(rows)
        outcome = shots.outcome[rows]
        landed = rows[(outcome < OUTCOME_CODES["net"]) & np.isfinite(shots.landing[rows]).all(axis=1)]
        observed = shots.observed(landed)
        self.won_features_ = PLACEMENT_INPUTS + (LAUNCH_INPUTS if shots.trusted_launch else UNTRUSTED_LAUNCH_INPUTS)
        won_inputs = self._won_inputs(shots, landed, observed)
        won = shots.outcome[landed] == OUTCOME_CODES["winner"]
        rate_inputs = self._rate_inputs(shots, rows, shots.speed[rows][:, None])
        out = shots.outcome[rows] == OUTCOME_CODES["out"]
        net = shots.outcome[rows] == OUTCOME_CODES["net"]
        self.folds_ = max(int(self.n_folds), 1)
        self.won_, self.out_, self.net_ = [], [], []
        for fold in range(self.folds_):
            keep_landed = shots.folds[landed] != fold if self.folds_ > 1 else slice(None)
            keep = shots.folds[rows] != fold if self.folds_ > 1 else slice(None)
            self.won_.append(_classifier(won_inputs[keep_landed], won[keep_landed], self.random_state))
            self.out_.append(_classifier(rate_inputs[keep], out[keep], self.random_state))
            self.net_.append(_classifier(rate_inputs[keep], net[keep], self.random_state))
        # m(σ): how often the recorded landings would fail as aims with error σ (monotone in σ)
        aims = np.clip(shots.landing[landed], [0.0, -HALF_WIDTH], [HALF_LENGTH, HALF_WIDTH])
        self.failure_by_sigma_ = np.array([1.0 - _inside(aims[:, 0], aims[:, 1], s).mean() for s in _SIGMA_GRID])
        self.trusted_launch_ = shots.trusted_launch
        if clearance is not None:  # n(σ_net): how often the recorded clearances would fail with height error σ_net
            c = clearance[np.isfinite(clearance)]
            self.net_by_sigma_ = np.array([1.0 - ndtr(c / s).mean() if len(c) else 0.0 for s in _SIGMA_GRID])
        else:
            self.net_by_sigma_ = None
        self.counts_ = {"landed": int(len(landed)), "winners": int(won.sum()), "out": int(out.sum()),
                        "net": int(net.sum()), "strokes": int(len(rows))}
        return self

    @property
    def won_is_constant(self) -> bool:
        """Whether a fold's winner model is a constant rate (too few strokes): won is then a share of 1 − lost."""
        return any(isinstance(model, _Rate) for model in self.won_)

    def sigma(self, shots: StrokeShots, rows: np.ndarray, speed: np.ndarray) -> np.ndarray:
        """Give the execution error σ [m] of shots at ``speed`` (n, k) at the strokes on ``rows``."""
        p_out = self._by_fold(self.out_, shots, rows, self._rate_inputs(shots, rows, speed), speed.shape)
        return np.interp(_landed_share(p_out), self.failure_by_sigma_, _SIGMA_GRID)

    def predict(self, shots: StrokeShots, rows: np.ndarray, candidates: AimedShots) -> tuple[np.ndarray, np.ndarray]:
        """Give (won, lost), each (n, k), of the candidate shots at the strokes on ``rows``."""
        shape = candidates.aim_x.shape
        speed = np.broadcast_to(candidates.speed, shape)
        sigma = self.sigma(shots, rows, speed)
        inside = _inside(candidates.aim_x, candidates.aim_y, sigma)
        p_net = self._by_fold(self.net_, shots, rows, self._rate_inputs(shots, rows, speed), shape)
        if candidates.net_clearance is not None and self.net_by_sigma_ is not None:
            sigma_net = np.interp(_landed_share(p_net), self.net_by_sigma_, _SIGMA_GRID)
            over_net = ndtr(candidates.net_clearance / np.maximum(sigma_net, 1e-6))
        else:
            over_net = 1.0 - p_net
        p_in = inside * over_net
        p_winner = self._by_fold(self.won_, shots, rows, self._won_inputs(shots, rows, candidates), shape)
        return p_in * p_winner, 1.0 - p_in

    def describe(self) -> dict:
        """Give the model's settings and the strokes it learned from, as plain data."""
        return {"won": "gradient-boosted trees of landed balls (" + ", ".join(self.won_features_) + ", the state, "
                       "hitter and receiver)",
                "lost": "Gaussian execution error at the aim, σ calibrated to the recorded out rate by state and "
                        "speed; net " + ("from the flight model's clearance, its error calibrated the same way"
                                         if self.net_by_sigma_ is not None else
                                         "from the recorded net rate by state and speed"),
                "cross_fitting_folds": self.folds_, **self.counts_}

    # --- inputs --------------------------------------------------------------------------

    def _won_inputs(self, shots: StrokeShots, rows: np.ndarray, candidates: AimedShots) -> np.ndarray:
        """Give (n·k, ·) inputs of the winner classifier: the shots' placement and launch features and the state."""
        n, k = candidates.aim_x.shape
        sign = shots.sign[rows][:, None]
        v = np.broadcast_to(candidates.velocity, (n, k, 3))
        columns = {**shots.receiver_columns(rows), "vx": sign * v[..., 0], "vy": sign * v[..., 1],
                   "vz": v[..., 2], "bounce_x": sign * candidates.aim_x, "bounce_y": sign * candidates.aim_y}
        values = shot_features(columns, np.zeros((n, k), dtype=np.int64), shots.forehand[rows][:, None],
                               only=self.won_features_)
        placed = np.stack([np.broadcast_to(values[name], (n, k)) for name in self.won_features_], axis=-1)
        state = np.broadcast_to(shots.states[rows][:, None, :], (n, k, shots.states.shape[1]))
        who = np.broadcast_to(shots.players[rows][:, None, :], (n, k, 2))
        return np.concatenate([placed, state, who], axis=-1).reshape(n * k, -1)

    @staticmethod
    def _rate_inputs(shots: StrokeShots, rows: np.ndarray, speed: np.ndarray) -> np.ndarray:
        """Give (n·k, ·) inputs of the failure-rate classifiers: the state and the shot's speed."""
        n, k = speed.shape
        state = np.broadcast_to(shots.states[rows][:, None, :], (n, k, shots.states.shape[1]))
        who = np.broadcast_to(shots.players[rows][:, None, :], (n, k, 2))
        return np.concatenate([state, speed[..., None], who], axis=-1).reshape(n * k, -1)

    def _by_fold(self, models: list, shots: StrokeShots, rows: np.ndarray, inputs: np.ndarray,
                 shape: tuple[int, int]) -> np.ndarray:
        """Give each stroke's predictions from the model that did not learn from the stroke's fold."""
        out = np.empty(shape[0] * shape[1])
        fold = np.repeat(shots.folds[rows] % self.folds_, shape[1])
        for f, model in enumerate(models):
            picked = fold == f
            if picked.any():
                out[picked] = model.probability(inputs[picked])
        return out.reshape(shape)


@dataclass(frozen=True)
class _Rate:
    """A smoothed constant rate: the classifier of too few strokes."""

    rate: float

    def probability(self, inputs: np.ndarray) -> np.ndarray:
        return np.full(len(inputs), self.rate)


@dataclass(frozen=True)
class _Trees:
    model: HistGradientBoostingClassifier
    columns: np.ndarray
    """The input columns the trees use (those that vary in the training strokes)."""

    def probability(self, inputs: np.ndarray) -> np.ndarray:
        with one_thread("openmp"):
            return self.model.predict_proba(inputs[:, self.columns])[:, 1]


def _classifier(inputs: np.ndarray, labels: np.ndarray, random_state: int):
    """Give a fitted classifier of ``labels`` (trees, or a constant rate for too few strokes of either class)."""
    labels = np.asarray(labels, dtype=bool)
    positives = int(labels.sum())
    if len(labels) < MIN_CLASSIFIER_STROKES or positives < 5 or len(labels) - positives < 5:
        return _Rate((positives + 0.5) / (len(labels) + 1.0))
    columns = np.flatnonzero(_varies(inputs))
    if len(columns) == 0:
        return _Rate((positives + 0.5) / (len(labels) + 1.0))
    # The last two inputs are the hitter's and the receiver's codes: players differ in accuracy and footwork.
    categorical = columns >= inputs.shape[1] - 2
    trees = HistGradientBoostingClassifier(**TREE_SETTINGS, categorical_features=categorical,
                                           random_state=random_state)
    # One thread: on a few thousand strokes the trees' threads cost more than they save (more so on a busy machine).
    with one_thread("openmp"):
        return _Trees(trees.fit(inputs[:, columns], labels.astype(int)), columns)


def _varies(inputs: np.ndarray) -> np.ndarray:
    """Give which columns hold at least two distinct finite values (the others carry nothing for the trees)."""
    finite = np.isfinite(inputs)
    high = np.where(finite, inputs, -np.inf).max(axis=0)
    low = np.where(finite, inputs, np.inf).min(axis=0)
    return finite.any(axis=0) & (high > low)


def _landed_share(rate: np.ndarray) -> np.ndarray:
    """Give how often landed balls, as aims, must fail for a failure rate ``rate`` among all balls.

    The calibration knows the aims of the landed balls (where they came down) but not of the failed ones; a
    failed ball was aimed near where it failed, where an aim fails about half the time. So a rate p is
    p = p·½ + (1 − p)·m(σ): the landed aims fail at m(σ) = ½p / (1 − p).
    """
    rate = np.clip(rate, 0.0, 0.999)
    return 0.5 * rate / (1.0 - rate)


def _inside(x: np.ndarray, y: np.ndarray, sigma: np.ndarray) -> np.ndarray:
    """Give the chance that a ball aimed at (x, y) with Gaussian error σ bounces on the receiver's half."""
    sigma = np.maximum(sigma, 1e-6)
    return ((ndtr((HALF_LENGTH - x) / sigma) - ndtr(-x / sigma))
            * (ndtr((HALF_WIDTH - y) / sigma) - ndtr((-HALF_WIDTH - y) / sigma)))

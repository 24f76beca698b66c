"""Sampled alternatives for relative-entropy IRL: the action proposal and what follows a shot.

At every expert stroke but a serve, K alternative shots are drawn from a stated proposal
over the action space, in the hitter's frame (DESIGN §5):

* bounce point uniform on the receiver's half, [0, L] × [−W, W];
* speed uniform over ``speed_range`` [m/s];
* ``elevation="uniform"``: elevation uniform over ``elevation_range`` [rad], the lateral
  direction pointing from the hit position to the bounce point (the velocity need not
  reach that bounce: the features are computed from the drawn numbers);
* ``elevation="ballistic"``: the elevation (and exact direction) that lands the ball at
  the bounce point at that speed and topspin through the flight model with drag and
  Magnus lift (:func:`pingpong_irl.ballistics.launch`); draws that cannot reach the
  target or would hit the net are drawn again, so the proposal is uniform over the
  (bounce, speed) pairs of flat shots that clear the net.

Which proposal describes the player's options better depends on the data. The ballistic
one draws only shots that could be played, but an alternative's outcome is then
regressed at launches the recorded players may never have tried; the uniform one keeps
the launches within the recorded ranges. Measured (cosine to the true reward, serves
left out): a simulated greedy attacker against a random feeder, whose random shots
cover the action space, uniform 0.84–0.87, ballistic 0.93–0.98 (seeds 22–25); the
far-sighted experts of ``simulator/paper.toml`` against a skilled opponent, uniform
0.21–0.43, ballistic −0.13–0.16 at H = 1; the nine players of ``simulator/styles.toml``
(130–270 strokes each) uniform better for seven of nine. So "uniform" is the default.
:func:`landing_error` (in the fit's diagnostics) says whether the flight model explains
the recorded bounces at all (4 mm on the simulator, 1.6 m on a toy whose candidates draw
speed, elevation and bounce independently): where it does not, "ballistic" misdescribes
the options (cosine 0.48 against 0.94 on that toy).

Serves are left out of the candidate sets and of the regressions (``include_serves`` of
the estimator): a serve bounces on the server's own half first, so it is none of the
proposal's direct shots, and competing with them it looked to the fit like a preference
for low balls. On the simulated attacker, a quarter of whose strokes are serves, leaving
them out raised the ballistic proposal's cosine from 0.65–0.74 to 0.93–0.98 (the
uniform proposal's stayed within 0.85–0.90 either way).

Ranges default to the 1st–99th percentiles of the fitted strokes' speeds and
elevations (:data:`PROPOSAL_PERCENTILES`). The alternatives keep the observed stroke's
hit position and receiver, and their features come from
:func:`pingpong_irl.features.shot_features` as balls that land (outcome ``in``).

What an alternative leads to is not observed: whether it fails or wins and, for H > 1,
the later strokes of its window are estimated from the observed strokes' own outcomes
and continuations on standardised (state, action) over the recorded strokes of the fit.
The action is the launch (speed, lateral angle, elevation) in the hitter's frame: the
bounce is an outcome of the launch, and a shot that failed has none. The later strokes
are a k-NN regression (:class:`~sklearn.neighbors.KNeighborsRegressor`, k = √m within
[10, 100] over m strokes). Whether it fails or wins is by default a k-NN regression too,
or (``outcome_model="boosting"``) a classifier of gradient-boosted trees: see
:mod:`pingpong_irl.irl.outcomes` for what each recovers and why the default is k-NN. An
alternative's ``won`` and ``lost`` are the estimated probabilities, its placement
features (cells, edges, opponent, elbow) those of a ball landing at the drawn bounce
weighted by the estimated probability that it does not fail (a failed ball has no
placement), so that the nine cells and ``lost`` still sum to 1 on every candidate. Its
window value is then (f + Σ̂ later) / (1 + n̂ later), the window average of DESIGN §4.

Outcomes and continuations are regressed over different strokes. Whether a shot fails
or wins is regressed over every stroke of the fit, baseline players' included: the
fitted players' own shots cover too little of the action space to say what an
unusual shot leads to (regressed on a simulated attacker's own strokes alone, the
recovered reward's cosine fell from 0.85 to 0.17). The later strokes of a window are
the player's own choices, so they are regressed over the fitted players' own strokes
(``continuation_rows``): regressed over every player, an alternative's continuation
averaged in the baseline players' weaker later shots while the observed window kept
the expert's own, and the held-out likelihood rose with H for every simulated player,
horizon 1 or 3 (by 0.2–0.8 nats per shot for naive players who plan one shot ahead).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
import pandas as pd
from sklearn.neighbors import KNeighborsRegressor

from ..errors import FitError
from ..features import FEATURES, OUTCOME_CODES, receiver_forehand, shot_features
from ..table import HALF_LENGTH, HALF_WIDTH, hitter_side_sign
from .outcomes import check_outcome_model, fit_outcomes
from .states import StateScale, stroke_states

PROPOSAL_PERCENTILES = (1.0, 99.0)
"""Percentiles of the fitted strokes' speeds and elevations that bound the default proposal."""
BALLISTIC_REDRAWS = 30
"""Rounds of redrawing infeasible ballistic shots before the rest are left out of their candidate set."""
ACTION_COLUMNS = ("speed", "angle_lateral", "angle_elevation")
"""The action a shot's outcome and continuation are regressed on: its launch, in the hitter's frame."""
_TOPSPIN_LIMITS = (-200.0, 300.0)  # the launch table's range [rad/s]


def serves(strokes: pd.DataFrame) -> np.ndarray:
    """Give which strokes are serves (``stroke_index`` 0, the stroke table's convention)."""
    return strokes["stroke_index"].to_numpy() == 0


def landing_error(strokes: pd.DataFrame, rows: np.ndarray) -> tuple[float, int]:
    """Give the median distance [m] from recorded bounces to the flight model's landings, and how many were compared.

    Over the landed non-serve strokes on ``rows`` with a launch velocity and a bounce:
    each recorded launch (velocity, hit height, topspin from the recorded spin, 0 where
    none is recorded) is flown by :func:`pingpong_irl.ballistics.landing`. A stroke whose
    flight the model cannot land counts as infinitely far; NaN when nothing is comparable.
    """
    from ..ballistics import landing

    table = strokes.iloc[np.asarray(rows)]

    def column(name: str) -> np.ndarray:
        return (table[name].to_numpy(dtype=float, na_value=np.nan) if name in table.columns
                else np.zeros(len(table)))

    velocity = np.stack([column("vx"), column("vy"), column("vz")], axis=-1)
    hit = np.stack([column("hit_x"), column("hit_y"), column("hit_z")], axis=-1)
    bounce = np.stack([column("bounce_x"), column("bounce_y")], axis=-1)
    codes = table["outcome"].cat.codes.to_numpy()
    usable = ((codes < OUTCOME_CODES["net"]) & (table["stroke_index"].to_numpy() > 0)
              & np.isfinite(velocity).all(axis=1) & np.isfinite(hit).all(axis=1) & np.isfinite(bounce).all(axis=1))
    if not usable.any():
        return float("nan"), 0
    v, flat = velocity[usable], np.hypot(velocity[usable, 0], velocity[usable, 1])
    spin_x, spin_y = np.nan_to_num(column("spin_x")[usable]), np.nan_to_num(column("spin_y")[usable])
    topspin = np.divide(-v[:, 1] * spin_x + v[:, 0] * spin_y, flat, out=np.zeros_like(flat), where=flat > 0)
    landed, _, _ = landing(hit[usable], v, np.clip(topspin, *_TOPSPIN_LIMITS))
    distance = np.hypot(*(landed - bounce[usable]).T)
    return float(np.median(np.where(np.isfinite(distance), distance, np.inf))), int(usable.sum())


@dataclass(frozen=True)
class ActionProposal:
    """The stated distribution the alternative shots are drawn from (see the module docstring)."""

    speed_range: tuple[float, float]
    elevation_range: tuple[float, float]
    elevation: str = "uniform"
    topspin: float | None = None
    """Ballistic topspin [rad/s] of every shot; None: the observed stroke's topspin per unit of speed times
    the shot's speed (players hit harder balls with more spin; 0 where spin is not recorded)."""

    def __post_init__(self):
        if self.elevation not in ("uniform", "ballistic"):
            raise FitError(f"elevation: expected 'uniform' or 'ballistic', got {self.elevation!r}.")
        low, high = self.speed_range
        if not (np.isfinite(low) and np.isfinite(high) and 0 < low <= high):
            raise FitError(f"speed_range: expected 0 < low ≤ high in m/s, got {self.speed_range!r}.")
        low, high = self.elevation_range
        if not (np.isfinite(low) and np.isfinite(high) and -np.pi / 2 < low <= high < np.pi / 2):
            raise FitError(f"elevation_range: expected −π/2 < low ≤ high < π/2 in rad, got {self.elevation_range!r}.")

    def to_dict(self) -> dict:
        """Give the proposal as plain data, with the bounce region stated."""
        return {**asdict(self), "bounce_x_range": [0.0, HALF_LENGTH], "bounce_y_range": [-HALF_WIDTH, HALF_WIDTH]}

    def sample(self, hit: np.ndarray, spin_per_speed: np.ndarray, k: int, rng: np.random.Generator) -> Shots:
        """Draw ``k`` shots at each of n hits ((n, 3), hitter's frame); give them in the hitter's frame.

        ``spin_per_speed`` (n,) [rad/s per m/s] sets the ballistic shots' topspin unless
        the proposal fixes ``topspin``.
        """
        n = len(hit)
        bx, by = rng.uniform(0.0, HALF_LENGTH, (n, k)), rng.uniform(-HALF_WIDTH, HALF_WIDTH, (n, k))
        speed = rng.uniform(*self.speed_range, (n, k))
        if self.elevation == "uniform":
            elevation = rng.uniform(*self.elevation_range, (n, k))
            run_x, run_y = bx - hit[:, :1], by - hit[:, 1:2]
            norm = np.hypot(run_x, run_y)
            norm = np.where(norm > 0, norm, 1.0)
            flat = speed * np.cos(elevation)
            v = np.stack([flat * run_x / norm, flat * run_y / norm, speed * np.sin(elevation)], axis=-1)
            return Shots(np.maximum(bx, 1e-9), by, v, np.ones((n, k), dtype=bool))
        ratio = np.broadcast_to(np.asarray(spin_per_speed, dtype=float)[:, None], (n, k))
        hits = np.broadcast_to(hit[:, None, :], (n, k, 3))
        v = np.full((n, k, 3), np.nan)
        todo = np.ones((n, k), dtype=bool)
        for _ in range(BALLISTIC_REDRAWS):  # rounds of redrawing, each vectorised over the shots left
            rows = np.nonzero(todo)
            spin = (np.full(len(rows[0]), self.topspin) if self.topspin is not None
                    else ratio[rows] * speed[rows])
            shot = _ballistic(hits[rows], np.stack([bx[rows], by[rows]], -1), speed[rows],
                              np.clip(spin, *_TOPSPIN_LIMITS))
            done = np.isfinite(shot).all(axis=-1)
            v[rows[0][done], rows[1][done]] = shot[done]
            todo[rows[0][done], rows[1][done]] = False
            if not todo.any():
                break
            m = int(todo.sum())
            bx[todo], by[todo] = rng.uniform(0.0, HALF_LENGTH, m), rng.uniform(-HALF_WIDTH, HALF_WIDTH, m)
            speed[todo] = rng.uniform(*self.speed_range, m)
        return Shots(np.maximum(bx, 1e-9), by, np.nan_to_num(v), ~todo)


@dataclass(frozen=True)
class Shots:
    """Drawn shots in the hitter's frame: bounce (n, k), launch velocity (n, k, 3), which are usable."""

    bounce_x: np.ndarray
    bounce_y: np.ndarray
    velocity: np.ndarray
    valid: np.ndarray

    def actions(self) -> np.ndarray:
        """Give the (n, k, 3) actions (speed, lateral angle, elevation) of the shots."""
        return launch_actions(self.velocity)


def proposal_for(strokes: pd.DataFrame, rows: np.ndarray, elevation: str = "uniform", speed_range=None,
                 elevation_range=None, topspin=None) -> ActionProposal:
    """Give the proposal with the ranges not given taken from the strokes on ``rows`` (1st–99th percentiles)."""
    v = strokes[["vx", "vy", "vz"]].to_numpy(dtype=float)[rows]
    speed = np.linalg.norm(v, axis=1)
    angle = np.arctan2(v[:, 2], np.hypot(v[:, 0], v[:, 1]))
    ok = np.isfinite(speed) & (speed > 0)
    if not ok.any():
        raise FitError("strokes: no stroke with a launch velocity; expected vx, vy, vz to set the proposal "
                       "(alternatives='players' needs no launches).")
    if speed_range is None:
        speed_range = tuple(float(x) for x in np.percentile(speed[ok], PROPOSAL_PERCENTILES))
    if elevation_range is None:
        elevation_range = tuple(float(x) for x in np.percentile(angle[ok], PROPOSAL_PERCENTILES))
    return ActionProposal(tuple(map(float, speed_range)), tuple(map(float, elevation_range)), elevation,
                          None if topspin is None else float(topspin))


class AlternativeSampler:
    """Draws alternative shots at strokes' states and estimates their window features (raw units).

    ``fit`` trains the k-NN regression of outcomes and continuations on the recorded
    strokes; ``windows`` gives the (n, K, d) window features of K alternatives at each
    requested stroke and which of them are usable.
    """

    def __init__(self, proposal: ActionProposal, names, horizon: int, n_alternatives: int,
                 k_neighbors: int | None = None, outcome_model: str = "knn"):
        check_outcome_model(outcome_model)
        self.proposal = proposal
        self.names = tuple(names)
        self.horizon = int(horizon)
        self.n_alternatives = int(n_alternatives)
        self.k_neighbors = k_neighbors
        self.outcome_model = outcome_model

    def fit(self, strokes: pd.DataFrame, values: np.ndarray, members: np.ndarray, rows: np.ndarray,
            continuation_rows: np.ndarray | None = None):
        """Train on the strokes on ``rows`` (their features ``values`` and windows ``members``); give self.

        Outcomes are regressed over ``rows``; the later window strokes (H > 1) over
        ``continuation_rows`` (default ``rows``), the fitted players' own strokes, since the
        later strokes of a window are the player's own choices.
        """
        self._later = self.horizon > 1
        states = stroke_states(strokes)
        self.state_columns = states.columns
        self.state_scale = states.scale(rows)
        state_values, actions = states.values.to_numpy(dtype=float), observed_actions(strokes)
        self.action_scale = StateScale.of(actions[rows], ACTION_COLUMNS)

        def inputs_of(picked: np.ndarray) -> np.ndarray:
            return np.hstack([self.state_scale.transform(state_values[picked]),
                              self.action_scale.transform(actions[picked])])

        inputs = inputs_of(rows)
        outcomes = strokes["outcome"].cat.codes.to_numpy()[rows]
        targets = np.column_stack([outcomes == OUTCOME_CODES["winner"], outcomes >= OUTCOME_CODES["net"]])
        k = default_neighbours(len(rows)) if self.k_neighbors is None else int(self.k_neighbors)
        self.k_used = min(k, len(rows))
        self._outcomes, self.outcome_model_used = fit_outcomes(inputs, targets[:, 0], targets[:, 1],
                                                               self.outcome_model, self.k_used)
        if self._later:
            own = rows if continuation_rows is None else np.asarray(continuation_rows)
            k = default_neighbours(len(own)) if self.k_neighbors is None else int(self.k_neighbors)
            self.k_continuation = min(k, len(own))
            self._continuation = KNeighborsRegressor(n_neighbors=self.k_continuation, algorithm="brute").fit(
                inputs_of(own), _later_sums(values, members, own))
        return self

    def _inputs(self, strokes: pd.DataFrame, rows: np.ndarray, actions: np.ndarray) -> np.ndarray:
        """Give the regressions' standardised (state, action) inputs (n, k, ·) for actions (n, k, 3) at ``rows``."""
        states = stroke_states(strokes).values.reindex(columns=list(self.state_columns)).to_numpy(dtype=float)
        z_state = self.state_scale.transform(states[rows])
        n, k, a = actions.shape
        z_action = self.action_scale.transform(np.nan_to_num(actions).reshape(n * k, a)).reshape(n, k, a)
        return np.concatenate([np.broadcast_to(z_state[:, None, :], (n, k, z_state.shape[1])), z_action], -1)

    def windows(self, strokes: pd.DataFrame, rows: np.ndarray, rng: np.random.Generator
                ) -> tuple[np.ndarray, np.ndarray]:
        """Give (n, K, d) alternative window features at the strokes on ``rows`` and the (n, K) usable mask."""
        columns = {c: strokes[c].to_numpy(dtype=float, na_value=np.nan)[rows] if c in strokes.columns
                   else np.full(len(rows), np.nan) for c in _STROKE_COLUMNS}
        sign = hitter_side_sign(columns["hit_x"], columns["vx"])
        hit = np.stack([sign * columns["hit_x"], sign * columns["hit_y"], columns["hit_z"]], axis=-1)
        shots = self.proposal.sample(hit, self._spin_per_speed(columns), self.n_alternatives, rng)
        s = sign[:, None]
        alt = {**{c: columns[c][:, None] for c in _STROKE_COLUMNS}, "vx": s * shots.velocity[..., 0],
               "vy": s * shots.velocity[..., 1], "vz": shots.velocity[..., 2], "bounce_x": s * shots.bounce_x,
               "bounce_y": s * shots.bounce_y}
        forehand = receiver_forehand(strokes)[rows][:, None]
        features = shot_features(alt, np.zeros(shots.bounce_x.shape, dtype=np.int64), forehand)
        n, k = shots.valid.shape
        inputs = self._inputs(strokes, rows, shots.actions()).reshape(n * k, -1)
        won, lost = self._outcomes.predict(inputs).reshape(n, k, 2).transpose(2, 0, 1)
        landed = 1.0 - lost
        own = np.stack([features[name] * landed if FEATURES[name].needs_landing else
                        won if name == "won" else lost if name == "lost" else features[name]
                        for name in self.names], axis=-1)
        if not self._later:
            return own, shots.valid
        later = self._continuation.predict(inputs).reshape(n, k, -1)
        return (own + later[..., :-1]) / (1.0 + later[..., -1:]), shots.valid

    def describe(self) -> dict:
        """Give the proposal and the regression's settings as plain data."""
        outcome = ({"outcome_model": "boosting", "outcome_rounds": self._outcomes.rounds}
                   if self.outcome_model_used == "boosting" else
                   {"outcome_model": "knn" + ("" if self.outcome_model == "knn" else
                                              " (too few strokes or outcomes for the trees)")})
        return {"proposal": self.proposal.to_dict(), "n_alternatives": self.n_alternatives, **outcome,
                "k_neighbors": self.k_used, "action_columns": list(ACTION_COLUMNS),
                "regressed": ["won", "lost"] + (["later window strokes"] if self._later else []),
                "outcomes_over": "experts' and baseline players' strokes",
                **({"continuation_over": "the fitted experts' own strokes",
                    "continuation_k_neighbors": self.k_continuation} if self._later else {}),
                "state_columns": list(self.state_columns)}

    def _spin_per_speed(self, columns: dict) -> np.ndarray:
        """Give each observed stroke's topspin [rad/s] per m/s of speed (0 where spin is not recorded)."""
        vx, vy, vz = columns["vx"], columns["vy"], columns["vz"]
        flat = np.hypot(vx, vy)
        norm = np.where(flat > 0, flat, 1.0)
        topspin = -vy / norm * columns["spin_x"] + vx / norm * columns["spin_y"]
        speed = np.sqrt(flat * flat + vz * vz)
        ratio = np.divide(topspin, speed, out=np.zeros_like(speed), where=speed > 0)
        return np.where(np.isfinite(ratio), ratio, 0.0)


def default_neighbours(m: int) -> int:
    """Give the default k of the k-NN regression over m recorded strokes: √m, within [10, 100].

    Outcomes are rare and binary: on a simulated expert (about 4,000 strokes) the
    recovered reward's cosine rose from 0.64 (k = 3) and 0.82 (k = 10) to 0.87 (k = 30)
    and 0.88 (k = 50 to 200); on a simulated attacker (about 5,000 strokes) k = 70 gave
    0.90 where k = 30 gave 0.87. The regression's time roughly doubles from k = 10 to 30
    and again to 90, hence the cap.
    """
    return int(np.clip(round(np.sqrt(m)), 10, 100))


def observed_actions(strokes: pd.DataFrame) -> np.ndarray:
    """Give the (n, 3) actions (speed, lateral angle, elevation) of recorded strokes, hitter's frame."""
    v = strokes[["vx", "vy", "vz"]].to_numpy(dtype=float)
    sign = hitter_side_sign(strokes["hit_x"].to_numpy(dtype=float), v[:, 0])
    return launch_actions(v * np.stack([sign, sign, np.ones_like(sign)], axis=-1))


def launch_actions(velocity: np.ndarray) -> np.ndarray:
    """Give (speed, lateral angle from +x, elevation) of launch velocities (..., 3) in the hitter's frame."""
    v = np.asarray(velocity, dtype=float)
    flat = np.hypot(v[..., 0], v[..., 1])
    return np.stack([np.sqrt(flat * flat + v[..., 2] ** 2), np.arctan2(v[..., 1], v[..., 0]),
                     np.arctan2(v[..., 2], flat)], axis=-1)


def _later_sums(values: np.ndarray, members: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """Give, per stroke on ``rows``, the summed features of its later window strokes and how many there are."""
    later = members[rows, 1:]
    present = later >= 0
    total = np.zeros((len(rows), values.shape[1]))
    for i in range(later.shape[1]):  # a loop over the horizon, not over strokes
        total[present[:, i]] += values[later[present[:, i], i]]
    return np.hstack([total, present.sum(axis=1, keepdims=True).astype(float)])


_STROKE_COLUMNS = ("hit_x", "hit_y", "hit_z", "vx", "vy", "vz", "spin_x", "spin_y", "receiver_x", "receiver_y",
                   "receiver_vy", "receiver_elbow_y")


def _ballistic(hit: np.ndarray, bounce: np.ndarray, speed: np.ndarray, topspin: np.ndarray) -> np.ndarray:
    """Give launch velocities (m, 3) that land at ``bounce`` and clear the net; NaN where none does."""
    from ..ballistics import launch

    shot = launch(hit, bounce, speed, topspin)
    ok = shot.feasible & (shot.net_clearance > 0)
    return np.where(ok[:, None], shot.velocity, np.nan)

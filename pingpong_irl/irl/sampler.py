"""The sampled-alternatives strategy of relative-entropy IRL: its settings, and what it learns from the strokes.

:class:`ShotSampler` holds every setting that applies only to sampled alternatives (so
the estimator's other parameters mean the same for both kinds of baseline). Fitted, it
holds the proposal, the outcome model and, for horizons above 1, the continuation, and
turns any strokes into choice sets (:mod:`.choice_sets`). Launches are trusted, and the
proposal is ballistic, when the flight model lands the recorded launches within
:data:`~.shots.FLIGHT_MODEL_TOLERANCE` of their recorded bounces; otherwise elevations are
drawn within the recorded range and the fit says so.
"""

from __future__ import annotations

import hashlib
import warnings

import numpy as np
import pandas as pd
from sklearn.base import BaseEstimator

from ..errors import FitWarning, ParameterError
from ..features import OUTCOME_CODES
from ..parallel import one_thread
from ..parameters import check_parameters
from .choice_sets import ChoiceSets, build_choice_sets
from .continuation import CONTINUATION_MODELS, Continuation
from .outcomes import OutcomeModel
from .shots import ELEVATION_METHODS, FLIGHT_MODEL_TOLERANCE, TOPSPIN_LIMITS, ShotProposal, StrokeShots, player_codes
from .states import StateScale, stroke_states

__all__ = ["ShotSampler", "landing_error"]

_SHARED = ("flight_model_check_", "state_scale_", "state_columns_", "trusted_launch_", "player_codes_", "proposal_",
           "outcomes_", "warning_")
"""Fitted attributes that do not depend on the features or the horizon: shared by fits on the same strokes."""
_FITTED: dict[tuple, dict] = {}
_FITTED_LIMIT = 24
"""Memo of the feature-independent part of recent fits (studies refit the same strokes per horizon and feature
set); exact: an entry is used only for the same strokes, rows, settings and seed. Fitted parts are never changed
after their fit."""

MIN_CHOICE_SETS = 30
"""Fewest expert strokes (choice sets) a sampled fit learns from: fewer give weights that mean nothing."""


class ShotSampler(BaseEstimator):
    """How RE draws the alternatives of each expert stroke and estimates what they lead to.

    ``n_alternatives`` shots per stroke from the proposal; ``n_aims`` latent aims of the
    observed shot (0: the observed shot is one candidate where it came down);
    ``elevation`` "auto" (ballistic when the flight model explains the recorded launches),
    "ballistic" or "uniform"; ``speed_range``/``elevation_range`` override the recorded
    ranges; ``include_serves`` fits serves too (a serve bounces on its own half first and
    is none of the proposal's shots); ``n_folds`` cross-fits the outcome model by rallies;
    ``continuation`` the regression of the later window shots at horizons above 1
    ("quadratic", linear cost; "neighbours", the k-NN reference, :mod:`.continuation`);
    ``k_neighbors`` sets the k of "neighbours" (default √m within [10, 100]).
    """

    _parameter_constraints = {
        "n_alternatives": ("int", 1, None), "n_aims": ("int", 0, None), "elevation": ("choice", ELEVATION_METHODS),
        "include_serves": ("bool",), "n_folds": ("int", 1, 20), "k_neighbors": ("int or None", 1, None),
        "continuation": ("choice", CONTINUATION_MODELS),
    }

    def __init__(self, *, n_alternatives: int = 32, n_aims: int = 16, elevation: str = "auto", speed_range=None,
                 elevation_range=None, include_serves: bool = False, n_folds: int = 3, k_neighbors=None,
                 continuation: str = "quadratic"):
        self.n_alternatives = n_alternatives
        self.n_aims = n_aims
        self.elevation = elevation
        self.speed_range = speed_range
        self.elevation_range = elevation_range
        self.include_serves = include_serves
        self.n_folds = n_folds
        self.k_neighbors = k_neighbors
        self.continuation = continuation

    def fit(self, strokes: pd.DataFrame, values: np.ndarray, members: np.ndarray, rows: np.ndarray,
            continuation_rows: np.ndarray, horizon: int, random_state: int = 0) -> ShotSampler:
        """Learn the proposal and outcome model from ``rows`` and the continuation from ``continuation_rows``."""
        check_parameters(self)
        # One BLAS thread: the products are small (the continuation's ridge), and a second thread costs more than
        # it saves, several times more on a busy machine.
        with one_thread("blas"):
            return self._fit(strokes, values, members, rows, continuation_rows, horizon, random_state)

    def _fit(self, strokes, values, members, rows, continuation_rows, horizon, random_state) -> ShotSampler:
        key = self._fit_key(strokes, rows, continuation_rows, random_state)
        fitted = _FITTED.get(key)
        if fitted is None:
            self._fit_shots(strokes, rows, continuation_rows, random_state)
            _FITTED[key] = {name: getattr(self, name) for name in _SHARED}
            while len(_FITTED) > _FITTED_LIMIT:
                _FITTED.pop(next(iter(_FITTED)))
        else:
            for name, value in fitted.items():
                setattr(self, name, value)
            if self.warning_ is not None:
                warnings.warn(self.warning_, FitWarning, stacklevel=3)
        self.horizon_ = int(horizon)
        shots = self.shots_of(strokes) if horizon > 1 else None
        self.continuation_ = (Continuation(self.k_neighbors, random_state, self.continuation).fit(
            shots, values, members, continuation_rows) if horizon > 1 else None)
        return self

    def _fit_shots(self, strokes, rows, continuation_rows, random_state) -> None:
        """Learn the state scale, the launch trust, the proposal and the outcome model (none depend on features)."""
        error, compared = landing_error(strokes, rows)
        self.flight_model_check_ = {"median_landing_error_m": error, "landings_compared": compared,
                                    "tolerance_m": FLIGHT_MODEL_TOLERANCE}
        trusted = bool(np.isfinite(error) and error <= FLIGHT_MODEL_TOLERANCE)
        if self.elevation == "ballistic":
            trusted = True
        elevation = self.elevation if self.elevation != "auto" else ("ballistic" if trusted else "uniform")
        self.warning_ = None
        states = stroke_states(strokes)
        self.state_scale_ = StateScale.of(states.values.to_numpy(dtype=float)[rows], states.columns)
        self.state_columns_ = states.columns
        self.trusted_launch_ = trusted and elevation == "ballistic"
        self.player_codes_ = player_codes(strokes)
        shots = self.shots_of(strokes)
        self.proposal_ = ShotProposal(elevation, self.speed_range, self.elevation_range,
                                      random_state=random_state).fit(shots, rows, continuation_rows)
        if self.elevation == "auto" and elevation == "uniform" and compared:
            self.warning_ = (f"RE: the flight model lands the recorded launches a median {error:.2f} m from their "
                             f"recorded bounces (above {FLIGHT_MODEL_TOLERANCE} m), so launches are not trusted: the "
                             f"alternatives' elevations are drawn within the recorded range and a failed ball's "
                             f"landing counts as unknown.")
            warnings.warn(self.warning_, FitWarning, stacklevel=5)
        clearance = None
        if self.trusted_launch_:
            observed = shots.observed(rows)
            flown = self.proposal_.launch(shots, rows, observed.aim_x, observed.aim_y, observed.speed, None)
            clearance = np.where(observed.valid & ~shots.failed[rows][:, None] & flown.valid,
                                 flown.net_clearance, np.nan)[:, 0]
        self.outcomes_ = OutcomeModel(n_folds=self.n_folds, random_state=random_state).fit(shots, rows, clearance)

    def _fit_key(self, strokes, rows, continuation_rows, random_state) -> tuple:
        """Give what the feature-independent part of a fit depends on (the memo's key)."""
        content = pd.util.hash_pandas_object(strokes, index=True).to_numpy()
        digest = hashlib.sha256(content.tobytes())
        for array in (rows, continuation_rows):
            digest.update(np.asarray(array, dtype=np.int64).tobytes())
        per_fit = ("k_neighbors", "continuation")
        settings = tuple(sorted((k, repr(v)) for k, v in self.get_params().items() if k not in per_fit))
        return digest.hexdigest(), settings, int(random_state), strokes.shape

    def shots_of(self, strokes: pd.DataFrame) -> StrokeShots:
        """Give ``strokes`` as shots under the fitted state scale and launch trust."""
        return StrokeShots.of(strokes, None, self.n_folds, self.trusted_launch_, state_scale=self.state_scale_,
                              state_columns=self.state_columns_, player_codes=self.player_codes_)

    def choice_sets(self, strokes: pd.DataFrame, rows: np.ndarray, names, rng: np.random.Generator) -> ChoiceSets:
        """Give the choice sets (raw window features) of the strokes on ``rows``."""
        with one_thread("blas"):  # small products: a second thread costs more than it saves, far more under load
            return build_choice_sets(self.shots_of(strokes), rows, names, self.proposal_, self.outcomes_,
                                     self.continuation_, int(self.n_alternatives), int(self.n_aims), rng)

    def describe(self) -> dict:
        """Give the fitted strategy as plain data (for the fit's diagnostics)."""
        out = {"proposal": self.proposal_.describe(), "n_alternatives": int(self.n_alternatives),
               "latent_aims": int(self.n_aims), "outcomes": self.outcomes_.describe(),
               "flight_model_check": self.flight_model_check_, "launches_trusted": self.trusted_launch_}
        if self.continuation_ is not None:
            out.update(self.continuation_.describe())
        return out


def fit_choice_sets(alternatives, data, horizon: int, scale_and_select, rng: np.random.Generator):
    """Fit the sampled-alternatives strategy on a fit's strokes and give the experts' choice sets.

    ``data`` is the fit's :class:`~.data.StrokeData`; ``scale_and_select(windows, names, cells_vary=True)`` the
    estimator's standardisation (which leaves constant features out). Gives (sets, scale, names,
    fitted sampler, info). Serves are left out unless the strategy includes them.
    """
    from sklearn.base import clone

    from ..errors import FitError
    from .scaling import select_columns
    from .shots import serves

    sampler = clone(check_sampler(alternatives))
    serve = np.zeros(len(data.strokes), dtype=bool) if sampler.include_serves else serves(data.strokes)
    expert_rows = data.expert_rows[~serve[data.expert_rows]]
    baseline_rows = data.baseline_rows[~serve[data.baseline_rows]]
    if len(expert_rows) < 2:
        text = (f"experts: {len(expert_rows)} usable expert strokes besides serves; sampled alternatives need at "
                f"least two ({{}} fits serves too).")
        raise FitError(text.format("ShotSampler(include_serves=True)"),
                       cli="--" + text.format("--include-serves"))
    rows = np.concatenate([expert_rows, baseline_rows])
    scale, keep = scale_and_select(data.windows[rows], data.names, cells_vary=True)
    names = [data.names[i] for i in keep]
    seed = int(rng.integers(2**31))
    sampler.fit(data.strokes, select_columns(data.values, keep), data.members, rows, expert_rows, int(horizon), seed)
    if "won" in names and "lost" in names and sampler.outcomes_.won_is_constant:
        # won = P(in)·rate and lost = 1 − P(in): only one combination of their weights is identified, and the fit
        # drifts along the other (Lyon's Macao file: won +47 per std with lost +11).
        warnings.warn(f"feature 'won': {sampler.outcomes_.counts_['landed']} landed balls are too few to learn where "
                      f"winners come from (a fixed winner rate), so won cannot be told apart from lost: left out.",
                      FitWarning, stacklevel=4)
        keep = [i for i in keep if data.names[i] != "won"]
        names = [data.names[i] for i in keep]
        scale = scale.select(names)
        sampler.fit(data.strokes, select_columns(data.values, keep), data.members, rows, expert_rows, int(horizon),
                    seed)
    sets = sampler.choice_sets(data.strokes, expert_rows, names, rng)
    if len(sets.rows) < MIN_CHOICE_SETS:
        raise FitError(f"experts: {len(sets.rows)} of {len(expert_rows)} rally strokes give a choice set (a recorded "
                       f"landing or a failure), too few to learn a reward from; expected at least {MIN_CHOICE_SETS}.")
    info = {"n_windows": len(sets.rows), "n_baseline": int(np.isfinite(sets.options_log_weight).sum()),
            "alternatives": {**sampler.describe(), **sets.info},
            "serves_left_out": int(len(data.expert_rows) - len(expert_rows)),
            "baseline_strokes_in_outcomes": len(baseline_rows)}
    return sets, scale, names, sampler, info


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
    landed, _, _ = landing(hit[usable], v, np.clip(topspin, *TOPSPIN_LIMITS))
    distance = np.hypot(*(landed - bounce[usable]).T)
    return float(np.median(np.where(np.isfinite(distance), distance, np.inf))), int(usable.sum())


def check_sampler(value) -> ShotSampler:
    """Give the sampled-alternatives strategy of an ``alternatives`` parameter ('sampled' or a ShotSampler)."""
    if isinstance(value, ShotSampler):
        return value
    if value == "sampled":
        return ShotSampler()
    raise ParameterError(f"alternatives: expected 'sampled', 'players' or a ShotSampler, got {value!r}.")

"""The estimators' shared fit flow, and the warnings a fit collects.

Every estimator follows scikit-learn's rules (parameters stored in ``__init__``, ``fit``
returns ``self``, fitted attributes end in ``_``) and works in three steps: the stroke
table is turned into arrays (:func:`.data.prepare_strokes`: documented features, horizon
windows, expert and baseline rows), the arrays are standardised
(:class:`.scaling.FeatureScale`, on the data fitted on) and a method-specific problem is
solved; the solution is reported per standard deviation and in raw units, with the nine
cell weights centred (:func:`.weights.reported_weights`), as a frozen
:class:`.result.IRLResult`. Warnings raised during a fit are kept in its diagnostics.
"""

from __future__ import annotations

import time
import warnings
from typing import ClassVar

import numpy as np
import pandas as pd
from sklearn.base import BaseEstimator, clone
from sklearn.utils.validation import check_is_fitted

from ..errors import FitError, FitWarning
from ..features import CELL_FEATURES, compute_features
from ..parameters import check_parameters
from ..strokes import validate_strokes
from ..windows import check_horizon, window_means, window_members
from .data import StrokeData, prepare_strokes
from .result import IRLResult
from .scaling import FeatureScale, column_moments
from .weights import reported_weights

UNPLAYED_CELL_STD = float(np.sqrt(1 / 9 * 8 / 9))
"""Std given to a table cell no fitted stroke landed in (a cell landed in one time in nine)."""

NO_BASELINE = "baseline: no usable baseline strokes; {} needs strokes of players other than the experts."
"""The error when the players setting has no baseline; ``{}`` is the setting as the caller gave it."""


class IRLEstimator(BaseEstimator):
    """Base of the estimators: the fit flow, scoring, results (see the module docstring)."""

    method: ClassVar[str] = ""
    _needs_baseline: ClassVar[bool] = True

    # --- the public flow --------------------------------------------------------------

    def fit(self, strokes: pd.DataFrame, experts, baseline=None):
        """Learn the experts' reward from the FULL stroke table; give ``self``.

        ``experts`` and ``baseline`` are player ids (a list or a comma-separated string);
        the baseline defaults to every other player who hits in the table. The parameters
        are checked first, before any data is read.
        """
        check_parameters(self)
        started = time.perf_counter()
        with _collected_warnings() as notes:
            rng = np.random.default_rng(self.random_state)
            horizon = check_horizon(self.horizon)
            data = prepare_strokes(strokes, experts, baseline, horizon, self.features,
                                   needs_baseline=self._needs_baseline, windows=self._uses_windows())
            problem, scale, extra = self._problem_from_strokes(data, rng)
            self._finish(problem, scale, horizon, data.experts, data.baseline, {**data.info, **extra}, rng,
                         started, notes)
        return self

    def reward(self, strokes: pd.DataFrame) -> pd.Series:
        """Give every stroke's window value J_H under the learned (raw-unit) reward."""
        check_is_fitted(self, "weights_")
        table = validate_strokes(strokes)
        features = compute_features(table, validate=False)
        missing = [n for n in self.feature_names_in_ if n not in features.values.columns]
        if missing:
            raise FitError(f"strokes: feature '{missing[0]}' of the fitted reward is not available in this "
                           f"stroke table; expected a table that supplies every fitted feature.")
        values = features.values[list(self.feature_names_in_)].to_numpy(dtype=float)
        windows = window_means(values, window_members(table, self.horizon_))
        return pd.Series(windows @ self.raw_weights_.to_numpy(), index=strokes.index, name="reward")

    def summary(self) -> str:
        """Give the fitted result's readable table (see :meth:`IRLResult.summary`)."""
        check_is_fitted(self, "result_")
        return self.result_.summary()

    # --- hooks for the methods ---------------------------------------------------------

    def _uses_windows(self) -> bool:
        return True

    def _problem_from_strokes(self, data: StrokeData, rng: np.random.Generator):  # pragma: no cover
        raise NotImplementedError

    def _solve(self, problem, rng: np.random.Generator) -> tuple[np.ndarray, dict]:  # pragma: no cover
        raise NotImplementedError

    def _variant(self) -> str:
        return ""

    # --- shared steps --------------------------------------------------------------------

    def _finish(self, problem, scale: FeatureScale, horizon: int, experts, baseline, info: dict, rng, started,
                notes) -> None:
        """Solve, bootstrap, and set the fitted attributes."""
        from .bootstrap import bootstrap_weights, percentile_interval

        w_std, diagnostics = self._solve(problem, rng)
        raw, per_std = reported_weights(w_std, scale)
        ci = None
        n_boot = int(self.bootstrap or 0)
        if n_boot > 0:
            samples = bootstrap_weights(clone(self), problem, n_boot, rng, self.n_jobs)
            ci = percentile_interval(np.stack([reported_weights(s, scale)[1] for s in samples]), per_std.index)
            diagnostics["bootstrap"] = n_boot
        messages = [str(w.message) for w in notes if issubclass(w.category, FitWarning)]
        diagnostics = {"method": self.method, "variant": self._variant(), **diagnostics, **info,
                       "time_s": time.perf_counter() - started, "warnings": list(dict.fromkeys(messages))}
        self.result_ = IRLResult(self.method, horizon, tuple(experts), tuple(baseline), per_std.rename("per_std"),
                                 raw.rename("raw"), scale.to_frame(), ci, diagnostics, _settings(self))
        self.horizon_ = horizon
        self.weights_ = self.result_.weights
        self.raw_weights_ = self.result_.raw_weights
        self.feature_scale_ = self.result_.feature_scale
        self.ci_ = ci
        self.diagnostics_ = diagnostics
        self.feature_names_in_ = np.asarray(scale.names, dtype=object)
        self.n_features_in_ = len(scale.names)
        self.experts_ = tuple(experts)
        self.baseline_ = tuple(baseline)

    def _fit_arrays(self, build) -> None:
        """Fit on precomputed windows: ``build(rng)`` gives (problem, scale, info)."""
        started = time.perf_counter()
        with _collected_warnings() as notes:
            rng = np.random.default_rng(self.random_state)
            horizon = check_horizon(self.horizon)
            problem, scale, info = build(rng)
            self._finish(problem, scale, horizon, (), (), info, rng, started, notes)

    def _scale_and_select(self, parts, names, *, centred: bool = True,
                          cells_vary: bool = False) -> tuple[FeatureScale, list[int]]:
        """Give the scale of the rows of ``parts`` without constant features (warned about) and the columns kept.

        With ``cells_vary`` (sampled alternatives land in every cell) a table cell the players never
        played stays in the fit, at the std of a cell hit one time in nine: never playing there is a choice.
        """
        full = FeatureScale.of(parts, names, centred=centred)
        constant = full.constant()
        if cells_vary and any(c in full.names for c in CELL_FEATURES):
            unplayed = [c for c in constant if c in CELL_FEATURES]
            std = full.std.copy()
            for name in unplayed:
                std[full.names.index(name)] = UNPLAYED_CELL_STD
                warnings.warn(f"feature '{name}': the fitted players never played there; kept, at the std of a cell "
                              f"played one time in nine.", FitWarning, stacklevel=3)
            full = FeatureScale(full.names, full.mean, std, full.centred)
            constant = [c for c in constant if c not in unplayed]
        for name in constant:
            value = full.mean[full.names.index(name)]
            warnings.warn(f"feature '{name}' is constant ({value:.4g}) in the fitted data: left out.", FitWarning,
                          stacklevel=3)
        keep = [i for i, n in enumerate(full.names) if n not in constant]
        if not keep:
            raise FitError("features: every feature is constant in the fitted data; expected at least one "
                           "that varies.")
        scale = full if self.standardise else FeatureScale.identity(full.names, centred)
        return scale.select([full.names[i] for i in keep]), keep


def warn_if_indistinguishable(expert: np.ndarray, baseline: np.ndarray, z_critical: float | None = None) -> float:
    """Warn when no feature's mean differs between expert and baseline rows beyond chance; give max |z|.

    Welch's z of each feature's mean difference, against a two-sided 5 % level with a
    Bonferroni correction over the features (``z_critical`` overrides it).
    """
    from scipy.stats import norm

    (n_e, mean_e, var_e), (n_b, mean_b, var_b) = column_moments(expert), column_moments(baseline)
    if n_e < 2 or n_b < 2:
        return float("nan")
    spread = np.sqrt(var_e / (n_e - 1) + var_b / (n_b - 1))
    difference = np.abs(mean_e - mean_b)
    z = np.divide(difference, spread, out=np.where(difference > 0, np.inf, 0.0), where=spread > 0)
    critical = norm.isf(0.025 / max(len(z), 1)) if z_critical is None else z_critical
    largest = float(z.max()) if len(z) else 0.0
    if largest < critical:
        warnings.warn(f"the experts' windows do not differ from the baseline's in any feature beyond chance "
                      f"(largest |z| {largest:.2f} < {critical:.2f}): the weights carry no reliable signal.",
                      FitWarning, stacklevel=3)
    return largest


# --- helpers ---------------------------------------------------------------------------

class _collected_warnings:
    """Record the warnings raised during a fit (a live list, for the diagnostics), then let them through."""

    def __enter__(self) -> list:
        self._catcher = warnings.catch_warnings(record=True)
        self._caught = self._catcher.__enter__()
        warnings.simplefilter("always", FitWarning)
        return self._caught

    def __exit__(self, *exc) -> None:
        caught = list(self._caught)
        self._catcher.__exit__(*exc)
        level = _outside_package_level()
        for item in caught:
            warnings.warn(item.message, item.category, stacklevel=level)


def _outside_package_level() -> int:
    """Give the ``stacklevel`` that points a warning at the first caller outside this package."""
    import os
    import sys

    package = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    frame, level = sys._getframe(1), 1
    while frame is not None and os.path.abspath(frame.f_code.co_filename).startswith(package + os.sep):
        frame, level = frame.f_back, level + 1
    return level


def _settings(estimator) -> dict:
    """Give the estimator's parameters as plain data: nested strategy objects by their class and parameters."""
    out = {}
    for name, value in estimator.get_params(deep=False).items():
        if hasattr(value, "get_params"):
            out[name] = type(value).__name__
            out.update({f"{name}__{k}": v for k, v in value.get_params(deep=False).items()})
        else:
            out[name] = value
    return out

"""Shared machinery of the IRL estimators: features, scale, weights, results, the fit flow.

Every estimator follows scikit-learn's rules (parameters stored in ``__init__``, ``fit``
returns ``self``, fitted attributes end in ``_``) and works in three steps: the stroke
table is turned into arrays (:func:`prepare_strokes`: documented features, horizon
windows, expert and baseline rows), the arrays are standardised (:class:`FeatureScale`,
on the data fitted on) and a method-specific problem is solved; the solution is
reported per standard deviation and in raw units, with the nine cell weights centred
(:func:`centre_cells`), as a frozen :class:`IRLResult`.
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np
import pandas as pd
from sklearn.base import BaseEstimator, clone
from sklearn.utils.validation import check_is_fitted

from ..errors import FitError, FitWarning
from ..features import CELL_FEATURES, compute_features
from ..strokes import validate_strokes
from .data import StrokeData, prepare_strokes
from ..windows import check_horizon, window_means, window_members

CONSTANT_TOLERANCE = 1e-9
"""A feature whose std is at most this (relative to max(1, |mean|)) counts as constant."""


@dataclass(frozen=True)
class FeatureScale:
    """Per-feature mean and std of the data a fit was standardised on.

    ``transform`` gives (f − mean)/std, or f/std when ``centred`` is False (the game
    values of MMG, sums over a rally, keep their origin). With ``std`` = 1 and
    ``mean`` = 0 it is the identity (``standardise=False``).
    """

    names: tuple[str, ...]
    mean: np.ndarray
    std: np.ndarray
    centred: bool = True

    @classmethod
    def of(cls, parts, names: Iterable[str], *, centred: bool = True) -> FeatureScale:
        """Give the scale of the rows of ``parts`` together (arrays whose last axis is the features).

        The parts are not stacked: each part's moments are pooled, so large window sets
        are not copied.
        """
        names = tuple(names)
        parts = [parts] if isinstance(parts, np.ndarray) else list(parts)
        moments = [column_moments(p) for p in parts]
        total = sum(n for n, _, _ in moments)
        if total == 0:
            return cls(names, np.zeros(len(names)), np.ones(len(names)), centred)
        mean = sum(n * m for n, m, _ in moments) / total
        var = sum(n * (v + (m - mean) ** 2) for n, m, v in moments) / total
        return cls(names, mean, np.sqrt(var), centred)

    @classmethod
    def identity(cls, names: Iterable[str], centred: bool = True) -> FeatureScale:
        """Give the scale that leaves features as they are (``standardise=False``)."""
        names = tuple(names)
        return cls(names, np.zeros(len(names)), np.ones(len(names)), centred)

    def constant(self) -> list[str]:
        """Give the features that do not vary in the data."""
        return [n for n, m, s in zip(self.names, self.mean, self.std)
                if not s > CONSTANT_TOLERANCE * max(1.0, abs(m))]

    def select(self, names: Iterable[str]) -> FeatureScale:
        """Give the scale of a subset of the features."""
        index = [self.names.index(n) for n in names]
        return FeatureScale(tuple(self.names[i] for i in index), self.mean[index], self.std[index], self.centred)

    def transform(self, values: np.ndarray) -> np.ndarray:
        """Give standardised ``values`` (any shape ending in the feature axis; the identity returns them as given)."""
        values = np.asarray(values, dtype=float)
        if not self.mean.any() and (self.std == 1).all():
            return values
        out = np.subtract(values, self.mean) if self.centred else values.copy()
        out /= self.std
        return out

    def to_frame(self) -> pd.DataFrame:
        """Give the scale as a table: one row per feature, columns ``mean`` and ``std``."""
        return pd.DataFrame({"mean": self.mean, "std": self.std}, index=pd.Index(self.names, name="feature"))


def column_moments(values: np.ndarray, chunk: int = 65536) -> tuple[int, np.ndarray, np.ndarray]:
    """Give (rows, mean, variance) of each column of ``values`` (last axis), two passes, chunked.

    The second pass works on blocks of rows, so no temporary of the data's size is made.
    """
    x = np.asarray(values, dtype=float)
    x = x.reshape(-1, x.shape[-1])
    n = len(x)
    if n == 0:
        return 0, np.zeros(x.shape[1]), np.zeros(x.shape[1])
    mean = x.mean(axis=0)
    total = np.zeros(x.shape[1])
    for start in range(0, n, chunk):  # a loop over blocks of rows, not over rows
        block = x[start:start + chunk] - mean
        total += np.einsum("ij,ij->j", block, block)
    return n, mean, total / n


def select_columns(values: np.ndarray, keep: list[int]) -> np.ndarray:
    """Give the feature columns ``keep`` of ``values`` (the array itself when that is all of them)."""
    return values if keep == list(range(values.shape[-1])) else values[..., keep]


def centre_cells(raw: pd.Series) -> pd.Series:
    """Give raw-unit weights with the nine cell weights centred (when all nine are present).

    Every shot that lands is in exactly one cell and every shot that fails is ``lost``,
    so the nine cells plus ``lost`` sum to 1 on every shot: adding c to those ten
    weights adds c to every reward and changes no choice. The representative reported
    has cell weights of mean 0, with ``lost`` (when fitted) shifted by the same amount.
    """
    out = pd.Series(raw, dtype=float).copy()
    if not all(c in out.index for c in CELL_FEATURES):
        return out
    shift = float(out[list(CELL_FEATURES)].mean())
    out[list(CELL_FEATURES)] -= shift
    if "lost" in out.index:
        out["lost"] -= shift
    return out


def reported_weights(w_std: np.ndarray, scale: FeatureScale) -> tuple[pd.Series, pd.Series]:
    """Give (raw, per-std) weights of a solution in the standardised space, cells centred in raw units."""
    raw = centre_cells(pd.Series(np.asarray(w_std, dtype=float) / scale.std, index=list(scale.names)))
    return raw, raw * scale.std


def reward_cosine(w_true: Mapping[str, float] | pd.Series, w_est: Mapping[str, float] | pd.Series,
                  std: Mapping[str, float] | pd.Series | None = None) -> float:
    """Give the cosine similarity of two reward weight vectors, as recovery is measured.

    Both are raw-unit weights (missing features weigh 0), centred as
    :func:`centre_cells` does and multiplied by ``std`` (the per-feature std of the data,
    e.g. ``estimator.feature_scale_["std"]``) before the cosine; only the features in
    ``std`` count. Without ``std`` both are taken as already standardised.
    """
    est = pd.Series(w_est, dtype=float)
    names = list(pd.Series(std).index) if std is not None else sorted(set(pd.Series(w_true).index) | set(est.index))
    true = centre_cells(pd.Series(w_true, dtype=float).reindex(names, fill_value=0.0))
    est = centre_cells(est.reindex(names, fill_value=0.0))
    if std is not None:
        scale = pd.Series(std, dtype=float).reindex(names).to_numpy()
        true, est = true * scale, est * scale
    norm = float(np.linalg.norm(true) * np.linalg.norm(est))
    return float(true.to_numpy() @ est.to_numpy() / norm) if norm > 0 else 0.0


@dataclass(frozen=True)
class IRLResult:
    """What a fit estimated, with which settings, and the optimiser's diagnostics."""

    method: str
    horizon: int
    experts: tuple[str, ...]
    baseline: tuple[str, ...]
    weights: pd.Series
    """Per standard deviation of each feature (cells centred)."""
    raw_weights: pd.Series
    """In the features' own units: ``weights / std``."""
    feature_scale: pd.DataFrame
    ci: pd.DataFrame | None
    """Bootstrap interval of ``weights`` (columns ``low``, ``high``), or None without bootstrap."""
    diagnostics: Mapping[str, Any] = field(default_factory=dict)
    settings: Mapping[str, Any] = field(default_factory=dict)

    def to_frame(self) -> pd.DataFrame:
        """Give one row per feature: ``per_std``, ``raw``, ``ci_low``, ``ci_high``."""
        frame = pd.DataFrame({"per_std": self.weights, "raw": self.raw_weights})
        frame["ci_low"] = self.ci["low"] if self.ci is not None else np.nan
        frame["ci_high"] = self.ci["high"] if self.ci is not None else np.nan
        frame.index.name = "feature"
        return frame

    def to_dict(self) -> dict:
        """Give the result as plain data: the JSON that ``pingpong-irl infer`` writes."""
        weights = {}
        for name in self.weights.index:
            ci = None if self.ci is None else [float(self.ci.at[name, "low"]), float(self.ci.at[name, "high"])]
            weights[name] = {"per_std": float(self.weights[name]), "raw": float(self.raw_weights[name]), "ci": ci}
        scale = {name: {"mean": float(row["mean"]), "std": float(row["std"])}
                 for name, row in self.feature_scale.iterrows()}
        settings = {k: v if isinstance(v, (int, float, str, bool, list, tuple, type(None))) else repr(v)
                    for k, v in self.settings.items()}
        return {"method": self.method, "horizon": self.horizon, "experts": list(self.experts),
                "baseline": list(self.baseline), "weights": weights, "feature_scale": scale,
                "diagnostics": dict(self.diagnostics), "settings": settings}

    def summary(self) -> str:
        """Give a table a person can read: the weights, their intervals and the diagnostics."""
        d = self.diagnostics
        lines = [f"{self.method.upper()} ({d.get('variant', '')}), horizon {self.horizon}".replace(" ()", ""),
                 f"experts: {', '.join(self.experts) or '-'}; baseline: {', '.join(self.baseline) or '-'}",
                 f"windows: {d.get('n_windows')} expert, {d.get('n_baseline')} baseline; "
                 f"solver {d.get('solver')} ({d.get('status')}), {d.get('iterations')} iterations, "
                 f"objective {_fmt(d.get('objective'))}, {_fmt(d.get('time_s'))} s"]
        if d.get("ess") is not None:
            lines.append(f"effective sample size {_fmt(d['ess'])}; gradient norm {_fmt(d.get('gradient_norm'))}")
        lines.append(self.to_frame().to_string(float_format=lambda v: f"{v: .4f}"))
        lines += [f"warning: {w}" for w in d.get("warnings", [])]
        return "\n".join(lines)


class IRLEstimator(BaseEstimator):
    """Base of the estimators: the fit flow, scoring, results (see the module docstring)."""

    method: ClassVar[str] = ""
    _needs_baseline: ClassVar[bool] = True

    # --- the public flow --------------------------------------------------------------

    def fit(self, strokes: pd.DataFrame, experts, baseline=None):
        """Learn the experts' reward from the FULL stroke table; give ``self``.

        ``experts`` and ``baseline`` are player ids (a list or a comma-separated string);
        the baseline defaults to every other player who hits in the table.
        """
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
                                 raw.rename("raw"), scale.to_frame(), ci, diagnostics, self.get_params(deep=False))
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

    def _scale_and_select(self, parts, names, *, centred: bool = True) -> tuple[FeatureScale, list[int]]:
        """Give the scale of the rows of ``parts`` without constant features (warned about) and the columns kept."""
        full = FeatureScale.of(parts, names, centred=centred)
        constant = full.constant()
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


def _fmt(value) -> str:
    if value is None:
        return "-"
    return f"{value:.4g}" if isinstance(value, (float, np.floating)) else str(value)

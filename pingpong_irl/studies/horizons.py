"""How far ahead does a player plan? The horizon study: held-out likelihood by horizon, reward difference, AUC.

For each horizon H = 1 … ``max_horizon`` the experts' reward is fitted on part of their
rallies and their other rallies' strokes are scored (RE's conditional log-likelihood,
:meth:`~pingpong_irl.irl.RelativeEntropyIRL.log_likelihood`, the same choice sets at every
H), by rally folds, so that no held-out rally ever enters its own fit. The rule: the
horizon with the highest held-out log-likelihood is picked when its lead over every other
horizon has a rally-bootstrap 95 % interval above 0; otherwise the answer is "not
distinguishable" (``best_horizon`` None) with the horizons it cannot be told from.

Beside it, the source study's measures: the reward difference between the experts' and
each other player's strokes under the experts' reward, and the held-out AUC of experts
against the others (leave one player out), each per H and with the chosen method.

The comparison runs twice (docs/design.md §5): with every feature and with a horizon-test set
that leaves out proxies of future value (:data:`FUTURE_PROXIES`: features that describe a
set-up, so that a myopic reward which likes them explains set-up shots as well as
planning does). The study's ``best_horizon`` is the horizon-test set's.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd
from joblib import delayed
from sklearn.base import clone
from sklearn.metrics import roc_auc_score

from ..errors import FitError, FitWarning
from ..irl import RelativeEntropyIRL, make_estimator
from ..irl.bootstrap import group_mean_interval
from ..irl.data import player_list, resolve_players
from ..parallel import runner
from ..strokes import rally_codes, validate_strokes

FUTURE_PROXIES = ("opp_distance", "opp_motion", "edge_side", "elbow_distance")
"""Features left out of the horizon-test set: they describe what a shot does to the receiver, which is what a
set-up buys, so a myopic reward that weighs them can mimic planning (docs/design.md §5)."""
RESAMPLES = 1000
"""Rally-bootstrap resamples of the held-out log-likelihood and its differences."""
FOLDS = 3
"""Rally folds of the held-out likelihood."""


@dataclass(frozen=True)
class HorizonComparison:
    """One feature set's comparison: per horizon the held-out likelihood and the source's measures, and the pick."""

    features: tuple[str, ...] | None
    by_horizon: list[dict[str, Any]]
    best_horizon: int | None
    reason: str
    diagnostics: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict:
        return {"features": None if self.features is None else list(self.features), "best_horizon": self.best_horizon,
                "reason": self.reason, "by_horizon": self.by_horizon, "diagnostics": self.diagnostics}


@dataclass(frozen=True)
class HorizonStudy:
    """The study's result: the horizon-test set's pick and both feature sets' comparisons."""

    experts: tuple[str, ...]
    baseline: tuple[str, ...]
    method: str
    feature_sets: dict[str, HorizonComparison]

    @property
    def best_horizon(self) -> int | None:
        return self.feature_sets["horizon_test"].best_horizon

    def to_dict(self) -> dict:
        """Give the study as the JSON ``pingpong-irl horizons`` writes."""
        test = self.feature_sets["horizon_test"]
        return {"best_horizon": self.best_horizon, "reason": test.reason, "method": self.method,
                "experts": list(self.experts), "baseline": list(self.baseline), "by_horizon": test.by_horizon,
                "feature_sets": {name: c.to_dict() for name, c in self.feature_sets.items()},
                "diagnostics": {"rule": "the horizon with the highest held-out log-likelihood, when its lead over "
                                        "every other horizon has a 95 % rally-bootstrap interval above 0",
                                "folds": FOLDS, "resamples": RESAMPLES, "future_proxies": list(FUTURE_PROXIES),
                                **test.diagnostics}}

    def summary(self) -> str:
        """Give the verdict and the per-horizon figures in plain words."""
        lines = [f"Horizon study of {', '.join(self.experts)} ({self.method.upper()} for the reward measures)"]
        for name, comparison in self.feature_sets.items():
            title = "every feature" if name == "full" else "without proxies of future value"
            best = comparison.best_horizon
            verdict = ("cannot tell" if best is None else f"plans {best} shots ahead" if best > 1 else
                       f"{ONE_SHOT_VERDICT} ({ONE_SHOT_MEANING})")
            lines.append(f"  {title}: {verdict} — {comparison.reason}")
            for row in comparison.by_horizon:
                low, high = row["heldout_loglik_ci"]
                lines.append(f"    H = {row['horizon']}: held-out log-likelihood {row['heldout_loglik']:.3f} "
                             f"[{low:.3f}, {high:.3f}] nats per shot, reward difference "
                             f"{_fmt(row['reward_difference'])}, AUC {_fmt(row['auc'])}")
        return "\n".join(lines)


ONE_SHOT_VERDICT = "no planning seen"
"""The short verdict of an H = 1 pick (see :data:`ONE_SHOT_MEANING`)."""
ONE_SHOT_MEANING = ("longer windows explain the shots no better; that is no sign of planning, but it does not rule "
                    "out planning that the recorded rallies cannot show")
"""What an H = 1 pick says: a set-up's payoff is barely learnable from recorded rallies (docs/planning.md)."""

FEATURE_SETS = ("full", "horizon_test")
"""The comparisons the study can run: every feature, and the horizon-test set (the one its pick comes from)."""


def compare_horizons(strokes: pd.DataFrame, experts, baseline=None, *, method: str = "re", max_horizon: int = 3,
                     features=None, feature_sets=FEATURE_SETS, random_state: int = 0, n_jobs=None,
                     progress=None) -> HorizonStudy:
    """Run the horizon study of ``experts`` (see the module docstring); ``baseline`` defaults to every other player.

    ``features`` restricts the full set (the horizon-test set is it without
    :data:`FUTURE_PROXIES`); ``feature_sets`` the comparisons run (the horizon-test set always,
    since the pick is its); ``progress`` wraps the list of fits (e.g. a progress bar).
    """
    table = validate_strokes(strokes)
    if method not in ("re", "mms", "mmg"):
        raise FitError(f"method: expected one of re, mms, mmg, got {method!r}.")
    if isinstance(max_horizon, bool) or not isinstance(max_horizon, (int, np.integer)) or max_horizon < 2:
        raise FitError(f"max_horizon: expected a whole number ≥ 2 (horizons are compared), got {max_horizon!r}.")
    experts, baseline = resolve_players(table, player_list(experts, "experts"), baseline, needs_baseline=False)
    from ..features import FEATURE_NAMES

    full = None if features is None else tuple(features)
    test = tuple(n for n in (FEATURE_NAMES if full is None else full) if n not in FUTURE_PROXIES)
    horizons = list(range(1, int(max_horizon) + 1))
    unknown = sorted(set(feature_sets) - set(FEATURE_SETS))
    if unknown or "horizon_test" not in feature_sets:
        raise FitError(f"feature_sets: expected 'horizon_test' and optionally 'full', got {list(feature_sets)!r}.")
    sets = {name: chosen for name, chosen in (("full", full), ("horizon_test", test)) if name in feature_sets}
    jobs = [(name, h) for name in sets for h in horizons]
    runs = runner(n_jobs)(delayed(_one_horizon)(table, experts, baseline, method, h, sets[name], random_state)
                          for name, h in (progress(jobs) if progress else jobs))
    results = {}
    for name in sets:
        per_horizon = {h: run for (n, h), run in zip(jobs, runs, strict=True) if n == name}
        results[name] = _decide(per_horizon, sets[name], random_state)
    return HorizonStudy(tuple(experts), tuple(baseline), method, results)


def held_out_log_likelihood(strokes: pd.DataFrame, experts, horizon: int, features=None, *, folds: int = FOLDS,
                            random_state: int = 0, fit=None) -> pd.Series:
    """Give each expert stroke's held-out log-likelihood at ``horizon`` (rally folds; NaN where not scored).

    The experts' rallies are split into ``folds`` (seeded); each fold's strokes are scored
    by the fit on every other rally. ``fit`` (a callable taking the training table) is
    for instrumenting the fits in tests.
    """
    codes = rally_codes(strokes)
    hitter = strokes["hitter"].astype(str).to_numpy()
    expert_rallies = np.unique(codes[np.isin(hitter, experts)])
    order = np.random.default_rng(random_state).permutation(len(expert_rallies))
    fold_of = dict(zip(expert_rallies[order], np.arange(len(order)) % folds, strict=True))
    fold = np.array([fold_of.get(c, -1) for c in codes])
    out = pd.Series(np.nan, index=strokes.index, name="log_likelihood")
    for k in range(folds):
        train, held = strokes[fold != k], strokes[fold == k]
        if fit is None:
            estimator = RelativeEntropyIRL(horizon=horizon, features=None if features is None else list(features),
                                           random_state=random_state)
            fitted = estimator.fit(train, list(experts))
        else:
            fitted = fit(train)
        scored = fitted.log_likelihood(held, list(experts), per_stroke=True, random_state=random_state + 1)
        out.loc[scored.index] = scored
    return out


def _one_horizon(strokes, experts, baseline, method, horizon, features, random_state) -> dict:
    """Give one (feature set, horizon) cell of the study, its fits' warnings recorded rather than printed.

    The cell runs in a worker process, where a warning would go straight to the worker's
    stderr; the study keeps each distinct message, with a count, in its diagnostics.
    """
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", FitWarning)
        cell = _horizon_cell(strokes, experts, baseline, method, horizon, features, random_state)
    counts: dict[str, int] = {}
    for w in caught:
        if issubclass(w.category, FitWarning):
            counts[str(w.message)] = counts.get(str(w.message), 0) + 1
        else:  # not the fits' own: pass it on as it came
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    cell["fit_warnings"] = [{"message": m, "count": c} for m, c in counts.items()]
    return cell


def _horizon_cell(strokes, experts, baseline, method, horizon, features, random_state) -> dict:
    """Give one (feature set, horizon) cell of the study: held-out scores, reward difference, AUC."""
    ll = held_out_log_likelihood(strokes, experts, horizon, features, random_state=random_state)
    params = {"horizon": horizon, "features": None if features is None else list(features),
              "random_state": random_state}
    estimator = make_estimator(method, **params)
    fitted = clone(estimator).fit(strokes, list(experts), list(baseline) or None)
    value = fitted.reward(strokes)
    hitter = strokes.loc[value.index, "hitter"].astype(str)
    expert_value = float(value[hitter.isin(experts)].mean())
    others = {p: float(expert_value - value[hitter == p].mean()) for p in baseline if (hitter == p).any()}
    return {"log_likelihood": ll, "rallies": pd.Series(rally_codes(strokes), index=strokes.index),
            "reward_difference": float(np.mean(list(others.values()))) if others else None,
            "reward_difference_by_player": others,
            "auc": _held_out_auc(strokes, experts, baseline, estimator)}


def _held_out_auc(strokes, experts, baseline, estimator) -> float | None:
    """Give the leave-one-player-out AUC of experts against the others by mean window value (None if undefined)."""
    if len(experts) < 2 or len(baseline) < 1:
        return None
    scores, labels = [], []
    for player in (*experts, *baseline):
        trained = [e for e in experts if e != player]
        rest = [b for b in baseline if b != player] or None
        fitted = clone(estimator).fit(strokes[strokes["hitter"].astype(str) != player], trained, rest)
        value = fitted.reward(strokes)
        scores.append(float(value[strokes.loc[value.index, "hitter"].astype(str) == player].mean()))
        labels.append(player in experts)
    return float(roc_auc_score(labels, scores))


def _decide(per_horizon: dict[int, dict], features, random_state: int) -> HorizonComparison:
    """Apply the selection rule to one feature set's held-out scores; give the comparison."""
    frame = pd.DataFrame({h: run["log_likelihood"] for h, run in per_horizon.items()}).dropna()
    if frame.empty:
        raise FitError("experts: no stroke was scored at every horizon; expected rallies with several strokes of "
                       "the experts.")
    means = frame.mean()
    best = int(means.idxmax())
    rows, ties = [], []
    for h, run in per_horizon.items():
        mean, low, high = group_mean_interval(frame[h].to_numpy(), _rallies_of(frame, run), RESAMPLES,
                                              np.random.default_rng(random_state))
        lead = None
        if h != best:
            _, lead_low, lead_high = group_mean_interval((frame[best] - frame[h]).to_numpy(), _rallies_of(frame, run),
                                                         RESAMPLES, np.random.default_rng(random_state))
            lead = [lead_low, lead_high]
            if lead_low <= 0:
                ties.append(h)
        rows.append({"horizon": h, "heldout_loglik": mean, "heldout_loglik_ci": [low, high],
                     "lead_of_best_ci": lead, "reward_difference": run["reward_difference"],
                     "reward_difference_by_player": run["reward_difference_by_player"], "auc": run["auc"]})
    if ties:
        reason = (f"H = {best} has the highest held-out log-likelihood, but it cannot be told from H = "
                  f"{', '.join(map(str, ties))}: the 95 % interval of its lead covers 0")
        pick = None
    else:
        reason = f"H = {best} explains held-out shots best, and its lead over every other horizon is clear"
        pick = best
    warned = {f"H{h}": run.get("fit_warnings", []) for h, run in per_horizon.items() if run.get("fit_warnings")}
    return HorizonComparison(features, rows, pick, reason, {"held_out_strokes": int(len(frame)),
                                                            "fit_warnings": warned})


def _rallies_of(frame: pd.DataFrame, run: dict) -> np.ndarray:
    """Give the rally of each scored stroke (the bootstrap resamples rallies whole)."""
    return run["rallies"].reindex(frame.index).to_numpy()


def _fmt(value) -> str:
    return "—" if value is None else f"{value:+.3f}"

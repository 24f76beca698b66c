"""What the skill classifier scores a player's strokes with, and how it turns scores into a class.

* :class:`RewardScorer`: learns an expert-versus-novice reward from a training table and
  gives a per-stroke score of other strokes: ``score="value"`` the stroke's window value
  under the learned reward (for a combined method such as ``"mms+mmg"``, the mean of each
  method's value on the scale of its training groups, :class:`CombinedScorer`);
  ``score="ratio"`` the log-likelihood ratio of the stroke under the experts' and the
  novices' RE rewards (sampled alternatives; both scored on the experts' fit's choice sets,
  so the ratio compares rewards, not choice sets).
* :func:`midpoint_threshold`, :func:`choose_threshold`: decision rules, from labelled
  held-out scores only (the midpoint of the groups' means; the best-balanced-accuracy cut).
* :func:`rally_bootstrap`: a player's mean score resampled by whole rallies.
* :func:`mean_features`: each player's mean documented features (the statistics baseline).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, replace

import numpy as np
import pandas as pd

from ..errors import FitError
from ..features import compute_features
from ..irl import RelativeEntropyIRL, make_estimator
from ..strokes import rally_codes

SCORES = ("value", "ratio")
"""The per-stroke scores a :class:`RewardScorer` can give."""
METHODS = ("re", "mms", "mmg")
"""The IRL methods a :class:`RewardScorer` fits, alone or joined by '+' (a combined reward)."""


@dataclass(frozen=True)
class RewardScorer:
    """An expert-versus-novice reward learner and the per-stroke score it gives (see the module docstring).

    ``alternatives``: 'sampled' fits the experts' shots against sampled alternatives at
    their own states (novices add outcomes only); 'players' is the source study's setting,
    the experts' windows against the novices'.
    """

    method: str = "re"
    horizon: int = 1
    score: str = "value"
    alternatives: str = "players"
    features: tuple[str, ...] | None = None
    random_state: int = 0

    def __post_init__(self) -> None:
        if not self.method or any(m not in METHODS for m in self.method.split("+")):
            raise FitError(f"method: expected one of {', '.join(METHODS)} or several joined by '+' (e.g. "
                           f"'mms+mmg'), got {self.method!r}.")
        if self.score not in SCORES:
            raise FitError(f"score: expected one of {', '.join(SCORES)}, got {self.score!r}.")
        if self.alternatives not in ("sampled", "players"):
            raise FitError(f"alternatives: expected 'sampled' or 'players', got {self.alternatives!r}.")
        if self.score == "ratio" and (self.method != "re" or self.alternatives != "sampled"):
            raise FitError(f"score: 'ratio' needs RE with sampled alternatives (a choice likelihood), got method "
                           f"{self.method!r} with alternatives {self.alternatives!r}.")

    def fit(self, strokes: pd.DataFrame, experts, novices) -> FittedScorer:
        """Learn the reward(s) from ``strokes`` with ``experts`` against ``novices``; give the fitted scorer."""
        params = {"horizon": self.horizon, "features": None if self.features is None else list(self.features),
                  "alternatives": self.alternatives, "random_state": self.random_state}
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # a fit's warnings are kept in its diagnostics
            if self.score == "ratio":
                first = RelativeEntropyIRL(**params).fit(strokes, list(experts), list(novices))
                second = RelativeEntropyIRL(**params).fit(strokes, list(novices), list(experts))
                return FittedScorer(self, first, second)
            if "+" in self.method:
                return CombinedScorer(self, tuple(_anchored_part(replace(self, method=m), strokes, experts, novices)
                                                  for m in self.method.split("+")))
            return FittedScorer(self, make_estimator(self.method, **params).fit(strokes, list(experts),
                                                                                 list(novices)), None)


def _anchored_part(scorer: RewardScorer, strokes, experts, novices) -> tuple[FittedScorer, float, float]:
    """Fit one method of a combined reward; give it with its training novices' mean and the groups' gap."""
    part = scorer.fit(strokes, experts, novices)
    e, n = group_means(part, strokes, experts, novices)
    return part, n, (e - n if e != n else 1.0)


@dataclass(frozen=True)
class CombinedScorer:
    """Several methods' rewards joined: the mean of their per-stroke values, each on its training groups' scale.

    Each part's value is shifted and scaled so that its own training novices' mean is 0 and the
    experts' 1, so no method outweighs another by the size of its weights.
    """

    scorer: RewardScorer
    parts: tuple[tuple[FittedScorer, float, float], ...]

    def per_stroke(self, strokes: pd.DataFrame, players) -> pd.Series:
        """Give the mean anchored value of every stroke of ``players`` that each part scores."""
        values = pd.concat([(part.per_stroke(strokes, players) - offset) / scale
                            for part, offset, scale in self.parts], axis=1).dropna()
        return values.mean(axis=1).rename("value")

    def weights(self) -> dict[str, float]:
        """Give the combined reward per std: the mean of the parts' weights per std, each over its scale."""
        out: dict[str, float] = {}
        for part, _, scale in self.parts:
            for k, v in part.weights().items():
                out[k] = out.get(k, 0.0) + v / scale / len(self.parts)
        return out


@dataclass(frozen=True)
class FittedScorer:
    """A fitted :class:`RewardScorer`: ``estimator`` the expert(-vs-novice) fit, ``novice`` the novices' for ratio."""

    scorer: RewardScorer
    estimator: object
    novice: object | None

    def per_stroke(self, strokes: pd.DataFrame, players) -> pd.Series:
        """Give the score of every usable stroke of ``players`` in ``strokes`` (indexed like ``strokes``)."""
        players = list(players)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            if self.novice is None:
                value = self.estimator.reward(strokes)
                hitter = strokes.loc[value.index, "hitter"].astype(str)
                return value[hitter.isin(players).to_numpy()].dropna()
            seed = self.scorer.random_state + 1
            expert = self.estimator.log_likelihood(strokes, players, per_stroke=True, random_state=seed)
            novice = self.estimator.log_likelihood(strokes, players, per_stroke=True, random_state=seed,
                                                   weights=self.novice.raw_weights_)
        return (expert - novice).dropna().rename("log_ratio")

    def weights(self) -> dict[str, float]:
        """Give the learned reward per std (for 'ratio': the experts' minus the novices')."""
        first = self.estimator.weights_
        if self.novice is None:
            return {k: float(v) for k, v in first.items()}
        diff = first.sub(self.novice.weights_, fill_value=0.0)
        return {k: float(v) for k, v in diff.items()}


def group_means(fitted, train, experts, novices) -> tuple[float, float]:
    """Give the training experts' and novices' mean per-player scores under ``fitted`` (in-sample)."""
    per_stroke = fitted.per_stroke(train, [*experts, *novices])
    by_player = per_stroke.groupby(train.loc[per_stroke.index, "hitter"].astype(str).to_numpy()).mean()
    return float(by_player.reindex(list(experts)).mean()), float(by_player.reindex(list(novices)).mean())


def _labelled(scores, labels) -> tuple[np.ndarray, np.ndarray]:
    """Give ``scores`` and ``labels`` as arrays, checked: one finite score per label, both groups present."""
    scores = np.asarray(scores, dtype=float)
    labels = np.asarray(labels, dtype=bool)
    if scores.shape != labels.shape or not np.all(np.isfinite(scores)):
        raise FitError("scores: expected one finite score per label.")
    if labels.all() or not labels.any():
        raise FitError("labels: expected held-out scores of both experts and novices to choose a threshold.")
    return scores, labels


def midpoint_threshold(scores, labels) -> float:
    """Give the midpoint of the labelled held-out ``scores``' group means (``labels`` True = expert)."""
    scores, labels = _labelled(scores, labels)
    return float(0.5 * (scores[labels].mean() + scores[~labels].mean()))


def choose_threshold(scores, labels) -> float:
    """Give the cut that best separates labelled held-out ``scores`` (``labels`` True = expert, above the cut).

    Candidates are the midpoints between consecutive distinct scores and one step beyond
    either end; the one with the highest balanced accuracy wins, ties going to the
    candidate nearest the midpoint of the two groups' mean scores.
    """
    scores, labels = _labelled(scores, labels)
    distinct = np.unique(scores)
    step = max(float(np.ptp(distinct)), 1.0) * 1e-6
    cuts = np.concatenate([[distinct[0] - step], (distinct[:-1] + distinct[1:]) / 2, [distinct[-1] + step]])
    above = scores[None, :] > cuts[:, None]
    balanced = 0.5 * (above[:, labels].mean(axis=1) + (~above[:, ~labels]).mean(axis=1))
    middle = midpoint_threshold(scores, labels)
    best = np.flatnonzero(np.isclose(balanced, balanced.max()))
    return float(cuts[best[np.argmin(np.abs(cuts[best] - middle))]])


def rally_bootstrap(values: np.ndarray, rallies: np.ndarray, resamples: int, rng: np.random.Generator) -> np.ndarray:
    """Give ``resamples`` means of ``values``, each over a resample of the rallies drawn whole."""
    labels, position = np.unique(np.asarray(rallies), return_inverse=True)
    sums = np.bincount(position, weights=np.asarray(values, dtype=float), minlength=len(labels))
    sizes = np.bincount(position, minlength=len(labels)).astype(float)
    counts = rng.multinomial(len(labels), np.full(len(labels), 1.0 / len(labels)), size=int(resamples))
    return (counts @ sums) / np.maximum(counts @ sizes, 1.0)


def rally_bootstrap_rows(values: np.ndarray, rallies: np.ndarray, resamples: int,
                         rng: np.random.Generator) -> np.ndarray:
    """Give ``resamples`` column means of the rows ``values`` (n, d), resampling the rallies whole: (resamples, d)."""
    labels, position = np.unique(np.asarray(rallies), return_inverse=True)
    sums = np.zeros((len(labels), values.shape[1]))
    np.add.at(sums, position, values)
    sizes = np.bincount(position, minlength=len(labels)).astype(float)
    counts = rng.multinomial(len(labels), np.full(len(labels), 1.0 / len(labels)), size=int(resamples))
    return (counts @ sums) / np.maximum(counts @ sizes, 1.0)[:, None]


def mean_features(strokes: pd.DataFrame, players) -> tuple[pd.DataFrame, dict[str, tuple[np.ndarray, np.ndarray]]]:
    """Give each player's mean documented features and, per player, ``(values, rallies)`` of its strokes.

    A feature that is missing for every stroke of some player is left out (its mean would be
    invented); a stroke's missing value of a kept feature counts as its player's mean, so the
    rally bootstrap of the rows resamples the same mean.
    """
    features = compute_features(strokes, validate=False).values
    hitter = strokes["hitter"].astype(str).to_numpy()
    codes = rally_codes(strokes)
    values = features.to_numpy(dtype=float)
    own = {p: hitter == p for p in players}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # an all-missing column of a player is left out below
        means = np.vstack([np.nanmean(values[rows], axis=0) if rows.any() else np.full(values.shape[1], np.nan)
                           for rows in own.values()])
    usable = np.all(np.isfinite(means), axis=0) & (np.ptp(means, axis=0) > 0)
    frame = pd.DataFrame(means[:, usable], index=list(own), columns=features.columns[usable])
    rows = {}
    for k, (player, mask) in enumerate(own.items()):
        block = values[mask][:, usable]
        rows[player] = (np.where(np.isnan(block), means[k, usable], block), codes[mask])
    return frame, rows

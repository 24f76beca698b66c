"""The skill classifiers' leave-one-player-out folds: IRL, the statistics baseline and the reward-difference rule.

Each classifier gives, for a held-out player and a training table that holds none of its
rallies, the player's raw score, rally-bootstrap resamples of that score and the fold's
decision threshold (expert above it), every part learned from the training players only:

* :class:`IRLFolds`: the :class:`~.skill_scores.RewardScorer`'s reward; the threshold is
  the midpoint of the groups' means (or the best cut) of inner held-out scores of the training players
  (player folds inside the training players, each scored by a fit without it);
* :class:`RewardDifferenceFolds`: the source study's rule, the experts-vs-novices reward
  (players' windows as alternatives) and the midpoint of the training groups' mean rewards;
* :class:`StatisticsFolds`: scikit-learn's logistic regression on the players' mean
  documented features (standardised); its log-odds are the score and 0 the threshold.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd
from sklearn.linear_model import LogisticRegression
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler

from ..errors import FitError
from ..strokes import rally_codes
from .skill_scores import (
    RewardScorer,
    choose_threshold,
    group_means,
    mean_features,
    midpoint_threshold,
    rally_bootstrap,
    rally_bootstrap_rows,
)

INNER_FOLDS = 3
"""Player folds inside the training players, for the IRL threshold."""
THRESHOLD_RULES = {"midpoint": (midpoint_threshold, "midpoint of the group means of"),
                   "cut": (choose_threshold, "best cut of")}
"""How the IRL threshold is drawn from labelled held-out scores (docs/skill.md compares them)."""
INNER_KEEP = 2
"""Fewest players of each group an inner fit keeps; with fewer, the in-sample midpoint is the threshold."""
LOGISTIC_C = 1.0
"""Inverse L2 penalty of the statistics baseline (scikit-learn's default; few players, many features)."""


def without_players(strokes: pd.DataFrame, players) -> pd.DataFrame:
    """Give ``strokes`` without every rally in which one of ``players`` hits (its opponents' strokes too)."""
    players = list(players)
    if not players:
        return strokes
    codes = rally_codes(strokes)
    hit = strokes["hitter"].astype(str).isin(players).to_numpy()
    return strokes[~np.isin(codes, np.unique(codes[hit]))]


def rallies_of(strokes: pd.DataFrame, players) -> pd.DataFrame:
    """Give the whole rallies in which one of ``players`` hits (the windows need the rally around a stroke)."""
    codes = rally_codes(strokes)
    hit = strokes["hitter"].astype(str).isin(list(players)).to_numpy()
    return strokes[np.isin(codes, np.unique(codes[hit]))]


@dataclass(frozen=True)
class FoldScore:
    """A held-out player's raw score, its rally-bootstrap resamples, and its fold's threshold and rule."""

    score: float
    resamples: np.ndarray
    threshold: float
    rule: str
    strokes: int


class IRLFolds:
    """IRL: a reward learned without the held-out player, a threshold from inner player folds."""

    name = "irl"

    def __init__(self, scorer: RewardScorer, fit=None, *, resamples: int, inner_folds: int = INNER_FOLDS,
                 anchor: bool = True, rule: str = "midpoint"):
        if rule not in THRESHOLD_RULES:
            raise FitError(f"threshold: expected one of {', '.join(THRESHOLD_RULES)}, got {rule!r}.",
                           cli=f"--threshold: expected one of {', '.join(THRESHOLD_RULES)}, got {rule!r}.")
        self.rule = rule
        self.scorer = scorer
        self.anchor = anchor
        self.fit = scorer.fit if fit is None else fit
        self.resamples = resamples
        self.inner_folds = inner_folds

    def fold(self, strokes: pd.DataFrame, train: pd.DataFrame, experts, novices, player: str,
             rng: np.random.Generator) -> FoldScore:
        fitted = self._anchored(self.fit(train, experts, novices), train, experts, novices)
        threshold, rule = self.threshold(train, experts, novices, fitted, rng)
        return _scored(fitted, strokes, player, threshold, rule, self.resamples, rng)

    def threshold(self, train, experts, novices, fitted, rng) -> tuple[float, str]:
        """Give the fold's threshold from inner held-out scores, or the in-sample midpoint when labels are too few.

        Inner folds need every inner fit to keep at least :data:`INNER_KEEP` players of each
        group: a reward fitted on one expert says little about where the fold's own fit puts
        a held-out player (on Sony Ace, 2 against 5, such inner cuts called two elite
        amateurs experts; docs/skill.md).
        """
        inner = self.inner_scores(train, experts, novices, rng)
        if isinstance(inner, str):
            return _midpoint(fitted, train, experts, novices), f"in-sample midpoint ({inner})"
        scores, labels, k = inner
        choose, words = THRESHOLD_RULES[self.rule]
        return choose(scores, labels), f"{words} {len(scores)} inner held-out scores ({k} player folds)"

    def inner_scores(self, train, experts, novices, rng) -> tuple[np.ndarray, np.ndarray, int] | str:
        """Give the training players' inner held-out scores, their labels (True = expert) and the fold count.

        Each of ``k`` player folds (every group dealt round them at random) is scored by a
        fit on the other training players, on that fit's anchored scale. Gives the reason
        instead when a group is too small for inner fits or the folds scored one group.
        """
        k = min(self.inner_folds, len(experts), len(novices))
        if k < 2 or min(len(g) - -(-len(g) // k) for g in (experts, novices)) < INNER_KEEP:
            return f"a group has fewer than {INNER_KEEP + 1} training players"
        folds = {}
        for group in (experts, novices):
            for i, p in enumerate(rng.permutation(list(group))):
                folds[str(p)] = i % k
        scores, labels = [], []
        for j in range(k):
            held = [p for p, f in folds.items() if f == j]
            inner_e, inner_n = [e for e in experts if e not in held], [n for n in novices if n not in held]
            inner_train = without_players(train, held)
            inner = self._anchored(self.fit(inner_train, inner_e, inner_n), inner_train, inner_e, inner_n)
            per_stroke = inner.per_stroke(rallies_of(train, held), held)
            hitter = train.loc[per_stroke.index, "hitter"].astype(str)
            for p in held:
                own = per_stroke[(hitter == p).to_numpy()]
                if len(own):
                    scores.append(float(own.mean()))
                    labels.append(p in experts)
        if all(labels) or not any(labels):
            return "inner folds scored one group"
        return np.asarray(scores), np.asarray(labels, dtype=bool), k

    def final(self, train, experts, novices, lopo: dict[str, FoldScore]) -> tuple[Any, float, str]:
        """Give the model of every labelled player and its threshold, by the fold rule on the LOPO raw scores."""
        fitted = self._anchored(self.fit(train, experts, novices), train, experts, novices)
        names = list(lopo)
        choose, words = THRESHOLD_RULES[self.rule]
        threshold = choose([lopo[p].score for p in names], [p in experts for p in names])
        return fitted, threshold, f"{words} the leave-one-player-out scores"

    def score_unknown(self, model, strokes, player, threshold, rule, rng) -> FoldScore:
        return _scored(model, strokes, player, threshold, rule, self.resamples, rng)

    def _anchored(self, fitted, train, experts, novices):
        """Give ``fitted`` on the scale of its own training groups: novices' mean 0, experts' mean 1 (in-sample).

        Fits on different players give rewards of different sizes; on this scale the inner
        folds' held-out scores and the outer fit's score can share one threshold.
        """
        if not self.anchor:
            return fitted
        e, n = group_means(fitted, train, experts, novices)
        return AnchoredScorer(fitted, n, e - n if e != n else 1.0)


@dataclass(frozen=True)
class AnchoredScorer:
    """A fitted scorer whose per-stroke scores are shifted and scaled: ``(score − offset) / scale``."""

    fitted: Any
    offset: float
    scale: float

    def per_stroke(self, strokes, players) -> pd.Series:
        return (self.fitted.per_stroke(strokes, players) - self.offset) / self.scale

    def weights(self) -> dict[str, float]:
        return self.fitted.weights()


class RewardDifferenceFolds(IRLFolds):
    """The source study's rule: experts-vs-novices reward, the midpoint of the training groups' mean rewards."""

    name = "reward difference"

    anchor = False

    def threshold(self, train, experts, novices, fitted, rng) -> tuple[float, str]:
        return _midpoint(fitted, train, experts, novices), "midpoint of the training groups' mean rewards"

    def final(self, train, experts, novices, lopo):
        fitted = self.fit(train, experts, novices)
        return fitted, _midpoint(fitted, train, experts, novices), "midpoint of the groups' mean rewards"


class StatisticsFolds:
    """Logistic regression on each player's mean documented features; log-odds score, threshold 0."""

    name = "statistics"

    def __init__(self, strokes: pd.DataFrame, players, *, resamples: int, random_state: int = 0):
        self.means, self.rows = mean_features(strokes, players)
        self.resamples = resamples
        self.random_state = random_state

    def _model(self, experts, novices):
        names = [*experts, *novices]
        model = make_pipeline(StandardScaler(), LogisticRegression(C=LOGISTIC_C, max_iter=5000))
        return model.fit(self.means.loc[names].to_numpy(), np.r_[np.ones(len(experts)), np.zeros(len(novices))])

    def fold(self, strokes, train, experts, novices, player, rng) -> FoldScore:
        return self.score_unknown(self._model(experts, novices), strokes, player, 0.0, "log-odds above 0", rng)

    def final(self, train, experts, novices, lopo):
        return self._model(experts, novices), 0.0, "log-odds above 0"

    def score_unknown(self, model, strokes, player, threshold, rule, rng) -> FoldScore:
        values, rallies = self.rows[player]
        score = float(model.decision_function(self.means.loc[[player]].to_numpy())[0])
        resampled = model.decision_function(rally_bootstrap_rows(values, rallies, self.resamples, rng))
        return FoldScore(score, resampled, threshold, rule, len(values))


def _scored(fitted, strokes, player, threshold, rule, resamples, rng) -> FoldScore:
    """Score ``player``'s strokes under ``fitted``; resample the mean by its rallies."""
    per_stroke = fitted.per_stroke(rallies_of(strokes, [player]), [player])
    if per_stroke.empty:
        return FoldScore(float("nan"), np.full(resamples, np.nan), threshold, rule, 0)
    rallies = rally_codes(strokes.loc[per_stroke.index])
    values = per_stroke.to_numpy()
    return FoldScore(float(values.mean()), rally_bootstrap(values, rallies, resamples, rng), threshold, rule,
                     len(values))


def _midpoint(fitted, train, experts, novices) -> float:
    """Give the midpoint of the training experts' and novices' mean per-player scores (in-sample)."""
    return float(np.mean(group_means(fitted, train, experts, novices)))



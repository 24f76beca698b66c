"""What a sampled alternative shot leads to: the estimated chances that it wins or fails.

An alternative shot (:mod:`pingpong_irl.irl.alternatives`) was never played, so its
``won`` and ``lost`` are estimated from the recorded strokes' own outcomes (in,
winner, failed) on their standardised (state, launch) inputs. Two learners
(``outcome_model`` of :class:`~pingpong_irl.irl.relative_entropy.RelativeEntropyIRL`):

* ``"knn"`` (default): k-NN regression of the two indicators
  (:class:`~sklearn.neighbors.KNeighborsRegressor`, the k of the continuation's);
* ``"boosting"``: one multi-class classifier of gradient-boosted trees
  (:class:`~sklearn.ensemble.HistGradientBoostingClassifier`, stopped early on a
  held-out tenth), whose class probabilities give ``won`` and ``lost``.

Why the trees, and why they are not the default. The k-NN distance weighs all 18
standardised inputs alike, but whether a shot fails or wins turns on a few of them and on
how they combine (speed against the hit height and the hitter's balance, direction
against where the receiver stands). Measured on the two far-sighted experts of
``simulator/paper.toml`` (seed 7) by swapping parts of the candidate sets in a
throwaway diagnostic (cosine to the true reward, H = 1, expert_1 / expert_2):

=============================================================  ==============
candidate sets                                                 cosine
=============================================================  ==============
the estimator's (uniform proposal, k-NN outcomes)              0.43 / 0.21
the planner's own candidates and outcome odds (an oracle)      0.84 / 0.83
the ballistic proposal with the planner's outcome odds         0.87 / 0.86
the uniform proposal with the planner's outcome odds           0.82 / 0.46
the planner's own candidates with k-NN outcomes                0.64 / 0.17
the uniform proposal with boosted outcomes                     0.68 / 0.62
=============================================================  ==============

So the outcome model, not the proposal's ranges, is what limits recovery there. At the
planner's candidates the k-NN predictions of ``lost`` varied within a state a quarter as
much as the planner's own odds (std 0.05 against 0.19; within-state correlation 0.41,
the trees' 0.54): the alternatives hardly differed in risk, and the fit read the experts'
caution as a dislike of fast balls (``smash`` −0.5 per std, ``won`` +0.16 where the truth
has +1.25). Cross-validated over rallies (5 folds, non-serve strokes of every player),
the trees' log-loss is the lower for both outcomes: winner 0.43 against 0.46, failed 0.30
against 0.38 (a constant: 0.53, 0.45). With the trees the experts' cosines rose from
0.21–0.70 to 0.62–0.76 at H = 1 and from 0.26–0.51 to 0.69–0.89 at H = 3 (scenario seeds
7, 8, 9), and the experts-against-naive fit's from 0.63 / 0.38 / 0.26 to 0.86 / 0.75 /
0.61 at H = 1 / 2 / 3 (seed 7). But the held-out likelihood then prefers H = 1 for both
experts (clearly: expert_1 −2.53 at H = 1 against −3.02 at H = 3 nats per shot), so the
demo's horizon study picks the true horizon for 3 of 7 players instead of 6: with the
trees the one-shot model explains the experts' shots better than the window model, whose
later strokes remain a k-NN regression. Two changes to the continuation left the experts
clearly at H = 1: regressing it over the returned strokes only and weighting it by the
estimated chance of a return (5 of 7: every naive player clearly H = 1), and taking the
expected window mean exactly, f·E[1/(1+N)] + E[L/(1+N)] (also with trees per column).
On the greedy attacker against a random feeder (``tests/test_irl_recovery.py``, seed 22)
the trees cost a little: uniform 0.91 → 0.86, ballistic 0.96 → 0.92; the toys are
unchanged. Use ``"boosting"`` to recover a reward at a known horizon, the default to
compare horizons.

Outcomes of too few strokes for the trees (fewer than :data:`BOOSTING_MIN_STROKES`, or
an outcome seen only once) fall back to the k-NN regression, as the fit's diagnostics say.
"""

from __future__ import annotations

import numpy as np
from sklearn.ensemble import HistGradientBoostingClassifier
from sklearn.neighbors import KNeighborsRegressor

from ..errors import FitError

OUTCOME_MODELS = ("knn", "boosting")
"""How an alternative's outcome is estimated: k-NN regression (default) or gradient-boosted trees."""
BOOSTING_MIN_STROKES = 100
"""Fewest strokes the outcome trees are fitted on (a tenth is held out to stop them); fewer: k-NN regression."""
BOOSTING_SETTINGS = {"learning_rate": 0.05, "max_iter": 500, "early_stopping": True, "validation_fraction": 0.1,
                     "n_iter_no_change": 10, "random_state": 0}
"""Settings of the outcome trees. Stopped by the held-out tenth's log-loss (50–75 rounds on the paper scenario;
without stopping, 200 rounds over-fitted the winners: log-loss 0.48). The held-out split has a fixed seed, so the
same strokes give the same outcome model in every fit and fits with different horizons compare shot by shot."""


def check_outcome_model(name: str) -> None:
    """Raise :class:`FitError` unless ``name`` is one of :data:`OUTCOME_MODELS`."""
    if name not in OUTCOME_MODELS:
        raise FitError(f"outcome_model: expected one of {', '.join(map(repr, OUTCOME_MODELS))}, got {name!r}.")


def fit_outcomes(inputs: np.ndarray, won: np.ndarray, lost: np.ndarray, model: str, k: int):
    """Give the fitted outcome model of strokes with ``inputs`` (m, ·) and outcomes, and which learner it is.

    The model's ``predict(inputs)`` gives (·, 2) estimated P(winner), P(failed).
    ``model`` "boosting" falls back to "knn" (k neighbours) when the strokes are too few
    for the trees (see the module docstring).
    """
    check_outcome_model(model)
    classes = np.where(won, 1, np.where(lost, 2, 0))
    counts = np.bincount(classes, minlength=3)
    seen = counts[counts > 0]
    if model == "boosting" and len(classes) >= BOOSTING_MIN_STROKES and len(seen) > 1 and seen.min() > 1:
        return BoostedOutcomes().fit(inputs, classes), "boosting"
    targets = np.column_stack([won, lost]).astype(float)
    return KNeighborsRegressor(n_neighbors=k, algorithm="brute").fit(inputs, targets), "knn"


class BoostedOutcomes:
    """P(winner) and P(failed) of strokes from their (state, launch) inputs: gradient-boosted trees.

    One multi-class model of the outcome (0 in, 1 winner, 2 failed), so the two
    probabilities never sum above 1; ``predict`` gives them as the (m, 2) columns the
    k-NN regression of the indicators gives (0 for an outcome never seen).
    """

    def fit(self, inputs: np.ndarray, classes: np.ndarray) -> BoostedOutcomes:
        """Fit the trees on (m, ·) inputs and their (m,) outcome classes; give self."""
        self._model = HistGradientBoostingClassifier(**BOOSTING_SETTINGS).fit(inputs, classes)
        known = list(self._model.classes_)
        self._columns = [known.index(c) if c in known else -1 for c in (1, 2)]
        return self

    @property
    def rounds(self) -> int:
        """Boosting rounds kept by early stopping."""
        return int(self._model.n_iter_)

    def predict(self, inputs: np.ndarray) -> np.ndarray:
        """Give the (m, 2) estimated P(winner), P(failed) of strokes with these inputs."""
        p = self._model.predict_proba(inputs)
        return np.column_stack([p[:, c] if c >= 0 else np.zeros(len(p)) for c in self._columns])

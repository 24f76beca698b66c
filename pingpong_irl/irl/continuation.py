"""What a shot's window holds after it: the player's own later shots, for horizons above 1.

The H-window of a shot averages its features with the player's next H − 1 shots in the
rally (:mod:`pingpong_irl.windows`). When the rally goes on after a shot (the receiver
returns it), those later shots are estimated by a regression over the fitted player's
own returned strokes on their (state, shot) inputs: A = E[1 / (1 + N)] and
B = E[S / (1 + N)], with S the summed features of the N later shots that exist. A shot's
expected window is then

    P(lost)·f_failed + P(won)·f_winner + P(returned)·(A·f_landed + B),

the exact expectation of the window mean given those regressions. Every candidate, the
observed shot included, is scored this way, so that the observed window's realised later
shots never stand out against regressed ones.

The regression (``model``): "quadratic", ridge regression on the standardised inputs, their
squares and pairwise products, the ridge penalty chosen by generalised cross-validation;
its cost is linear in the strokes it learns from and the shots it scores (a fixed number of
coefficients per query). "neighbours", the k-NN regression it replaced, compares every shot
with up to :data:`MAX_REFERENCE_STROKES` recorded strokes; it is kept as the reference the
benchmarks measure against (``docs/scale.md``: on the same tables the quadratic model
predicts held-out strokes' later windows better and recovers the reward as well).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from sklearn.neighbors import KNeighborsRegressor

from ..features import OUTCOME_CODES
from .shots import AimedShots, StrokeShots
from .states import StateScale

MAX_REFERENCE_STROKES = 4000
"""Most strokes the neighbour regression searches (a seeded subsample beyond), so its cost grows linearly."""
CONTINUATION_MODELS = ("quadratic", "neighbours")
RIDGE_PENALTIES = np.geomspace(1e-3, 1e5, 17)
"""Ridge penalties the quadratic model chooses from (on unit-variance terms), by generalised cross-validation."""
PREDICT_CHUNK = 32768
"""Shots scored per block by the quadratic model (bounds the memory of its terms)."""


def default_neighbors(m: int) -> int:
    """Give the default k of a k-NN regression over m strokes: √m, within [10, 100]."""
    return int(np.clip(round(np.sqrt(m)), 10, 100))


def later_targets(values: np.ndarray, members: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """Give (n, 1 + d) realised [1 / (1 + N), S / (1 + N)] of the strokes on ``rows`` (the regressions' targets)."""
    later = members[rows, 1:]
    present = later >= 0
    count = present.sum(axis=1)
    total = np.zeros((len(rows), values.shape[1]))
    for i in range(later.shape[1]):  # a loop over the horizon, not over strokes
        total[present[:, i]] += np.nan_to_num(values[later[present[:, i], i]])
    return np.hstack([(1.0 / (1.0 + count))[:, None], total / (1.0 + count)[:, None]])


@dataclass
class Continuation:
    """The regression of a shot's later window shots on its (state, shot) inputs (see the module docstring)."""

    k_neighbors: int | None = None
    random_state: int = 0
    model: str = "quadratic"

    def fit(self, shots: StrokeShots, values: np.ndarray, members: np.ndarray, rows: np.ndarray) -> Continuation:
        """Learn from the returned strokes on ``rows`` (features ``values``, windows ``members``); give self."""
        if self.model not in CONTINUATION_MODELS:
            raise ValueError(f"continuation: expected one of {', '.join(CONTINUATION_MODELS)}, got {self.model!r}.")
        rows = np.asarray(rows)
        rows = rows[shots.outcome[rows] == OUTCOME_CODES["in"]]
        self.n_features_ = values.shape[1]
        if self.model == "neighbours" and len(rows) > MAX_REFERENCE_STROKES:
            rows = np.sort(np.random.default_rng(self.random_state).choice(rows, MAX_REFERENCE_STROKES, replace=False))
        self.n_reference_ = len(rows)
        self.k_ = None
        if len(rows) == 0:
            self.model_ = None
            return self
        actions = shots.observed(rows).actions()[:, 0]
        self.action_scale_ = StateScale.of(actions, ("aim_x", "aim_y", "speed", "elevation"))
        targets = later_targets(values, members, rows)
        inputs = self._inputs(shots, rows, actions[:, None])
        if self.model == "neighbours":
            k = default_neighbors(len(rows)) if self.k_neighbors is None else int(self.k_neighbors)
            self.k_ = min(k, len(rows))
            self.model_ = KNeighborsRegressor(n_neighbors=self.k_).fit(inputs, targets)
        else:
            self.model_ = _Quadratic().fit(inputs, targets)
        return self

    def predict(self, shots: StrokeShots, rows: np.ndarray, candidates: AimedShots) -> tuple[np.ndarray, np.ndarray]:
        """Give A (n, k) and B (n, k, d) of candidate shots at the strokes on ``rows``."""
        n, k = candidates.aim_x.shape
        if self.model_ is None:  # no returned stroke: nothing comes after any shot
            return np.ones((n, k)), np.zeros((n, k, self.n_features_))
        actions = candidates.actions()
        if isinstance(self.model_, _Quadratic):
            z_action = self.action_scale_.transform(actions.reshape(n * k, -1)).reshape(n, k, -1)
            out = self.model_.predict_grouped(shots.states[rows], z_action)
        else:
            out = self.model_.predict(self._inputs(shots, rows, actions)).reshape(n, k, -1)
        return out[..., 0], out[..., 1:]

    def _inputs(self, shots: StrokeShots, rows: np.ndarray, actions: np.ndarray) -> np.ndarray:
        n, k, a = actions.shape
        z_action = self.action_scale_.transform(actions.reshape(n * k, a)).reshape(n, k, a)
        state = np.broadcast_to(shots.states[rows][:, None, :], (n, k, shots.states.shape[1]))
        return np.concatenate([state, z_action], axis=-1).reshape(n * k, -1)

    def describe(self) -> dict:
        if self.model == "neighbours":
            return {"continuation": "k-NN regression over the fitted players' own returned strokes",
                    "continuation_k_neighbors": self.k_, "continuation_strokes": self.n_reference_}
        return {"continuation": "quadratic ridge regression over the fitted players' own returned strokes",
                "continuation_penalty": None if self.model_ is None else self.model_.penalty_,
                "continuation_strokes": self.n_reference_}


class _Quadratic:
    """Ridge regression on the varying inputs, their squares and pairwise products (unit-variance terms)."""

    def fit(self, inputs: np.ndarray, targets: np.ndarray) -> _Quadratic:
        spread = inputs.std(axis=0)
        self.columns_ = np.flatnonzero(spread > 0)
        self.centre_, self.spread_ = inputs.mean(axis=0)[self.columns_], spread[self.columns_]
        p = len(self.columns_)
        self.pairs_ = np.triu_indices(p)
        terms = self._terms(inputs)
        self.term_mean_, term_std = terms.mean(axis=0), terms.std(axis=0)
        self.term_std_ = np.where(term_std > 0, term_std, 1.0)
        coef, intercept, self.penalty_ = ridge_gcv((terms - self.term_mean_) / self.term_std_, targets,
                                                   RIDGE_PENALTIES)
        self.coef_ = coef / self.term_std_[:, None]
        self.intercept_ = intercept - self.term_mean_ @ self.coef_
        return self

    def _terms(self, inputs: np.ndarray) -> np.ndarray:
        z = (inputs[:, self.columns_] - self.centre_) / self.spread_
        return np.hstack([z, z[:, self.pairs_[0]] * z[:, self.pairs_[1]]])

    def predict_grouped(self, state: np.ndarray, action: np.ndarray) -> np.ndarray:
        """Give (n, k, t) predictions at [state (n, s), action (n, k, a)]: the k shots of a stroke share its state.

        The same sums as :meth:`predict` regrouped: the state's own terms are summed once per stroke, and its
        products with the action fold into per-stroke coefficients of the action, so the cost per shot is that of
        the action's few terms, not of all the pairs.
        """
        n, k, _ = action.shape
        s, columns = state.shape[1], self.columns_
        of_state = columns < s
        ps, p = int(of_state.sum()), len(columns)
        first, second = self.pairs_
        linear, quadratic = self.coef_[:p], self.coef_[p:]
        ss, sa, aa = second < ps, (first < ps) & (second >= ps), first >= ps
        mixed = np.zeros((ps, p - ps, self.coef_.shape[1]))
        mixed[first[sa], second[sa] - ps] = quadratic[sa]
        out = np.empty((n, k, self.coef_.shape[1]))
        for start in range(0, n, max(PREDICT_CHUNK // max(k, 1), 1)):  # blocks of strokes, to bound the memory
            block = slice(start, start + max(PREDICT_CHUNK // max(k, 1), 1))
            zs = (state[block][:, columns[of_state]] - self.centre_[of_state]) / self.spread_[of_state]
            za = (action[block][..., columns[~of_state] - s] - self.centre_[~of_state]) / self.spread_[~of_state]
            base = self.intercept_ + zs @ linear[:ps] + (zs[:, first[ss]] * zs[:, second[ss]]) @ quadratic[ss]
            slope = linear[ps:] + np.einsum("ni,ijt->njt", zs, mixed)
            out[block] = (base[:, None, :] + za @ slope
                          + (za[..., first[aa] - ps] * za[..., second[aa] - ps]) @ quadratic[aa])
        return out

    def predict(self, inputs: np.ndarray) -> np.ndarray:
        out = np.empty((len(inputs), len(self.intercept_)))
        for start in range(0, len(inputs), PREDICT_CHUNK):  # blocks of shots, to bound the terms' memory
            block = slice(start, start + PREDICT_CHUNK)
            out[block] = self._terms(inputs[block]) @ self.coef_ + self.intercept_
        return out


def ridge_gcv(inputs: np.ndarray, targets: np.ndarray, penalties: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """Give (coef (q, t), intercept (t,), penalty) of ridge regression, the penalty chosen by leave-one-out error.

    The criterion of scikit-learn's ``RidgeCV`` (mean squared leave-one-out residual over strokes and targets,
    the intercept unpenalised) from one decomposition of the centred inputs shared by every penalty: per
    penalty the cost is that of a product with the singular vectors, not of a new solve.
    """
    mean_y = targets.mean(axis=0)
    centred = inputs - inputs.mean(axis=0)
    y = targets - mean_y
    if centred.shape[1] == 0:
        return np.zeros((0, targets.shape[1])), mean_y, float(penalties[0])
    squared, v = np.linalg.eigh(centred.T @ centred)  # the thin SVD from the (q, q) Gram matrix: cheaper
    kept = squared > squared.max() * 1e-12  # directions the strokes do not span carry nothing
    squared, v = squared[kept], v[:, kept]
    singular = np.sqrt(squared)
    u = (centred @ v) / singular
    projected = u.T @ y
    best, chosen = np.inf, float(penalties[0])
    for penalty in penalties:
        shrink = squared / (squared + penalty)
        leverage = 1.0 / len(y) + (u * u) @ shrink
        with np.errstate(divide="ignore", invalid="ignore"):
            error = float(np.mean(((y - u @ (shrink[:, None] * projected)) / (1.0 - leverage)[:, None]) ** 2))
        if error < best:
            best, chosen = error, float(penalty)
    coef = v @ ((singular / (squared + chosen))[:, None] * projected)
    return coef, mean_y - inputs.mean(axis=0) @ coef, chosen

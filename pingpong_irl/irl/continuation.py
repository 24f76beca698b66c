"""What a shot's window holds after it: the player's own later shots, for horizons above 1.

The H-window of a shot averages its features with the player's next H − 1 shots in the
rally (:mod:`pingpong_irl.windows`). When the rally goes on after a shot (the receiver
returns it), those later shots are estimated by a k-NN regression over the fitted player's
own returned strokes on their (state, shot) inputs: A = E[1 / (1 + N)] and
B = E[S / (1 + N)], with S the summed features of the N later shots that exist. A shot's
expected window is then

    P(lost)·f_failed + P(won)·f_winner + P(returned)·(A·f_landed + B),

the exact expectation of the window mean given those regressions. Every candidate, the
observed shot included, is scored this way, so that the observed window's realised later
shots never stand out against regressed ones.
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


def default_neighbors(m: int) -> int:
    """Give the default k of a k-NN regression over m strokes: √m, within [10, 100]."""
    return int(np.clip(round(np.sqrt(m)), 10, 100))


@dataclass
class Continuation:
    """The regression of a shot's later window shots on its (state, shot) inputs (see the module docstring)."""

    k_neighbors: int | None = None
    random_state: int = 0

    def fit(self, shots: StrokeShots, values: np.ndarray, members: np.ndarray, rows: np.ndarray) -> Continuation:
        """Learn from the returned strokes on ``rows`` (features ``values``, windows ``members``); give self."""
        rows = np.asarray(rows)
        rows = rows[shots.outcome[rows] == OUTCOME_CODES["in"]]
        self.n_features_ = values.shape[1]
        if len(rows) > MAX_REFERENCE_STROKES:
            rows = np.sort(np.random.default_rng(self.random_state).choice(rows, MAX_REFERENCE_STROKES, replace=False))
        self.n_reference_ = len(rows)
        if len(rows) == 0:
            self.model_ = None
            return self
        actions = shots.observed(rows).actions()[:, 0]
        self.action_scale_ = StateScale.of(actions, ("aim_x", "aim_y", "speed", "elevation"))
        later = members[rows, 1:]
        present = later >= 0
        count = present.sum(axis=1)
        total = np.zeros((len(rows), values.shape[1]))
        for i in range(later.shape[1]):  # a loop over the horizon, not over strokes
            total[present[:, i]] += np.nan_to_num(values[later[present[:, i], i]])
        targets = np.hstack([(1.0 / (1.0 + count))[:, None], total / (1.0 + count)[:, None]])
        k = default_neighbors(len(rows)) if self.k_neighbors is None else int(self.k_neighbors)
        self.k_ = min(k, len(rows))
        self.model_ = KNeighborsRegressor(n_neighbors=self.k_).fit(self._inputs(shots, rows, actions[:, None]),
                                                                   targets)
        return self

    def predict(self, shots: StrokeShots, rows: np.ndarray, candidates: AimedShots) -> tuple[np.ndarray, np.ndarray]:
        """Give A (n, k) and B (n, k, d) of candidate shots at the strokes on ``rows``."""
        n, k = candidates.aim_x.shape
        if self.model_ is None:  # no returned stroke: nothing comes after any shot
            return np.ones((n, k)), np.zeros((n, k, self.n_features_))
        out = self.model_.predict(self._inputs(shots, rows, candidates.actions())).reshape(n, k, -1)
        return out[..., 0], out[..., 1:]

    def _inputs(self, shots: StrokeShots, rows: np.ndarray, actions: np.ndarray) -> np.ndarray:
        n, k, a = actions.shape
        z_action = self.action_scale_.transform(actions.reshape(n * k, a)).reshape(n, k, a)
        state = np.broadcast_to(shots.states[rows][:, None, :], (n, k, shots.states.shape[1]))
        return np.concatenate([state, z_action], axis=-1).reshape(n * k, -1)

    def describe(self) -> dict:
        return {"continuation": "k-NN regression over the fitted players' own returned strokes",
                "continuation_k_neighbors": getattr(self, "k_", None), "continuation_strokes": self.n_reference_}

"""One call from a stroke table to a reward report: what ``pingpong-irl infer`` runs.

:func:`infer` fits the chosen method on the experts against the baseline, optionally
once more per expert, and gives the JSON-ready dictionary of :meth:`IRLResult.to_dict`
(with a ``players`` mapping when ``per_player``).
"""

from __future__ import annotations

from collections.abc import Callable

import pandas as pd
from sklearn.base import clone

from ..parameters import make_from
from .base import IRLEstimator
from .data import player_list, resolve_players
from .max_margin import MaxMarginGameIRL, MaxMarginStateIRL
from .relative_entropy import RelativeEntropyIRL

METHODS: dict[str, type[IRLEstimator]] = {"mmg": MaxMarginGameIRL, "mms": MaxMarginStateIRL,
                                          "re": RelativeEntropyIRL}
"""The estimators by their command-line names."""


def make_estimator(method: str, **params) -> IRLEstimator:
    """Give an unfitted estimator for ``method`` ('mmg', 'mms' or 're') with ``params``."""
    return make_from(METHODS, method, params)


def infer(strokes: pd.DataFrame, method: str, experts, baseline=None, *, per_player: bool = False,
          progress: Callable | None = None, **params) -> dict:
    """Fit ``method`` on ``experts`` against ``baseline`` (default: every other player); give the result dict.

    ``params`` go to the estimator (``horizon``, ``alternatives``, ``bootstrap``, ...).
    With ``per_player`` each expert is also fitted alone against the same baseline, under
    ``players``. ``progress`` wraps the list of fits (e.g. a progress bar).
    """
    estimator = make_estimator(method, **params)
    experts = player_list(experts, "experts")
    needs = method != "re" or params.get("alternatives", "sampled") == "players"
    experts, baseline = resolve_players(strokes, experts, baseline, needs_baseline=needs)
    groups = [experts] + ([(p,) for p in experts] if per_player else [])
    results = []
    for group in (progress(groups) if progress else groups):
        results.append(clone(estimator).fit(strokes, list(group), list(baseline)).result_.to_dict())
    payload = results[0]
    if per_player:
        payload["players"] = {group[0]: result for group, result in zip(groups[1:], results[1:], strict=True)}
    return payload

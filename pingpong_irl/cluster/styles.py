"""One call from a stroke table to a style clustering: what ``pingpong-irl cluster`` runs."""

from __future__ import annotations

import pandas as pd

from ..errors import FitError
from ..irl import candidate_sets
from ..parameters import check_parameters, make_from
from .dpgmm import DPGMMClustering
from .dpm_irl import DPMIRL
from .em import EMIRL
from .result import ClusterResult

METHODS = {"dpgmm": DPGMMClustering, "dpm-irl": DPMIRL, "em": EMIRL}
"""The clustering methods by their command-line names."""


def make_clusterer(method: str, **params):
    """Give an unfitted clusterer for ``method`` ('dpgmm', 'dpm-irl' or 'em') with ``params``."""
    return make_from(METHODS, method, params)


def cluster_styles(strokes: pd.DataFrame, method: str = "dpm-irl", players=None, baseline=None, horizon: int = 1, *,
                   features=None, n_alternatives: int = 32, random_state=None, **params) -> ClusterResult:
    """Cluster ``players`` (default: every hitter not in ``baseline``) by style; give the result.

    The candidate sets are built once for all of them (:func:`pingpong_irl.irl.candidate_sets`,
    the ``baseline`` players' strokes in the shared regression); ``params`` go to the method.
    """
    clusterer = make_clusterer(method, random_state=random_state, **params)
    check_parameters(clusterer)  # before the candidate sets, the long part
    hitters = list(pd.unique(strokes["hitter"].astype(str)))
    baseline_ids = [] if baseline is None else _ids(baseline)
    chosen = [p for p in hitters if p not in baseline_ids] if players is None else _ids(players)
    for where, ids in (("baseline", baseline_ids), ("players", chosen)):
        unknown = [p for p in ids if p not in hitters]
        if unknown:
            text = (f"player '{unknown[0]}' hits no stroke in the stroke table; expected some of "
                    f"{', '.join(sorted(hitters))}.")
            raise FitError(f"{where}: {text}", cli=f"--{where}: {text}")
    both = sorted(set(baseline_ids) & set(chosen))
    if both:
        text = f"player '{both[0]}' is in both; expected disjoint lists."
        raise FitError(f"players, baseline: {text}", cli=f"--players, --baseline: {text}")
    if len(chosen) < 2:
        raise FitError(f"players: {len(chosen)} player(s) to cluster; expected at least two who hit in the table.")
    sets = candidate_sets(strokes, chosen, horizon, baseline=baseline_ids, features=features,
                          n_alternatives=n_alternatives, random_state=random_state)
    result = clusterer.fit(sets, chosen).result_
    diagnostics = {**result.diagnostics, "candidate_sets": {k: v for k, v in sets.diagnostics.items()
                                                            if k != "alternatives"}}
    return ClusterResult(result.method, result.labels, result.coassignment, result.k_posterior, result.weights,
                         diagnostics, {**result.settings, "horizon": int(horizon)}, result.membership)


def _ids(ids) -> list[str]:
    if isinstance(ids, str):
        return [p for p in (s.strip() for s in ids.split(",")) if p]
    return [str(p) for p in ids]

"""Reported reward weights: cells centred, raw and per-std units, and the cosine that measures recovery."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd

from ..features import CELL_FEATURES
from .scaling import FeatureScale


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

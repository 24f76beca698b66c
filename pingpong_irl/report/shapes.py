"""Reading the result dictionaries the fits and studies write, as the figures and words need them.

The report takes results as the plain data the commands write as JSON (an IRL fit's
``IRLResult.to_dict()``, the horizon, classify and cluster studies' dictionaries), so a
saved JSON file and a result in memory are drawn the same way. Each reader checks the
fields it needs and raises :class:`~pingpong_irl.errors.ReportError` naming the missing one.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import pandas as pd

from ..errors import ReportError
from ..features import CELL_FEATURES, FEATURE_NAMES

CLEAR, UNCERTAIN, NO_INTERVAL = "clear", "uncertain", "no interval"
"""How sure a weight is: its interval excludes 0, covers 0, or was not computed."""


def weight_frame(fit: Mapping[str, Any], where: str = "fit") -> pd.DataFrame:
    """Give a fit's weights as a table: one row per feature, ``per_std``, ``raw``, ``low``, ``high``, ``status``.

    Rows follow the documented feature order (unknown names after it); ``low``/``high``
    are the interval of ``per_std`` (NaN without one) and ``status`` is :data:`CLEAR`,
    :data:`UNCERTAIN` or :data:`NO_INTERVAL`.
    """
    weights = _field(fit, "weights", where)
    if not isinstance(weights, Mapping) or not weights:
        raise ReportError(f"{where}: field 'weights' holds no features; expected a mapping of feature to weight.")
    rows = {}
    for name, entry in weights.items():
        if not isinstance(entry, Mapping) or "per_std" not in entry:
            raise ReportError(f"{where}: weight '{name}' has no 'per_std'; expected {{per_std, raw, ci}}.")
        ci = entry.get("ci")
        low, high = (np.nan, np.nan) if ci is None else (_number(ci[0]), _number(ci[1]))
        rows[name] = {"per_std": _number(entry["per_std"]), "raw": _number(entry.get("raw")),
                      "low": low, "high": high}
    frame = pd.DataFrame.from_dict(rows, orient="index")
    order = [n for n in FEATURE_NAMES if n in frame.index] + [n for n in frame.index if n not in FEATURE_NAMES]
    frame = frame.loc[order]
    frame["status"] = interval_status(frame["low"].to_numpy(), frame["high"].to_numpy())
    frame.index.name = "feature"
    return frame


def interval_status(low: np.ndarray, high: np.ndarray) -> np.ndarray:
    """Give CLEAR where [low, high] excludes 0, UNCERTAIN where it covers 0, else NO_INTERVAL (see above)."""
    low, high = np.asarray(low, dtype=float), np.asarray(high, dtype=float)
    known = np.isfinite(low) & np.isfinite(high)
    excludes = known & ((low > 0) | (high < 0))
    return np.where(~known, NO_INTERVAL, np.where(excludes, CLEAR, UNCERTAIN))


def cell_grid(fit: Mapping[str, Any], where: str = "fit") -> tuple[np.ndarray, np.ndarray] | None:
    """Give the nine cell weights in raw units as a 3 × 3 array (depth short→long × side fh→bh) and their status.

    None when the fit holds no cell weights. A cell the fit left out (constant in its
    data) is NaN with status :data:`NO_INTERVAL`.
    """
    frame = weight_frame(fit, where)
    if not any(c in frame.index for c in CELL_FEATURES):
        return None
    cells = frame.reindex(list(CELL_FEATURES))
    values = cells["raw"].to_numpy(dtype=float).reshape(3, 3)
    status = np.where(cells["per_std"].isna().to_numpy(), NO_INTERVAL, cells["status"].fillna(NO_INTERVAL))
    return values, status.reshape(3, 3)


def horizon_blocks(result: Mapping[str, Any], where: str = "horizons") -> dict[str, dict]:
    """Give the horizon study's blocks by feature-set name (a single block is named ``all features``)."""
    if not isinstance(result, Mapping):
        raise ReportError(f"{where}: expected a mapping, got {type(result).__name__}.")
    blocks = {"all features": result} if "by_horizon" in result else dict(result)
    if not blocks:
        raise ReportError(f"{where}: holds no results; expected 'by_horizon' or feature-set blocks.")
    out = {}
    for name, block in blocks.items():
        rows = _field(block, "by_horizon", f"{where}[{name}]")
        frame = pd.DataFrame([{"horizon": int(_field(r, "horizon", f"{where}[{name}].by_horizon")),
                               "loglik": _number(r.get("heldout_loglik")),
                               "loglik_low": _number((r.get("heldout_loglik_ci") or [None, None])[0]),
                               "loglik_high": _number((r.get("heldout_loglik_ci") or [None, None])[1]),
                               "reward_difference": _number(r.get("reward_difference")),
                               "auc": _number(r.get("auc"))} for r in rows])
        if frame.empty:
            raise ReportError(f"{where}[{name}]: 'by_horizon' is empty; expected one row per horizon.")
        out[str(name)] = {"frame": frame.sort_values("horizon").reset_index(drop=True),
                          "best_horizon": block.get("best_horizon"), "diagnostics": block.get("diagnostics", {})}
    return out


def skill_frame(result: Mapping[str, Any], where: str = "classify") -> pd.DataFrame:
    """Give the skill study's players as a table: ``label``, ``score``, ``low``, ``high``, ``predicted``."""
    players = _field(result, "players", where)
    rows = {}
    for player, entry in players.items():
        ci = entry.get("score_ci") or [None, None]
        rows[str(player)] = {"label": str(_field(entry, "label", f"{where}.players[{player}]")),
                             "score": _number(_field(entry, "score", f"{where}.players[{player}]")),
                             "low": _number(ci[0]), "high": _number(ci[1]),
                             "predicted": None if entry.get("predicted") is None else str(entry["predicted"])}
    frame = pd.DataFrame.from_dict(rows, orient="index", columns=["label", "score", "low", "high", "predicted"])
    frame.index.name = "player"
    return frame


def cluster_parts(result: Mapping[str, Any], where: str = "cluster") -> dict[str, Any]:
    """Give the clustering's assignments, its co-assignment matrix (players ordered by MAP cluster) and k posterior."""
    assignments = {str(p): str(c) for p, c in _field(result, "assignments", where).items()}
    co = result.get("coassignment")
    order = sorted(assignments, key=lambda p: (_natural(assignments[p]), _natural(p)))
    matrix = None
    if co is not None:
        players = [str(p) for p in _field(co, "players", f"{where}.coassignment")]
        values = np.asarray(_field(co, "matrix", f"{where}.coassignment"), dtype=float)
        if values.shape != (len(players), len(players)):
            raise ReportError(f"{where}.coassignment: 'matrix' is {values.shape}; expected "
                              f"{len(players)} × {len(players)} for its players.")
        missing = [p for p in order if p not in players]
        if missing:
            raise ReportError(f"{where}.coassignment: player '{missing[0]}' of 'assignments' is missing; "
                              f"expected every assigned player.")
        index = [players.index(p) for p in order]
        matrix = values[np.ix_(index, index)]
    posterior = {int(k): float(v) for k, v in (result.get("k_posterior") or {}).items()}
    return {"assignments": assignments, "order": order, "matrix": matrix, "k_posterior": posterior,
            "clusters": dict(result.get("clusters") or {})}


# --- helpers -------------------------------------------------------------------------

def _field(mapping: Any, name: str, where: str) -> Any:
    if not isinstance(mapping, Mapping) or name not in mapping:
        raise ReportError(f"{where}: field '{name}' is missing; expected it in the result.")
    return mapping[name]


def _number(value: Any) -> float:
    """Give ``value`` as a float, NaN for None (JSON null)."""
    return float("nan") if value is None else float(value)


def _natural(text: str) -> tuple:
    """Sort key that puts '2' before '10' (cluster labels and player ids)."""
    import re

    return tuple(int(part) if part.isdigit() else part for part in re.split(r"(\d+)", str(text)))

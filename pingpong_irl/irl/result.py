"""The result of a fit: what was estimated, with which settings, and the optimiser's diagnostics."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from ..features import CELL_FEATURES

REFERENCE = {
    "cells": "each table cell relative to the average of the nine cells",
    "lost": "a failed ball relative to one that lands in an average cell",
    "won": "a winner relative to a returned ball that lands in the same place",
    "others": "per standard deviation of the feature over the fitted strokes (raw: per unit)",
}
"""What a reported weight is measured against (the cells and ``lost`` sum to 1 on every shot, so they need one)."""


@dataclass(frozen=True)
class IRLResult:
    """What a fit estimated, with which settings, and the optimiser's diagnostics."""

    method: str
    horizon: int
    experts: tuple[str, ...]
    baseline: tuple[str, ...]
    weights: pd.Series
    """Per standard deviation of each feature (cells centred)."""
    raw_weights: pd.Series
    """In the features' own units: ``weights / std``."""
    feature_scale: pd.DataFrame
    ci: pd.DataFrame | None
    """Bootstrap interval of ``weights`` (columns ``low``, ``high``), or None without bootstrap."""
    diagnostics: Mapping[str, Any] = field(default_factory=dict)
    settings: Mapping[str, Any] = field(default_factory=dict)

    def uncertain(self) -> pd.Series:
        """Give, per feature, whether its interval covers 0 (always False without bootstrap intervals)."""
        if self.ci is None:
            return pd.Series(False, index=self.weights.index, name="uncertain")
        covers = (self.ci["low"] <= 0) & (self.ci["high"] >= 0)
        return covers.reindex(self.weights.index, fill_value=False).rename("uncertain")

    def reference(self) -> dict[str, str]:
        """Give what each kind of fitted weight is measured against (:data:`REFERENCE`, for the fitted features)."""
        names = set(self.weights.index)
        out = {}
        if names & set(CELL_FEATURES):
            out["cells"] = REFERENCE["cells"] if set(CELL_FEATURES) <= names else \
                "each fitted table cell relative to the cells left out"
        for name in ("lost", "won"):
            if name in names:
                out[name] = REFERENCE[name] if name == "won" or set(CELL_FEATURES) <= names else \
                    "a failed ball relative to one that lands in a cell left out"
        out["others"] = REFERENCE["others"]
        return out

    def to_frame(self) -> pd.DataFrame:
        """Give one row per feature: ``per_std``, ``raw``, ``ci_low``, ``ci_high``, ``uncertain``."""
        frame = pd.DataFrame({"per_std": self.weights, "raw": self.raw_weights})
        frame["ci_low"] = self.ci["low"] if self.ci is not None else np.nan
        frame["ci_high"] = self.ci["high"] if self.ci is not None else np.nan
        frame["uncertain"] = self.uncertain()
        frame.index.name = "feature"
        return frame

    def to_dict(self) -> dict:
        """Give the result as plain data: the JSON that ``pingpong-irl infer`` writes."""
        weights = {}
        uncertain = self.uncertain()
        for name in self.weights.index:
            ci = None if self.ci is None else [float(self.ci.at[name, "low"]), float(self.ci.at[name, "high"])]
            weights[name] = {"per_std": float(self.weights[name]), "raw": float(self.raw_weights[name]), "ci": ci,
                             "uncertain": bool(uncertain[name])}
        scale = {name: {"mean": float(row["mean"]), "std": float(row["std"])}
                 for name, row in self.feature_scale.iterrows()}
        settings = {k: v if isinstance(v, (int, float, str, bool, list, tuple, type(None))) else repr(v)
                    for k, v in self.settings.items()}
        return {"method": self.method, "horizon": self.horizon, "experts": list(self.experts),
                "baseline": list(self.baseline), "weights": weights, "reference": self.reference(),
                "feature_scale": scale,
                "diagnostics": dict(self.diagnostics), "settings": settings}

    def summary(self) -> str:
        """Give a table a person can read: the weights, their intervals and the diagnostics."""
        d = self.diagnostics
        lines = [f"{self.method.upper()} ({d.get('variant', '')}), horizon {self.horizon}".replace(" ()", ""),
                 f"experts: {', '.join(self.experts) or '-'}; baseline: {', '.join(self.baseline) or '-'}",
                 f"windows: {d.get('n_windows')} expert, {d.get('n_baseline')} baseline; "
                 f"solver {d.get('solver')} ({d.get('status')}), {d.get('iterations')} iterations, "
                 f"objective {_fmt(d.get('objective'))}, {_fmt(d.get('time_s'))} s"]
        if d.get("converged") is False:
            lines.append("NOT CONVERGED: the solver stopped before its optimum, so the weights may be off")
        if d.get("ess") is not None:
            lines.append(f"effective sample size {_fmt(d['ess'])}; gradient norm {_fmt(d.get('gradient_norm'))}")
        frame = self.to_frame()
        frame["uncertain"] = np.where(frame["uncertain"], "?", "")
        lines.append(frame.to_string(float_format=lambda v: f"{v: .4f}"))
        lines += [f"{kind}: {meaning}" for kind, meaning in self.reference().items()]
        if self.ci is not None:
            lines.append("?: the interval covers 0, so the data cannot tell the sign")
        elif not d.get("bootstrap"):
            lines.append("no intervals (bootstrap 0): how sure each weight is is not known")
        lines += [f"warning: {w}" for w in d.get("warnings", [])]
        return "\n".join(lines)


def _fmt(value) -> str:
    if value is None:
        return "-"
    return f"{value:.4g}" if isinstance(value, (float, np.floating)) else str(value)

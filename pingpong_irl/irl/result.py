"""The result of a fit: what was estimated, with which settings, and the optimiser's diagnostics."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd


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

    def to_frame(self) -> pd.DataFrame:
        """Give one row per feature: ``per_std``, ``raw``, ``ci_low``, ``ci_high``."""
        frame = pd.DataFrame({"per_std": self.weights, "raw": self.raw_weights})
        frame["ci_low"] = self.ci["low"] if self.ci is not None else np.nan
        frame["ci_high"] = self.ci["high"] if self.ci is not None else np.nan
        frame.index.name = "feature"
        return frame

    def to_dict(self) -> dict:
        """Give the result as plain data: the JSON that ``pingpong-irl infer`` writes."""
        weights = {}
        for name in self.weights.index:
            ci = None if self.ci is None else [float(self.ci.at[name, "low"]), float(self.ci.at[name, "high"])]
            weights[name] = {"per_std": float(self.weights[name]), "raw": float(self.raw_weights[name]), "ci": ci}
        scale = {name: {"mean": float(row["mean"]), "std": float(row["std"])}
                 for name, row in self.feature_scale.iterrows()}
        settings = {k: v if isinstance(v, (int, float, str, bool, list, tuple, type(None))) else repr(v)
                    for k, v in self.settings.items()}
        return {"method": self.method, "horizon": self.horizon, "experts": list(self.experts),
                "baseline": list(self.baseline), "weights": weights, "feature_scale": scale,
                "diagnostics": dict(self.diagnostics), "settings": settings}

    def summary(self) -> str:
        """Give a table a person can read: the weights, their intervals and the diagnostics."""
        d = self.diagnostics
        lines = [f"{self.method.upper()} ({d.get('variant', '')}), horizon {self.horizon}".replace(" ()", ""),
                 f"experts: {', '.join(self.experts) or '-'}; baseline: {', '.join(self.baseline) or '-'}",
                 f"windows: {d.get('n_windows')} expert, {d.get('n_baseline')} baseline; "
                 f"solver {d.get('solver')} ({d.get('status')}), {d.get('iterations')} iterations, "
                 f"objective {_fmt(d.get('objective'))}, {_fmt(d.get('time_s'))} s"]
        if d.get("ess") is not None:
            lines.append(f"effective sample size {_fmt(d['ess'])}; gradient norm {_fmt(d.get('gradient_norm'))}")
        lines.append(self.to_frame().to_string(float_format=lambda v: f"{v: .4f}"))
        lines += [f"warning: {w}" for w in d.get("warnings", [])]
        return "\n".join(lines)


def _fmt(value) -> str:
    if value is None:
        return "-"
    return f"{value:.4g}" if isinstance(value, (float, np.floating)) else str(value)

"""pingpong-irl: what table-tennis players try to achieve, inferred from their strokes.

The public API is re-exported here; see the README for a tour.
"""

from ._version import __version__
from .errors import (
    FeatureError,
    FitError,
    FitWarning,
    LoaderError,
    OutputError,
    PingPongIRLError,
    ReportError,
    ScenarioError,
    StrokeTableError,
)
from .features import (
    CELL_FEATURES,
    FEATURE_NAMES,
    FEATURES,
    FeatureInfo,
    StrokeFeatures,
    compute_features,
    feature_table,
)
from .rallies import credit_forced_errors
from .strokes import (
    OPTIONAL_COLUMNS,
    OUTCOMES,
    REQUIRED_COLUMNS,
    read_metadata,
    read_strokes,
    validate_strokes,
    write_strokes,
)
from .table import half_turn, to_hitter_frame

# The estimators, loaders and simulator are imported when first used (PEP 562), so that
# `import pingpong_irl` stays light (simulation workers start without scikit-learn or cvxpy).
_LAZY = {
    **{name: ".irl" for name in ("IRLResult", "MaxMarginGameIRL", "MaxMarginStateIRL", "RelativeEntropyIRL",
                                 "reward_cosine", "stroke_states")},
    **{name: ".windows" for name in ("window_means", "window_members", "window_table")},
    **{name: ".loaders" for name in ("LoadReport", "LoadResult", "fetch_lyon", "fetch_openttgames", "fetch_palsim",
                                     "fetch_sony_ace", "fetch_tt3d", "load", "load_lyon", "load_openttgames",
                                     "load_palsim", "load_sony_ace", "load_tt3d")},
    **{name: ".sim" for name in ("PlayerProfile", "Scenario", "SimulationResult", "load_scenario",
                                 "parse_scenario", "simulate")},
    "cluster_styles": ".cluster",
    "compare_horizons": ".studies.horizons",
    "classify_skill": ".studies.skill",
}


def __getattr__(name: str):
    """Import a public name of a heavier sub-package on first use."""
    if name in _LAZY:
        from importlib import import_module

        value = getattr(import_module(_LAZY[name], __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'pingpong_irl' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))

__all__ = [
    "__version__",
    "PingPongIRLError", "StrokeTableError", "FeatureError", "ScenarioError", "LoaderError",
    "FitError", "OutputError", "ReportError",
    "REQUIRED_COLUMNS", "OPTIONAL_COLUMNS", "OUTCOMES",
    "validate_strokes", "read_strokes", "write_strokes", "read_metadata", "credit_forced_errors",
    "FEATURES", "FEATURE_NAMES", "CELL_FEATURES", "FeatureInfo", "StrokeFeatures",
    "compute_features", "feature_table",
    "window_members", "window_means", "window_table",
    "MaxMarginGameIRL", "MaxMarginStateIRL", "RelativeEntropyIRL", "IRLResult", "FitWarning",
    "reward_cosine", "stroke_states",
    "half_turn", "to_hitter_frame",
    "PlayerProfile", "Scenario", "SimulationResult", "load_scenario", "parse_scenario", "simulate",
    "compare_horizons", "classify_skill", "cluster_styles",
    "load", "LoadReport", "LoadResult", "load_sony_ace", "load_lyon", "load_tt3d", "load_palsim",
    "load_openttgames", "fetch_sony_ace", "fetch_lyon", "fetch_tt3d", "fetch_palsim", "fetch_openttgames",
]

"""Model-free inverse reinforcement learning: states and the estimators.

:class:`MaxMarginGameIRL` (MMG), :class:`MaxMarginStateIRL` (MMS) and
:class:`RelativeEntropyIRL` (RE) learn a reward linear in the documented features from
a stroke table; :func:`reward_cosine` measures how close a learned reward is to a known one;
:func:`candidate_sets` gives RE's per-stroke candidate sets of several players under one scale.
The horizon windows they average over live in :mod:`pingpong_irl.windows` and are
re-exported here.
"""

from ..errors import FitWarning
from ..windows import check_horizon, rally_offset_rows, window_means, window_members, window_table
from .candidates import CandidateSets, candidate_sets
from .infer import infer, make_estimator
from .max_margin import MaxMarginGameIRL, MaxMarginStateIRL
from .relative_entropy import RelativeEntropyIRL, hoeffding_epsilon
from .result import IRLResult
from .sampler import ShotSampler
from .scaling import FeatureScale
from .states import STATE_COLUMNS, StrokeStates, stroke_states
from .weights import centre_cells, reward_cosine

__all__ = [
    "MaxMarginGameIRL", "MaxMarginStateIRL", "RelativeEntropyIRL", "IRLResult", "FitWarning",
    "infer", "make_estimator",
    "CandidateSets", "candidate_sets",
    "FeatureScale", "reward_cosine", "centre_cells", "hoeffding_epsilon",
    "ShotSampler",
    "STATE_COLUMNS", "StrokeStates", "stroke_states",
    "check_horizon", "rally_offset_rows", "window_means", "window_members", "window_table",
]

"""Model-free inverse reinforcement learning: horizon windows, states and the estimators.

:class:`MaxMarginGameIRL` (MMG), :class:`MaxMarginStateIRL` (MMS) and
:class:`RelativeEntropyIRL` (RE) learn a reward linear in the documented features from
a stroke table; :func:`reward_cosine` measures how close a learned reward is to a known one;
:func:`candidate_sets` gives RE's per-stroke candidate sets of several players under one scale.
"""

from .alternatives import PROPOSAL_PERCENTILES, ActionProposal
from ..errors import FitWarning
from .base import FeatureScale, IRLResult, centre_cells, reward_cosine
from .candidates import CandidateSets, candidate_sets
from .infer import infer, make_estimator
from .max_margin import MaxMarginGameIRL, MaxMarginStateIRL
from .relative_entropy import RelativeEntropyIRL, hoeffding_epsilon
from .states import STATE_COLUMNS, StrokeStates, stroke_states
from .windows import check_horizon, rally_neighbours, window_means, window_members, window_table

__all__ = [
    "MaxMarginGameIRL", "MaxMarginStateIRL", "RelativeEntropyIRL", "IRLResult", "FitWarning",
    "infer", "make_estimator",
    "CandidateSets", "candidate_sets",
    "FeatureScale", "reward_cosine", "centre_cells", "hoeffding_epsilon",
    "ActionProposal", "PROPOSAL_PERCENTILES",
    "STATE_COLUMNS", "StrokeStates", "stroke_states",
    "check_horizon", "rally_neighbours", "window_means", "window_members", "window_table",
]

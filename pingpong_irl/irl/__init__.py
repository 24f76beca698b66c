"""Model-free inverse reinforcement learning: horizon windows and the estimators."""

from .windows import check_horizon, window_means, window_members, window_table

__all__ = ["check_horizon", "window_means", "window_members", "window_table"]

"""Helpers shared by the tests, the benchmarks and users who test their own code.

:func:`synthetic_strokes` makes a large valid stroke table fast; :func:`boltzmann_toy` a
stroke table whose expert chooses by a known reward (for IRL recovery checks); the Hypothesis
strategies live in :mod:`pingpong_irl.testing.strategies` (which needs ``hypothesis``).
"""

from .synthetic import synthetic_strokes
from .toy import TOY_FEATURES, TOY_WEIGHTS, BoltzmannToy, boltzmann_toy

__all__ = ["synthetic_strokes", "boltzmann_toy", "BoltzmannToy", "TOY_FEATURES", "TOY_WEIGHTS"]

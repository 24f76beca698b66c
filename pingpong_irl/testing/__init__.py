"""Helpers shared by the tests, the benchmarks and users who test their own code.

:func:`synthetic_strokes` makes a large valid stroke table fast; the Hypothesis
strategies live in :mod:`pingpong_irl.testing.strategies` (which needs ``hypothesis``).
"""

from .synthetic import synthetic_strokes

__all__ = ["synthetic_strokes"]

"""Helpers shared by the tests, the benchmarks and users who test their own code.

:func:`synthetic_strokes` makes a large valid stroke table fast; :func:`boltzmann_toy` a
stroke table whose expert chooses by a known reward (for IRL recovery checks); the Hypothesis
strategies live in :mod:`pingpong_irl.testing.strategies` (which needs ``hypothesis``).
:func:`synthetic_tracks` makes ball tracks with known strokes, :func:`degrade_tracks`
samples any dense track like a camera, and :func:`score_detection` scores a hit and
bounce detector against the truth (:mod:`pingpong_irl.testing.tracks`).
"""

from .synthetic import synthetic_strokes
from .toy import TOY_FEATURES, TOY_WEIGHTS, BoltzmannToy, boltzmann_toy
from .tracks import degrade_tracks, score_detection, synthetic_tracks

__all__ = ["synthetic_strokes", "synthetic_tracks", "degrade_tracks", "score_detection",
           "boltzmann_toy", "BoltzmannToy", "TOY_FEATURES", "TOY_WEIGHTS"]

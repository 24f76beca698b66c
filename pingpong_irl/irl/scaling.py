"""Standardising features: the per-feature scale of the data a fit works on.

Estimators standardise window features on the data they are fitted on
(:class:`FeatureScale`: mean and std per feature, moments pooled over parts so that large
window sets are not stacked), leave out features that do not vary, and report weights
both per standard deviation and in raw units.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
import pandas as pd

CONSTANT_TOLERANCE = 1e-9
"""A feature whose std is at most this (relative to max(1, |mean|)) counts as constant."""


@dataclass(frozen=True)
class FeatureScale:
    """Per-feature mean and std of the data a fit was standardised on.

    ``transform`` gives (f − mean)/std, or f/std when ``centred`` is False (the game
    values of MMG, sums over a rally, keep their origin). With ``std`` = 1 and
    ``mean`` = 0 it is the identity (``standardise=False``).
    """

    names: tuple[str, ...]
    mean: np.ndarray
    std: np.ndarray
    centred: bool = True

    @classmethod
    def of(cls, parts, names: Iterable[str], *, centred: bool = True) -> FeatureScale:
        """Give the scale of the rows of ``parts`` together (arrays whose last axis is the features).

        The parts are not stacked: each part's moments are pooled, so large window sets
        are not copied.
        """
        names = tuple(names)
        parts = [parts] if isinstance(parts, np.ndarray) else list(parts)
        moments = [column_moments(p) for p in parts]
        total = sum(n for n, _, _ in moments)
        if total == 0:
            return cls(names, np.zeros(len(names)), np.ones(len(names)), centred)
        mean = sum(n * m for n, m, _ in moments) / total
        var = sum(n * (v + (m - mean) ** 2) for n, m, v in moments) / total
        return cls(names, mean, np.sqrt(var), centred)

    @classmethod
    def identity(cls, names: Iterable[str], centred: bool = True) -> FeatureScale:
        """Give the scale that leaves features as they are (``standardise=False``)."""
        names = tuple(names)
        return cls(names, np.zeros(len(names)), np.ones(len(names)), centred)

    def constant(self) -> list[str]:
        """Give the features that do not vary in the data."""
        return [n for n, m, s in zip(self.names, self.mean, self.std, strict=True)
                if not s > CONSTANT_TOLERANCE * max(1.0, abs(m))]

    def select(self, names: Iterable[str]) -> FeatureScale:
        """Give the scale of a subset of the features."""
        index = [self.names.index(n) for n in names]
        return FeatureScale(tuple(self.names[i] for i in index), self.mean[index], self.std[index], self.centred)

    def transform(self, values: np.ndarray) -> np.ndarray:
        """Give standardised ``values`` (any shape ending in the feature axis; the identity returns them as given)."""
        values = np.asarray(values, dtype=float)
        if not self.mean.any() and (self.std == 1).all():
            return values
        out = np.subtract(values, self.mean) if self.centred else values.copy()
        out /= self.std
        return out

    def to_frame(self) -> pd.DataFrame:
        """Give the scale as a table: one row per feature, columns ``mean`` and ``std``."""
        return pd.DataFrame({"mean": self.mean, "std": self.std}, index=pd.Index(self.names, name="feature"))


def column_moments(values: np.ndarray, chunk: int = 65536) -> tuple[int, np.ndarray, np.ndarray]:
    """Give (rows, mean, variance) of each column of ``values`` (last axis), two passes, chunked.

    The second pass works on blocks of rows, so no temporary of the data's size is made.
    """
    x = np.asarray(values, dtype=float)
    x = x.reshape(-1, x.shape[-1])
    n = len(x)
    if n == 0:
        return 0, np.zeros(x.shape[1]), np.zeros(x.shape[1])
    mean = x.mean(axis=0)
    total = np.zeros(x.shape[1])
    for start in range(0, n, chunk):  # a loop over blocks of rows, not over rows
        block = x[start:start + chunk] - mean
        total += np.einsum("ij,ij->j", block, block)
    return n, mean, total / n


def select_columns(values: np.ndarray, keep: list[int]) -> np.ndarray:
    """Give the feature columns ``keep`` of ``values`` (the array itself when that is all of them)."""
    return values if keep == list(range(values.shape[-1])) else values[..., keep]

"""Multilinear interpolation of vector values on a rectilinear grid, in whole-array operations."""

from __future__ import annotations

import itertools
import math

import numpy as np


class GridLookup:
    """Multilinear interpolation of vector values on a rectilinear grid; NaN outside it.

    The same arithmetic as scipy's ``RegularGridInterpolator(method="linear",
    bounds_error=False, fill_value=nan)`` (cell search, normalised distances, corner
    weights multiplied and summed in the same order, so the values are the same), in a
    few whole-array operations: the planner calls it thousands of times on small arrays,
    where scipy's per-call and per-corner overhead dominated.
    """

    def __init__(self, grid: tuple[np.ndarray, ...], values: np.ndarray):
        self.grid = tuple(np.asarray(axis, dtype=float) for axis in grid)
        self.interior = tuple(axis[1:-1] for axis in self.grid)
        """Inner nodes: searching them gives the cell index clipped to the grid's cells in one call."""
        shape = tuple(len(axis) for axis in self.grid)
        self.flat = np.ascontiguousarray(values, dtype=float).reshape(math.prod(shape), -1)
        self.strides = [math.prod(shape[k + 1:]) for k in range(len(shape))]
        corners = np.array(list(itertools.product((0, 1), repeat=len(shape))))
        self.offsets = corners @ np.array(self.strides)
        """Flat-index offset of every cell corner, in scipy's order (last axis fastest)."""
        self.expand = [(slice(None),) * k + (None,) for k in range(len(shape))]
        """Index that opens a new corner axis after the first k (for the outer product of the weights)."""

    def __call__(self, *coordinates: np.ndarray) -> np.ndarray:
        """Give the interpolated values (*broadcast shape, m) at the points given axis by axis."""
        shape = np.broadcast(*coordinates).shape
        base = 0
        weights = None
        outside = False
        axes = zip(self.grid, self.interior, coordinates, self.strides, self.expand, strict=True)
        for axis, inner, x, stride, expand in axes:
            index = np.searchsorted(inner, x, side="right")  # lower node of the cell, 0 … n − 2
            low = axis[index]
            pair = np.empty((2, *shape))  # weights of the cell's lower and upper corner on this axis
            np.divide(np.subtract(x, low), axis[index + 1] - low, out=pair[1, ...])
            np.subtract(1, pair[1], out=pair[0, ...])
            weights = pair if weights is None else weights[expand] * pair
            base = base + index * stride
            outside = outside | (np.less(x, axis[0]) | np.greater(x, axis[-1]))  # NaN comes out NaN by itself
        corners = np.take(self.flat, base + self.offsets.reshape(-1, *(1,) * len(shape)), axis=0)
        corners *= weights.reshape(len(self.offsets), *shape, 1)
        value = np.add.reduce(corners, axis=0, initial=0.0)
        return np.where(np.asarray(outside)[..., None], np.nan, value)

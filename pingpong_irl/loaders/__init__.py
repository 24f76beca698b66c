"""Readers for real recorded data (DESIGN §8): one module per source format."""

from .lyon import load_lyon
from .openttgames import load_openttgames
from .palsim import load_palsim
from .report import LoadReport, LoadResult
from .sony_ace import load_sony_ace

__all__ = ["LoadReport", "LoadResult", "load_lyon", "load_openttgames", "load_palsim", "load_sony_ace"]

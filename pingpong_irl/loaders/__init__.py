"""Readers for real recorded data (DESIGN §8): one module per source format."""

from .ball_track import TrackSettings, find_events
from .lyon import load_lyon
from .openttgames import load_openttgames
from .palsim import load_palsim
from .report import LoadReport, LoadResult
from .sony_ace import load_sony_ace
from .tt3d import load_tt3d, read_tracks

__all__ = ["LoadReport", "LoadResult", "TrackSettings", "find_events", "load_lyon", "load_openttgames",
           "load_palsim", "load_sony_ace", "load_tt3d", "read_tracks"]

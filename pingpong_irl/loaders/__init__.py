"""Readers for real recorded data (docs/design.md §8): one module per source format.

Each ``load_*`` function turns a source's files into a validated stroke table and a
:class:`LoadReport` (records read, strokes written, records dropped by reason, values
flagged, features the source cannot supply); :func:`load` dispatches on the format name
the command line uses. The ``fetch_*`` helpers download the public datasets into a cache.
"""

from __future__ import annotations

import os
from collections.abc import Mapping

from ..errors import LoaderError
from .ball_track import TrackSettings, find_events
from .fetch import (
    dataset_files,
    fetch_dataset,
    fetch_lyon,
    fetch_openttgames,
    fetch_palsim,
    fetch_sony_ace,
    fetch_tt3d,
    get_data_home,
)
from .identity import parse_aliases
from .lyon import load_lyon
from .openttgames import load_openttgames
from .palsim import load_palsim
from .report import LoadReport, LoadResult, with_aliases
from .sony_ace import load_sony_ace
from .tt3d import load_tt3d, read_tracks

LOADERS = {"sony-ace": load_sony_ace, "lyon": load_lyon, "tt3d": load_tt3d, "palsim": load_palsim,
           "openttgames": load_openttgames}
"""Format name (as on the command line) → loader."""
FORMATS = tuple(LOADERS)


def load(format: str, paths: str | os.PathLike | list, *, player_aliases: Mapping[str, str] | None = None,
         **options) -> LoadResult:
    """Give the strokes and load report of ``paths`` read as ``format`` (see :data:`FORMATS`).

    ``player_aliases`` (old name → new name) renames players the user knows to be one
    person; ``options`` go to the format's loader (``frame_rate`` for lyon and
    openttgames, ``gap_s`` for tt3d, …).
    """
    if format not in LOADERS:
        raise LoaderError(f"format '{format}': unknown; expected one of {', '.join(FORMATS)}.")
    result = LOADERS[format](paths, **options)
    aliases = parse_aliases(player_aliases, "player_aliases")
    return with_aliases(result, aliases) if aliases else result


__all__ = ["FORMATS", "LOADERS", "LoadReport", "LoadResult", "TrackSettings", "dataset_files", "fetch_dataset",
           "fetch_lyon", "fetch_openttgames", "fetch_palsim", "fetch_sony_ace", "fetch_tt3d", "find_events",
           "get_data_home", "load", "load_lyon", "load_openttgames", "load_palsim", "load_sony_ace", "load_tt3d",
           "read_tracks"]

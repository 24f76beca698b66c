"""The report's output folder: created by the command, replaced file by file, never half-written.

The folder holds a small manifest (:data:`MANIFEST`) of the files the last report wrote
there. A new report replaces those files and removes the ones it no longer writes; it
never touches other files, and refuses to replace a file it did not write (unless
forced) or an input. Everything is first written to a staging folder inside the output
folder; only when every file is complete are they moved into place (each by one
rename), the page last, so a failed run leaves the previous report as it was. The
mechanics are :class:`~pingpong_irl.fileio.OwnedOutputDir`'s.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Mapping
from pathlib import Path

from ..fileio import OwnedOutputDir

MANIFEST = ".pingpong-irl-report.json"
"""Name of the manifest file in the output folder."""
PAGE = "index.html"
"""The report page's file name; it is moved into place last."""


def report_folder(out_dir: str | os.PathLike) -> OwnedOutputDir:
    """Give the report's owned output folder at ``out_dir``."""
    return OwnedOutputDir(out_dir, manifest=MANIFEST, what="report")


def write_folder(out_dir: str | os.PathLike, files: Mapping[str, bytes], *, force: bool = False,
                 inputs: Iterable[str | os.PathLike] = ()) -> list[Path]:
    """Write ``files`` (relative POSIX path → bytes) into ``out_dir`` as described above; give the paths written."""
    return report_folder(out_dir).write(files, force=force, inputs=inputs, last=PAGE)


def check_folder(out_dir: str | os.PathLike, *, force: bool = False, inputs: Iterable[str | os.PathLike] = (),
                 names: Iterable[str] = (PAGE,)) -> Path:
    """Check before any work that ``out_dir`` can take a report (``names``: files known to be written); give it."""
    return report_folder(out_dir).check(names, force=force, inputs=inputs)


def owned_files(out_dir: str | os.PathLike) -> list[str]:
    """Give the files a previous report wrote into ``out_dir`` (from its manifest; [] without one)."""
    return report_folder(out_dir).owned()

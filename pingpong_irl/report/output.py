"""The report's output folder: created by the command, replaced file by file, never half-written.

The folder holds a small manifest (:data:`MANIFEST`) of the files the last report wrote
there. A new report replaces those files and removes the ones it no longer writes; it
never touches other files, and refuses to replace a file it did not write (unless
forced) or an input. Everything is first written to a staging folder inside the output
folder; only when every file is complete are they moved into place (each by one
rename), the page last, so a failed run leaves the previous report as it was.
"""

from __future__ import annotations

import json
import os
import shutil
from collections.abc import Iterable, Mapping
from pathlib import Path, PurePosixPath

from ..errors import OutputError

MANIFEST = ".pingpong-irl-report.json"
"""Name of the manifest file in the output folder."""
PAGE = "index.html"
"""The report page's file name; it is moved into place last."""


def write_folder(out_dir: str | os.PathLike, files: Mapping[str, bytes], *, force: bool = False,
                 inputs: Iterable[str | os.PathLike] = ()) -> list[Path]:
    """Write ``files`` (relative POSIX path → bytes) into ``out_dir`` as described above; give the paths written."""
    out = Path(out_dir)
    names = [_checked_name(name) for name in files]
    previous = owned_files(out) if out.is_dir() else []
    _check_targets(out, names, previous, force, inputs)
    out.mkdir(parents=True, exist_ok=True)
    staging = out / f".report-staging-{os.getpid()}"
    if staging.exists():
        shutil.rmtree(staging)
    try:
        for name in names:
            target = staging / name
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_bytes(files[name])
        manifest = json.dumps({"files": sorted(names)}, indent=1) + "\n"
        (staging / MANIFEST).write_text(manifest, encoding="utf-8")
        for name in sorted(names, key=lambda n: n == PAGE):  # the page last
            (out / name).parent.mkdir(parents=True, exist_ok=True)
            os.replace(staging / name, out / name)
        os.replace(staging / MANIFEST, out / MANIFEST)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    for stale in sorted(set(previous) - set(names)):
        path = out / stale
        if path.is_file():
            path.unlink()
        _remove_empty_parents(path.parent, out)
    return [out / name for name in names]


def check_folder(out_dir: str | os.PathLike, *, force: bool = False, inputs: Iterable[str | os.PathLike] = (),
                 names: Iterable[str] = (PAGE,)) -> Path:
    """Check before any work that ``out_dir`` can take a report (``names``: files known to be written); give it."""
    out = Path(out_dir)
    _check_targets(out, [_checked_name(n) for n in names], owned_files(out) if out.is_dir() else [], force,
                   inputs)
    for given in inputs:
        if Path(given).resolve() == out.resolve():
            raise OutputError(f"{out}: the --out folder is also an input; choose another --out folder.")
    return out


def owned_files(out_dir: str | os.PathLike) -> list[str]:
    """Give the files a previous report wrote into ``out_dir`` (from its manifest; [] without one)."""
    manifest = Path(out_dir) / MANIFEST
    if not manifest.is_file():
        return []
    try:
        listed = json.loads(manifest.read_text(encoding="utf-8"))["files"]
        return [_checked_name(str(name)) for name in listed]
    except (ValueError, KeyError, TypeError) as exc:
        raise OutputError(f"{manifest}: the report manifest is not readable ({exc}); expected the JSON the "
                          f"report writes, or remove the file.") from exc


def _check_targets(out: Path, names: list[str], previous: list[str], force: bool, inputs) -> None:
    """Refuse an output folder that is a file, a file that is an input, or one the report did not write."""
    if out.exists() and not out.is_dir():
        raise OutputError(f"{out}: the --out path is a file; expected a folder (or a name that does not exist).")
    given = {Path(p).resolve() for p in inputs}
    owned = set(previous)
    for name in names:
        target = out / name
        if target.resolve() in given:
            raise OutputError(f"{target}: the output would replace an input; choose another --out folder.")
        if target.is_dir():
            raise OutputError(f"{target}: a folder is in the way of a report file; expected a file or nothing.")
        if target.exists() and name not in owned and not force:
            raise OutputError(f"{target}: exists and was not written by a previous report; use --force to "
                              f"replace it, or choose another --out folder.")


def _checked_name(name: str) -> str:
    """Give ``name`` when it is a plain relative path inside the folder."""
    path = PurePosixPath(name)
    if path.is_absolute() or ".." in path.parts or not path.parts or name == MANIFEST:
        raise OutputError(f"{name}: not a file name inside the report folder; expected a relative path.")
    return str(path)


def _remove_empty_parents(folder: Path, root: Path) -> None:
    """Remove ``folder`` and its parents up to ``root`` while they are empty."""
    while folder != root and folder.is_dir() and not any(folder.iterdir()):
        folder.rmdir()
        folder = folder.parent

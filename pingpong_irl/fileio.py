"""Safe output files: written to a temporary name and renamed, never over an input.

A failed run leaves no output behind, and an existing output is only replaced when the
caller asks for it (``force=True``, ``--force`` on the command line). A file output's
folder must exist: a mistyped folder is refused rather than created. A command that owns an
output folder uses :class:`OwnedOutputDir`, which creates the folder and replaces only the
files it wrote there before.
"""

from __future__ import annotations

import json
import math
import os
import shutil
from collections.abc import Iterable, Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path, PurePosixPath
from typing import Any

import numpy as np

from .errors import OutputError, OutputExistsError, ResultFormatError


def check_output_path(path: str | os.PathLike, *, force: bool = False,
                      inputs: Iterable[str | os.PathLike] = ()) -> Path:
    """Give the output path after checking it is neither an input nor (without force) taken."""
    out = Path(path)
    resolved = out.resolve()
    for given in inputs:
        if Path(given).resolve() == resolved:
            raise OutputError(f"{out}: the output path is also an input; choose another output path.")
    if out.is_dir():
        raise OutputError(f"{out}: the output path is a directory; expected a file name.")
    if out.exists() and not force:
        raise OutputExistsError(f"{out}: the output exists; pass force=True to replace it.",
                                cli=f"{out}: the output exists; use --force to replace it.")
    if not out.parent.is_dir():
        raise OutputError(f"{out}: the output's folder {out.parent} does not exist; expected an existing folder "
                          f"(it is not created).")
    return out


@contextmanager
def atomic_output(path: str | os.PathLike, *, force: bool = False,
                  inputs: Iterable[str | os.PathLike] = ()) -> Iterator[Path]:
    """Yield a temporary path to write to; on success it replaces ``path`` in one rename.

    On any error the temporary file is removed and ``path`` is left as it was.
    """
    out = check_output_path(path, force=force, inputs=inputs)
    _remove_leftovers(out.parent, f".{out.name}.partial-")
    tmp = out.with_name(f".{out.name}.partial-{os.getpid()}")
    try:
        yield tmp
        if not tmp.exists():
            raise OutputError(f"{out}: nothing was written to the output.")
        os.replace(tmp, out)
    finally:
        if tmp.exists():
            tmp.unlink()


def write_json(obj: Any, path: str | os.PathLike, *, force: bool = False,
               inputs: Iterable[str | os.PathLike] = ()) -> Path:
    """Write ``obj`` as indented JSON atomically and give the path written."""
    text = json.dumps(to_jsonable(obj), indent=2, allow_nan=False)
    with atomic_output(path, force=force, inputs=inputs) as tmp:
        tmp.write_text(text + "\n", encoding="utf-8")
    return Path(path)


RESULT_FORMAT = 1
"""Version of the layout of the commands' JSON results; a reader refuses results of another format."""


def replace_block(path: str | os.PathLike, begin: str, end: str, body: list[str]) -> None:
    """Put ``body`` between the ``begin`` and ``end`` marker lines of a text file (appended when absent).

    The generated tables of the documentation are kept this way: the scripts that measure them
    rewrite their own block and leave the prose around it alone.
    """
    path = Path(path)
    text = path.read_text() if path.exists() else ""
    block = "\n".join([begin, "", *body, "", end])
    if begin in text:
        head, rest = text.split(begin, 1)
        text = head + block + rest.split(end, 1)[1]
    else:
        text = text.rstrip() + "\n\n" + block + "\n"
    path.write_text(text)


def stamped(payload: dict[str, Any]) -> dict[str, Any]:
    """Give a command's JSON result with ``written_by``: the package, its version and :data:`RESULT_FORMAT`."""
    from ._version import __version__

    return {"written_by": {"package": "pingpong-irl", "version": __version__, "result_format": RESULT_FORMAT},
            **payload}


def check_stamp(result: Any, where: str) -> None:
    """Refuse a JSON result stamped by another result format (``where`` names the file in the message).

    Results without a stamp (written by hand, or by another program) are left to the reader's own checks.
    """
    if not isinstance(result, dict) or "written_by" not in result:
        return
    stamp = result["written_by"]
    found = stamp.get("result_format") if isinstance(stamp, dict) else None
    if found != RESULT_FORMAT:
        version = stamp.get("version", "an unknown version") if isinstance(stamp, dict) else "an unknown version"
        raise ResultFormatError(f"{where}: written by pingpong-irl {version} in result format {found!r}; expected "
                                f"result format {RESULT_FORMAT} (rerun the command that wrote it).")


def to_jsonable(value: Any) -> Any:
    """Give ``value`` as plain JSON types: numpy values unwrapped, NaN and ±inf as null."""
    if isinstance(value, dict):
        return {str(k): to_jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return [to_jsonable(v) for v in value.tolist()]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, Path):
        return str(value)
    if value is None or isinstance(value, (bool, int, str)):
        return value
    raise TypeError(f"cannot write a {type(value).__name__} as JSON")


class OwnedOutputDir:
    """An output folder a command owns: created when missing, its own files replaced, nothing else touched.

    The folder keeps a manifest (``manifest``, a JSON file) of the files the command last
    wrote. :meth:`write` replaces those files and removes the ones no longer written;
    another file in the way is refused unless forced, and so is an input. Every file is first
    written to a staging folder inside the output folder and moved into place (one rename
    each, ``last`` after the others) only when all are complete, so an interrupted or failed
    run leaves the previous output as it was. ``what`` names the command's output in
    messages ("report", "demo"); ``flag`` the option that names the folder.
    """

    def __init__(self, path: str | os.PathLike, *, manifest: str, what: str, flag: str = "--out") -> None:
        self.path = Path(path)
        self.manifest = manifest
        self.what = what
        self.flag = flag

    def owned(self) -> list[str]:
        """Give the files the command last wrote here (from the manifest; [] without one)."""
        manifest = self.path / self.manifest
        if not manifest.is_file():
            return []
        try:
            listed = json.loads(manifest.read_text(encoding="utf-8"))["files"]
            return [self.checked_name(str(name)) for name in listed]
        except (ValueError, KeyError, TypeError) as exc:
            raise OutputError(f"{manifest}: the {self.what} manifest is not readable ({exc}); expected the JSON the "
                              f"{self.what} writes, or remove the file.") from exc

    def check(self, names: Iterable[str], *, force: bool = False, inputs: Iterable[str | os.PathLike] = ()) -> Path:
        """Check before any work that the folder can take ``names`` (relative POSIX paths); give the folder."""
        out = self.path
        if out.exists() and not out.is_dir():
            raise OutputError(f"{out}: the output folder is a file; expected a folder (or a name that does not exist).",
                              cli=f"{out}: the {self.flag} path is a file; expected a folder (or a name that does not "
                                  f"exist).")
        given = {Path(p).resolve() for p in inputs}
        if out.resolve() in given:
            raise OutputError(f"{out}: the output folder is also an input; choose another output folder.",
                              cli=f"{out}: the {self.flag} folder is also an input; choose another {self.flag} folder.")
        owned = set(self.owned()) if out.is_dir() else set()
        for name in [self.checked_name(n) for n in names]:
            target = out / name
            if target.resolve() in given:
                raise OutputError(f"{target}: the output would replace an input; choose another output folder.",
                                  cli=f"{target}: the output would replace an input; choose another {self.flag} "
                                      f"folder.")
            if target.is_dir():
                raise OutputError(f"{target}: a folder is in the way of a {self.what} file; expected a file or "
                                  f"nothing.")
            if target.exists() and name not in owned and not force:
                text = f"{target}: exists and was not written by a previous {self.what}; {{}} to replace it."
                raise OutputExistsError(text.format("pass force=True"),
                                        cli=text.format(f"use --force, or choose another {self.flag} folder,"))
        return out

    def write(self, files: Mapping[str, bytes], *, force: bool = False, inputs: Iterable[str | os.PathLike] = (),
              last: str | None = None) -> list[Path]:
        """Write ``files`` (relative POSIX path → bytes) as described above; give the paths written."""
        out = self.path
        names = [self.checked_name(name) for name in files]
        previous = self.owned() if out.is_dir() else []
        self.check(names, force=force, inputs=inputs)
        out.mkdir(parents=True, exist_ok=True)
        _remove_leftovers(out, f".{self.what}-staging-")
        staging = out / f".{self.what}-staging-{os.getpid()}"
        if staging.exists():
            shutil.rmtree(staging)
        try:
            for name in names:
                target = staging / name
                target.parent.mkdir(parents=True, exist_ok=True)
                target.write_bytes(files[name])
            (staging / self.manifest).write_text(json.dumps({"files": sorted(names)}, indent=1) + "\n",
                                                 encoding="utf-8")
            for name in sorted(names, key=lambda n: n == last):
                (out / name).parent.mkdir(parents=True, exist_ok=True)
                os.replace(staging / name, out / name)
            os.replace(staging / self.manifest, out / self.manifest)
        finally:
            shutil.rmtree(staging, ignore_errors=True)
        for stale in sorted(set(previous) - set(names)):
            path = out / stale
            if path.is_file():
                path.unlink()
            _remove_empty_parents(path.parent, out)
        return [out / name for name in names]

    def checked_name(self, name: str) -> str:
        """Give ``name`` when it is a plain relative path inside the folder."""
        path = PurePosixPath(name)
        if path.is_absolute() or ".." in path.parts or not path.parts or name == self.manifest:
            raise OutputError(f"{name}: not a file name inside the {self.what} folder; expected a relative path.")
        return str(path)


def _remove_leftovers(folder: Path, prefix: str) -> None:
    """Remove what a killed run left half-written in ``folder`` (``prefix`` + the process id of a dead process)."""
    for path in folder.glob(f"{prefix}*"):
        pid = path.name[len(prefix):]
        if not pid.isdigit() or int(pid) == os.getpid() or _alive(int(pid)):
            continue
        if path.is_dir():
            shutil.rmtree(path, ignore_errors=True)
        else:
            path.unlink(missing_ok=True)


def _alive(pid: int) -> bool:
    """Tell whether process ``pid`` is running (a process of another user counts as running)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _remove_empty_parents(folder: Path, root: Path) -> None:
    """Remove ``folder`` and its parents up to ``root`` while they are empty."""
    while folder != root and folder.is_dir() and not any(folder.iterdir()):
        folder.rmdir()
        folder = folder.parent

"""Download the public datasets the loaders read into a local cache, checking every SHA-256.

scikit-learn's ``fetch_*`` pattern: each helper gives the path of a dataset's local copy
under ``data_home`` (default ``~/pingpong_irl_data``, or ``$PINGPONG_IRL_DATA_HOME``),
downloading missing files from the source repository at a fixed commit. A file whose
checksum differs from the recorded one is refused and removed; a download is written to
a temporary name and renamed, so the cache never holds half a file. ``base_url`` points
the download elsewhere (a mirror, or a local ``file://`` folder in tests): the files are
then fetched from ``base_url/<file name>``.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import urllib.error
import urllib.request
from dataclasses import dataclass
from pathlib import Path

from ..errors import LoaderError
from .sources import RAW_URL, SOURCES

DATA_HOME_ENV = "PINGPONG_IRL_DATA_HOME"
DEFAULT_DATA_HOME = Path("~") / "pingpong_irl_data"


@dataclass(frozen=True)
class RemoteFile:
    """One file of a public dataset: its name in the cache folder, where to get it, its checksum."""

    filename: str
    url: str
    sha256: str


def dataset_files(name: str) -> tuple[RemoteFile, ...]:
    """Give the files of the dataset ``name`` (sony-ace, lyon, tt3d, palsim, openttgames)."""
    if name not in SOURCES:
        raise LoaderError(f"dataset '{name}': unknown; expected one of {', '.join(SOURCES)}.")
    return tuple(RemoteFile(filename, RAW_URL.format(repo=repo, commit=commit, path=path), sha)
                 for repo, commit, files in SOURCES[name] for filename, path, sha in files)


def get_data_home(data_home: str | os.PathLike | None = None) -> Path:
    """Give the cache folder: ``data_home``, else ``$PINGPONG_IRL_DATA_HOME``, else ``~/pingpong_irl_data``."""
    chosen = data_home if data_home is not None else os.environ.get(DATA_HOME_ENV, DEFAULT_DATA_HOME)
    return Path(chosen).expanduser()


def fetch_dataset(name: str, data_home: str | os.PathLike | None = None, *, download_if_missing: bool = True,
                  base_url: str | None = None, timeout_s: float = 60.0) -> Path:
    """Give the folder holding the dataset ``name``, downloading and checking what is missing.

    Files already in the cache are checked too; one that fails is downloaded again (or
    refused when ``download_if_missing`` is False).
    """
    folder = get_data_home(data_home) / name
    for remote in dataset_files(name):
        target = _inside(folder, remote.filename)
        if target.is_file() and _sha256(target) == remote.sha256:
            continue
        if not download_if_missing:
            state = "fails its checksum" if target.exists() else "is not in the cache"
            raise LoaderError(f"{target}: {state}; call with download_if_missing=True to download it.")
        url = remote.url if base_url is None else base_url.rstrip("/") + "/" + remote.filename
        _download(url, target, remote.sha256, timeout_s)
    return folder


def fetch_sony_ace(data_home: str | os.PathLike | None = None, **options) -> Path:
    """Give the path of the Sony Ace event CSV (``match_data.csv``), for :func:`load_sony_ace`."""
    return fetch_dataset("sony-ace", data_home, **options) / "match_data.csv"


def fetch_lyon(data_home: str | os.PathLike | None = None, **options) -> Path:
    """Give the folder of the Lyon annotation CSVs and match JSON, for :func:`load_lyon`."""
    return fetch_dataset("lyon", data_home, **options)


def fetch_tt3d(data_home: str | os.PathLike | None = None, **options) -> Path:
    """Give the folder of the 80 TT3D ball-flight CSVs, for :func:`load_tt3d`."""
    return fetch_dataset("tt3d", data_home, **options)


def fetch_palsim(data_home: str | os.PathLike | None = None, **options) -> Path:
    """Give the folder of the PaLSim example rallies and format files, for :func:`load_palsim`."""
    return fetch_dataset("palsim", data_home, **options)


def fetch_openttgames(data_home: str | os.PathLike | None = None, **options) -> Path:
    """Give the OpenTTGames markup folder (``events/``, ``extended_events/``, ``ball_markup/``).

    Load ``<folder>/events`` with :func:`load_openttgames`.
    """
    return fetch_dataset("openttgames", data_home, **options)


# --- helpers -------------------------------------------------------------------------

def _download(url: str, target: Path, sha256: str, timeout_s: float) -> None:
    """Download ``url`` to ``target`` through a temporary file, refusing a wrong checksum."""
    target.parent.mkdir(parents=True, exist_ok=True)
    partial = target.with_name(f".{target.name}.partial-{os.getpid()}")
    try:
        try:
            with urllib.request.urlopen(url, timeout=timeout_s) as response, partial.open("wb") as out:
                shutil.copyfileobj(response, out)
        except (urllib.error.URLError, OSError, ValueError) as exc:  # ValueError: a malformed URL
            reason = getattr(exc, "reason", None) or getattr(exc, "strerror", None) or exc
            raise LoaderError(f"{url}: cannot be downloaded ({reason}); expected a reachable dataset file.") from exc
        got = _sha256(partial)
        if got != sha256:
            raise LoaderError(f"{url}: SHA-256 {got[:12]}… differs from the recorded {sha256[:12]}…; "
                              f"the file was not kept.")
        os.replace(partial, target)
    finally:
        if partial.exists():
            partial.unlink()


def _inside(folder: Path, filename: str) -> Path:
    """Give ``folder / filename``, refusing a name that would lead outside the cache folder."""
    target = folder / filename
    if Path(filename).is_absolute() or ".." in Path(filename).parts or \
            not target.resolve().is_relative_to(folder.resolve()):
        raise LoaderError(f"{filename}: a dataset file name that leads outside the cache folder {folder}; expected a "
                          f"name inside it.")
    return target


def _sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with path.open("rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()

"""The main job's folder: the demo's studies, their report, and a short summary for a coach.

:func:`write_demo` runs :func:`pingpong_irl.studies.demo.run_demo_studies`, builds the
report of the simulated strokes with every study's section, and writes the whole folder
at once through :func:`~.output.write_folder`: the demo owns its folder, so a rerun
replaces what it wrote before (and only that), and a failed run leaves the previous
output as it was.

The finished folder's files and summary are also kept in the disk cache, keyed by the
scenario, the seed, ``quick`` and the package's own source: a rerun with the same inputs
and code gives the same files without computing them again (``fresh=True``, ``--fresh``,
recomputes). ``n_jobs`` is not part of the key; results do not depend on it.
"""

from __future__ import annotations

import hashlib
import json
import os
from collections.abc import Callable
from pathlib import Path

from ..fileio import to_jsonable
from ..strokes import write_strokes
from .build import build_report
from .coach import coach_summary
from .output import PAGE, check_folder, write_folder

OUTPUTS = ("strokes.parquet", "strokes.truth.json", "summary.json", "summary.txt", "horizons.json", "classify.json",
           "cluster.json")
"""The demo's own files beside the report's (``index.html``, ``report.json``, ``figures/``)."""


CACHE_VERSION = 1
"""Layout of a cached demo result (part of its key)."""


def write_demo(out_dir: str | os.PathLike, *, seed: int | None = None, scenario: str | os.PathLike = "paper",
               force: bool = False, n_jobs: int | None = 2, progress: Callable | None = None,
               quick: bool = False, fresh: bool = False) -> str:
    """Run the demo into ``out_dir``; give the coach's summary (also written as ``summary.txt``)."""
    out = check_folder(out_dir, force=force, names=(PAGE, *OUTPUTS))
    entry = _cache_entry(scenario, seed, quick)
    cached = None if fresh else _read_cached(entry)
    if cached is None:
        text, files = _compute(out, seed, scenario, n_jobs, progress, quick)
        _write_cached(entry, text, files)
    else:
        text, files = cached
        text = text.replace(CACHED_PAGE, str(out / PAGE))
        files["summary.txt"] = (text + "\n").encode("utf-8")
    write_folder(out, files, force=force)
    return text


CACHED_PAGE = "<the report page>"
"""Stands for the page's path in a cached summary (the folder differs from run to run)."""


def _compute(out: Path, seed, scenario, n_jobs, progress, quick) -> tuple[str, dict[str, bytes]]:
    """Run every study and build the report; give the coach's summary and the folder's files."""
    from ..studies.demo import run_demo_studies

    studies = run_demo_studies(scenario=scenario, seed=seed, n_jobs=n_jobs, progress=progress, quick=quick)
    horizon_blocks = {f"{player} (true H = {found['true_horizon']})": found["study"]["feature_sets"]["horizon_test"]
                      for player, found in studies.horizons.items()}
    report = build_report(studies.strokes, name=f"simulated {studies.scenario}", experts=studies.experts,
                          novices=studies.novices, players=studies.experts + studies.novices,
                          horizons=horizon_blocks, classify=studies.classify, cluster=studies.cluster,
                          bootstrap=10 if quick else 30, n_jobs=n_jobs,
                          progress=None if progress is None else (lambda items: progress(items, "report fits")))
    text = coach_summary(studies, report.data.get("statements", {}), out / PAGE)
    files = dict(report.files())
    files["strokes.parquet"] = _parquet_bytes(studies.strokes, studies.truth)
    files["strokes.truth.json"] = _json_bytes(studies.truth)
    files["summary.json"] = _json_bytes(studies.summary())
    files["summary.txt"] = (text + "\n").encode("utf-8")
    files["horizons.json"] = _json_bytes({p: f["study"] for p, f in studies.horizons.items()})
    if studies.classify is not None:
        files["classify.json"] = _json_bytes(studies.classify)
    if studies.cluster is not None:
        files["cluster.json"] = _json_bytes(studies.cluster)
    return text, files


def _cache_entry(scenario, seed, quick) -> Path:
    """Give the cache folder of this demo run: a hash of the scenario, seed, ``quick`` and the package's source."""
    from ..sim import find_scenario
    from ..studies.simulation_cache import cache_folder

    digest = hashlib.sha256(f"v{CACHE_VERSION} seed={seed} quick={bool(quick)}\n".encode())
    digest.update(json.dumps(find_scenario(scenario).to_dict(), sort_keys=True, default=str).encode())
    root = Path(__file__).resolve().parents[1]
    for module in sorted(root.rglob("*")):
        if module.suffix in (".py", ".j2", ".toml") and "__pycache__" not in module.parts:
            digest.update(module.relative_to(root).as_posix().encode())
            digest.update(module.read_bytes())
    return cache_folder() / "demo" / digest.hexdigest()[:24]


def _read_cached(entry: Path) -> tuple[str, dict[str, bytes]] | None:
    """Give a cached summary and files, or None when there is no complete entry."""
    try:
        index = json.loads((entry / "index.json").read_text(encoding="utf-8"))
        files = {name: (entry / "files" / name).read_bytes() for name in index["files"]}
        digests = {name: hashlib.sha256(data).hexdigest() for name, data in files.items()}
        if digests != index["sha256"]:
            return None  # a damaged entry: computed again and replaced
        return index["summary"], files
    except (OSError, ValueError, KeyError, TypeError):
        return None


def _write_cached(entry: Path, text: str, files: dict[str, bytes]) -> None:
    """Keep the run's summary and files in the cache (atomically; no cache where it cannot be written)."""
    import shutil
    import tempfile

    staging = None
    try:
        entry.parent.mkdir(parents=True, exist_ok=True)
        staging = Path(tempfile.mkdtemp(prefix=f".{entry.name}-", dir=entry.parent))
        for name, data in files.items():
            (staging / "files" / name).parent.mkdir(parents=True, exist_ok=True)
            (staging / "files" / name).write_bytes(data)
        page = next((line for line in text.splitlines() if line.startswith("Report: ")), None)
        summary = text if page is None else text.replace(page, "Report: " + CACHED_PAGE)
        index = {"files": sorted(files), "summary": summary,
                 "sha256": {name: hashlib.sha256(data).hexdigest() for name, data in files.items()}}
        (staging / "index.json").write_text(json.dumps(index), encoding="utf-8")
        if entry.exists():
            shutil.rmtree(entry, ignore_errors=True)
        os.replace(staging, entry)
    except OSError:
        if staging is not None:
            shutil.rmtree(staging, ignore_errors=True)


def _json_bytes(data) -> bytes:
    return (json.dumps(to_jsonable(data), indent=1, allow_nan=False) + "\n").encode("utf-8")


def _parquet_bytes(strokes, truth) -> bytes:
    """Give the stroke table as the bytes of its Parquet file (with the truth in its metadata)."""
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "strokes.parquet"
        write_strokes(strokes, path, metadata={"truth": truth})
        return path.read_bytes()

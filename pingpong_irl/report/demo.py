"""The main job's folder: the demo's studies, their report, and a short summary for a coach.

:func:`write_demo` runs :func:`pingpong_irl.studies.demo.run_demo_studies`, builds the
report of the simulated strokes with every study's section, and writes the whole folder
at once through :func:`~.output.write_folder`: the demo owns its folder, so a rerun
replaces what it wrote before (and only that), and a failed run leaves the previous
output as it was.
"""

from __future__ import annotations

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


def write_demo(out_dir: str | os.PathLike, *, seed: int | None = None, scenario: str | os.PathLike = "paper",
               force: bool = False, n_jobs: int | None = 2, progress: Callable | None = None,
               quick: bool = False) -> str:
    """Run the demo into ``out_dir``; give the coach's summary (also written as ``summary.txt``)."""
    from ..studies.demo import run_demo_studies

    out = check_folder(out_dir, force=force, names=(PAGE, *OUTPUTS))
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
    write_folder(out, files, force=force)
    return text


def _json_bytes(data) -> bytes:
    return (json.dumps(to_jsonable(data), indent=1, allow_nan=False) + "\n").encode("utf-8")


def _parquet_bytes(strokes, truth) -> bytes:
    """Give the stroke table as the bytes of its Parquet file (with the truth in its metadata)."""
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "strokes.parquet"
        write_strokes(strokes, path, metadata={"truth": truth})
        return path.read_bytes()

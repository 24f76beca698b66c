"""The feature preference report end to end: from a stroke table (and any study results) to its folder.

:func:`build_report` runs what the report computes itself — the player table, each
player's RE fit with bootstrap intervals, the experts-against-novices fits when experts
are named, the feature availability, example rallies — adds the sections of the study
results it is handed (horizons, skill, clusters) and renders the page.
:func:`write_report` reads the inputs from files and writes the folder
(``index.html``, ``report.json``, ``figures/*.png``) as :mod:`~pingpong_irl.report.output` describes.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from .._version import __version__
from ..errors import ReportError
from ..features import compute_features
from ..fileio import check_stamp, to_jsonable
from ..players import player_table, players_summary
from . import sections
from .fits import check_players, fit_groups, fit_players, receiver_hand
from .output import PAGE, check_folder, write_folder
from .page import PageFigure, render_page
from .words import data_limits, describe_player

DATA_FILE = "report.json"
"""The report's machine-readable summary in the output folder."""


@dataclass(frozen=True)
class Report:
    """A rendered report: the page, its figures and the plain data behind them."""

    html: str
    figures: tuple[PageFigure, ...]
    data: dict[str, Any] = field(repr=False)

    def files(self) -> dict[str, bytes]:
        """Give every file of the report folder by its relative name."""
        out = {PAGE: self.html.encode("utf-8"),
               DATA_FILE: (json.dumps(to_jsonable(self.data), indent=1, allow_nan=False) + "\n").encode("utf-8")}
        out.update({figure.file_name: figure.png for figure in self.figures})
        return out


def build_report(strokes: pd.DataFrame, *, name: str = "strokes", experts: Sequence[str] | None = None,
                 novices: Sequence[str] | None = None, players: Sequence[str] | None = None,
                 horizons: Mapping | None = None, classify: Mapping | None = None, cluster: Mapping | None = None,
                 load_reports: Mapping[str, Mapping] | None = None, tracks: pd.DataFrame | None = None,
                 horizon: int = 1, bootstrap: int = 50, random_state: int = 0, n_jobs: int | None = None,
                 progress: Callable | None = None) -> Report:
    """Give the report of a validated stroke table ``strokes`` (called ``name`` on the page).

    ``players`` limits the per-player fits (default: every hitter with enough strokes);
    ``experts`` (and ``novices``, default every other player) add the group fits per
    method; ``horizons``, ``classify`` and ``cluster`` are those studies' result dicts.
    """
    experts = check_players(strokes, experts, "--experts")
    novices = check_players(strokes, novices, "--novices")
    players = check_players(strokes, players, "--players")
    if novices and not experts:
        raise ReportError("--novices: given without --experts; expected the experts they are compared with.")
    if experts and novices and set(experts) & set(novices):
        raise ReportError(f"--novices: player '{sorted(set(experts) & set(novices))[0]}' is also in --experts; "
                          f"expected disjoint groups.")
    settings = {"horizon": int(horizon), "bootstrap": int(bootstrap), "random_state": int(random_state),
                "experts": experts, "novices": novices}
    table = player_table(strokes)
    roles = {p: "expert" for p in experts or ()} | {p: "novice" for p in novices or ()}
    if experts and not novices:
        roles |= {p: "baseline" for p in table["player"] if p not in roles}

    player_fits, not_fitted = fit_players(strokes, players, horizon=horizon, bootstrap=bootstrap,
                                          random_state=random_state, n_jobs=n_jobs, progress=progress)
    group_fits, group_failed = ({}, {}) if not experts else fit_groups(
        strokes, experts, novices, horizon=horizon, bootstrap=bootstrap, random_state=random_state, n_jobs=n_jobs,
        progress=progress)
    features = compute_features(strokes, validate=False)
    reports = dict(load_reports) if load_reports else _feature_reports(strokes, name)
    hands = {p: receiver_hand(strokes, p) for p in player_fits}

    page_sections = [sections.players_section(table, roles)]
    if player_fits or group_fits:
        page_sections.append(sections.preferences_section(player_fits, group_fits, hands, settings))
    page_sections.append(sections.availability_section(reports, [f"Assumption: {n}." for n in features.notes]))
    if horizons is not None:
        page_sections.append(sections.horizons_section(horizons))
    if classify is not None:
        page_sections.append(sections.skill_section(classify))
    if cluster is not None:
        page_sections.append(sections.clusters_section(cluster, player_fits))
    page_sections.append(sections.rallies_section(strokes, tracks))

    unknown = list(table.loc[table["handedness"] == "unknown", "player"])
    limits = data_limits(unavailable=features.unavailable, fits=player_fits,
                         not_fitted={**not_fitted, **{f"experts ({k})": v for k, v in group_failed.items()}},
                         handedness_unknown=unknown)
    summary = players_summary(strokes)
    overview = {"data": name, "strokes": summary["strokes"], "rallies": summary["rallies"],
                "matches": summary["matches"], "players": len(table)}
    html = render_page(title=f"Feature preference report — {name}", overview=overview, sections=page_sections,
                       limits=limits, footer=f"pingpong-irl {__version__}; settings: "
                                             + ", ".join(f"{k} {v}" for k, v in settings.items() if v is not None
                                                         and not isinstance(v, list)))
    figures = tuple(f for s in page_sections for f in s.get("figures", []))
    data = {"source": name, "players": summary, "roles": roles, "fits": player_fits, "group_fits": group_fits,
            "not_fitted": not_fitted, "group_not_fitted": group_failed,
            "statements": {p: describe_player(p, f)["sentence"] for p, f in player_fits.items()},
            "limits": limits, "availability": reports, "sections": [s["id"] for s in page_sections],
            "figures": [f.file_name for f in figures], "settings": settings}
    return Report(html, figures, data)


def write_report(strokes_path: str | os.PathLike, out_dir: str | os.PathLike, *, force: bool = False,
                 tracks_path: str | os.PathLike | None = None, horizons: str | os.PathLike | Mapping | None = None,
                 classify: str | os.PathLike | Mapping | None = None,
                 cluster: str | os.PathLike | Mapping | None = None, **options) -> Report:
    """Read the stroke table (and tracks, study JSON files), build the report and write its folder.

    ``options`` go to :func:`build_report`. The folder is checked before any fit runs.
    """
    from ..strokes import read_metadata, read_strokes

    inputs = [p for p in (strokes_path, tracks_path, horizons, classify, cluster) if isinstance(p, (str, os.PathLike))]
    check_folder(out_dir, force=force, inputs=inputs)
    strokes = read_strokes(strokes_path)
    if "load_reports" not in options and Path(strokes_path).suffix.lower() in (".parquet", ".pq"):
        load_report = read_metadata(strokes_path).get("load_report")
        if load_report:
            options["load_reports"] = {str(load_report.get("source", Path(strokes_path).name)): load_report}
    tracks = _read_tracks(tracks_path) if tracks_path is not None else None
    report = build_report(strokes, name=Path(strokes_path).name, tracks=tracks,
                          horizons=_result(horizons, "--horizons"), classify=_result(classify, "--classify"),
                          cluster=_result(cluster, "--cluster"), **options)
    write_folder(out_dir, report.files(), force=force, inputs=inputs)
    return report


# --- helpers -------------------------------------------------------------------------

def _feature_reports(strokes: pd.DataFrame, name: str) -> dict[str, dict]:
    """Give the feature availability report of each source in the table (the whole table without a source)."""
    if "source" not in strokes.columns or strokes["source"].isna().all():
        return {name: {**compute_features(strokes, validate=False).report(), "strokes": len(strokes)}}
    out = {}
    for source, rows in strokes.groupby(strokes["source"].astype(str), sort=True):
        out[str(source)] = {**compute_features(rows, validate=False).report(), "strokes": len(rows)}
    return out


def _result(value: str | os.PathLike | Mapping | None, flag: str) -> Mapping | None:
    """Give a study result: the mapping itself, or the JSON file's content."""
    if value is None or isinstance(value, Mapping):
        return value
    path = Path(value)
    try:
        loaded = json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise ReportError(f"{path} ({flag}): not valid JSON at line {exc.lineno}; expected the JSON the study "
                          f"command writes.") from exc
    except UnicodeDecodeError as exc:
        raise ReportError(f"{path} ({flag}): is not UTF-8 text (byte {exc.start}); expected the JSON the study "
                          f"command writes.") from exc
    except OSError as exc:
        raise ReportError(f"{path} ({flag}): cannot be read ({exc.strerror or exc}); expected the JSON the study "
                          f"command writes.") from exc
    if not isinstance(loaded, Mapping):
        raise ReportError(f"{path} ({flag}): holds a {type(loaded).__name__}; expected a JSON object.")
    check_stamp(loaded, f"{path} ({flag})")
    return {k: v for k, v in loaded.items() if k != "written_by"}


def _read_tracks(path: str | os.PathLike) -> pd.DataFrame:
    """Read ball tracks (Parquet or CSV, the TT3D layout)."""
    path = Path(path)
    if path.suffix.lower() in (".parquet", ".pq"):
        return pd.read_parquet(path)
    if path.suffix.lower() == ".csv":
        return pd.read_csv(path)
    raise ReportError(f"{path} (--tracks): unknown file type '{path.suffix}'; expected .parquet or .csv.")

"""Regenerate docs/gallery.md, docs/figures/*.png and docs/report_screenshot.png from simulated data.

    .venv/bin/python analysis/gallery.py [--seed 7]

Simulates the built-in scenarios 'paper' (experts who plan ahead, naive players) and
'styles' (three groups of players with different rewards) with a fixed seed, fits the
players, runs straightforward versions of the horizon, skill and style studies
(``analysis/gallery_studies.py``), draws every report figure and renders the report
page in headless Chromium for the screenshot (skipped, saying so, without Chromium).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
import warnings
from pathlib import Path

import pingpong_irl as pp
from pingpong_irl.irl import make_estimator
from pingpong_irl.report import (
    availability_figure,
    build_report,
    cell_map_figure,
    coassignment_figure,
    example_rallies,
    horizon_figure,
    rally_figure,
    save_png,
    skill_figure,
    style_map_figure,
    weights_figure,
)
from pingpong_irl.report.browser import find_chromium, render
from pingpong_irl.report.fits import receiver_hand
from pingpong_irl.sim import builtin_scenario

sys.path.insert(0, str(Path(__file__).resolve().parent))
from gallery_studies import horizon_study, skill_study, style_study  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
DOCS = REPO / "docs"
FIGURES = DOCS / "figures"
BOOTSTRAP = 50


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=7, help="simulation seed (default 7)")
    args = parser.parse_args()
    started = time.perf_counter()
    FIGURES.mkdir(parents=True, exist_ok=True)
    warnings.simplefilter("ignore")

    paper = pp.simulate(builtin_scenario("paper"), seed=args.seed, n_jobs=2, tracks=True)
    strokes, tracks = paper.strokes, paper.tracks
    experts = ["expert_1", "expert_2"]
    novices = [f"naive_{i}" for i in range(1, 6)]
    shown = ["expert_1", "expert_2", "naive_1", "opponent"]
    fits = {p: pp.RelativeEntropyIRL(horizon=1, bootstrap=BOOTSTRAP, random_state=0).fit(strokes, [p]).result_
            .to_dict() for p in shown}
    group = {m.upper(): make_estimator(m, horizon=1, bootstrap=BOOTSTRAP, random_state=0)
             .fit(strokes, experts, novices).result_.to_dict() for m in ("re", "mms", "mmg")}
    horizons = horizon_study(strokes, experts, novices)
    skill = skill_study(strokes, experts, novices)

    styles = pp.simulate(builtin_scenario("styles"), seed=args.seed, n_jobs=2).strokes
    style_players = sorted(p for p in styles["hitter"].astype(str).unique() if p[-1].isdigit())
    style_fits = {p: pp.RelativeEntropyIRL(horizon=1, random_state=0).fit(styles, [p]).result_.to_dict()
                  for p in style_players}
    clusters = style_study(style_fits, seed=args.seed)

    with tempfile.TemporaryDirectory() as tmp:
        tracks.to_parquet(Path(tmp) / "tracks.parquet")
        tt3d, tt3d_report = pp.load_tt3d(Path(tmp) / "tracks.parquet")
    no_positions = strokes.drop(columns=[c for c in strokes.columns if c.startswith("receiver_")
                                         and c != "receiver_handedness"])
    availability = {
        "simulator": {**pp.compute_features(strokes).report(), "strokes": len(strokes)},
        "simulator, receiver positions removed": {**pp.compute_features(no_positions).report(),
                                                  "strokes": len(no_positions)},
        "tt3d loader on simulated tracks": tt3d_report.to_dict(),
    }

    rally = example_rallies(strokes, 2)[1]  # the long one: more strokes to see
    figures = {
        "weights": weights_figure({p: {"RE, H = 1": f} for p, f in fits.items()}),
        "weights_methods": weights_figure({"experts vs naive": group}),
        "cells": cell_map_figure({p: fits[p] for p in shown[:3]},
                                 handedness={p: receiver_hand(strokes, p) for p in shown}),
        "horizons": horizon_figure(horizons),
        "skill": skill_figure(skill),
        "coassignment": coassignment_figure(clusters),
        "styles": style_map_figure(style_fits, clusters["assignments"], k_posterior=clusters["k_posterior"]),
        "rally_strokes": rally_figure(strokes, *rally),
        "rally_tracks": rally_figure(strokes, *rally, tracks),
        "availability": availability_figure(availability),
    }
    for name, figure in figures.items():
        save_png(figure, FIGURES / f"{name}.png")

    screenshot = _screenshot(strokes, tracks, experts, novices, horizons, skill)
    (DOCS / "gallery.md").write_text(_gallery(args.seed, strokes, styles, skill, horizons, clusters, rally,
                                              tt3d_report, screenshot), encoding="utf-8")
    print(f"gallery: {len(figures)} figures -> {FIGURES.relative_to(REPO)}, "
          f"{time.perf_counter() - started:.0f} s")


def _screenshot(strokes, tracks, experts, novices, horizons, skill) -> str | None:
    """Render the report of the paper simulation and screenshot it; give the reason when Chromium is absent."""
    if find_chromium() is None:
        return "Chromium not found: the screenshot was not regenerated"
    report = build_report(strokes, name="paper simulation", experts=experts, novices=novices,
                          players=[*experts, "naive_1", "naive_2"], tracks=tracks, horizons=horizons,
                          classify=skill, bootstrap=BOOTSTRAP)
    with tempfile.TemporaryDirectory() as tmp:
        page = Path(tmp) / "index.html"
        page.write_text(report.html, encoding="utf-8")
        rendered = render(page, screenshot=DOCS / "report_screenshot.png", width=1280, height=4000)
    if rendered.console:
        raise SystemExit(f"gallery: the page logged console messages: {rendered.console}")
    return None


def _gallery(seed, strokes, styles, skill, horizons, clusters, rally, tt3d_report, screenshot_note) -> str:
    """Give the gallery page's Markdown."""
    picks = {name: block["best_horizon"] for name, block in horizons.items()}
    lines = [
        "# Figure gallery",
        "",
        "Every figure of the feature preference report (`pingpong-irl report`), drawn from simulated data by",
        f"`analysis/gallery.py --seed {seed}` (regenerate with `.venv/bin/python analysis/gallery.py`). The paper",
        f"scenario gives {len(strokes)} strokes; the styles scenario {len(styles)}. The horizon, skill and style",
        "results come from straightforward versions of those studies in `analysis/gallery_studies.py`",
        "(RE held-out likelihood on half the rallies; leave-one-player-out MMS scores; a Dirichlet-process",
        "Gaussian mixture over per-player weights), in the result shapes the study commands write.",
        "",
        "## The report page",
        "",
        "![The report page in headless Chromium](report_screenshot.png)" if screenshot_note is None else
        f"(screenshot: {screenshot_note})",
        "",
        "## Weights with intervals, per player and method",
        "",
        "Each player fitted alone (RE, sampled alternatives, H = 1, "
        f"{BOOTSTRAP} rally-bootstrap resamples). Filled: the 95 % interval excludes 0; hollow grey: it covers 0.",
        "",
        "![weights](figures/weights.png)",
        "",
        "The experts against the naive players with each method:",
        "",
        "![weights per method](figures/weights_methods.png)",
        "",
        "## Table-cell preferences over the receiver's half",
        "",
        "Seen from the hitter's end: net at the bottom, forehand on the hitter's left for a right-handed receiver.",
        "",
        "![cells](figures/cells.png)",
        "",
        "## Horizon curves",
        "",
        "Picked horizon per feature set (null: not distinguishable): "
        + ", ".join(f"{k}: {v if v is not None else 'none'}" for k, v in picks.items()) + ". "
        "On this scenario the held-out likelihood of RE is a diagnostic, not a measurement of planning depth:",
        "its lead at longer horizons comes largely from the continuation model (see the README on held-out",
        "likelihood and the demo).",
        "",
        "![horizons](figures/horizons.png)",
        "",
        "## Skill scores",
        "",
        f"Leave-one-player-out accuracy {skill['accuracy']:.2f}, AUC {skill['auc']:.2f}.",
        "",
        "![skill](figures/skill.png)",
        "",
        "## Style clusters",
        "",
        f"{clusters['n_clusters']} clusters (MAP) over {len(clusters['assignments'])} players of the styles scenario: "
        + "; ".join(f"{label}: " + ", ".join(p for p, c in clusters["assignments"].items() if c == label)
                    for label in sorted(set(clusters["assignments"].values()))) + ".",
        "",
        "![co-assignment](figures/coassignment.png)",
        "",
        "![styles](figures/styles.png)",
        "",
        "## Example rally",
        "",
        f"Rally {rally[1]} of {rally[0]}, from its stroke rows and from the simulated ball track:",
        "",
        "![rally from strokes](figures/rally_strokes.png)",
        "",
        "![rally from tracks](figures/rally_tracks.png)",
        "",
        "## What each dataset can and cannot supply",
        "",
        f"The TT3D loader read {tt3d_report.rows_read} track samples of the simulation into {tt3d_report.strokes} "
        "strokes; removing the receiver columns shows what a source without player positions loses.",
        "",
        "![availability](figures/availability.png)",
        "",
    ]
    return "\n".join(lines)


if __name__ == "__main__":
    main()

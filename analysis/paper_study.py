"""The source study on the built-in paper scenario: regenerates docs/paper_study.md, docs/gallery.md and their figures.

Runs the main job (:func:`pingpong_irl.report.demo.write_demo`: simulate ``paper``, every
method at H = 1–3, the horizon study per player, the skill study, style clustering, the
report) into a temporary folder, then copies the report's figures to ``docs/figures/``,
screenshots the page in headless Chromium (``docs/report_screenshot.png``; skipped, saying
so, without Chromium) and writes the two pages from the demo's own JSON.

    python analysis/paper_study.py [--scenario paper] [--seed N] [--quick] [--n-jobs 2]
"""

from __future__ import annotations

import argparse
import json
import shutil
import tempfile
from pathlib import Path

from pingpong_irl.report.browser import find_chromium, render
from pingpong_irl.report.demo import write_demo

REPO = Path(__file__).resolve().parents[1]
DOCS = REPO / "docs"
FIGURES = {  # file: (section title, caption)
    "weights.png": ("Weights with intervals, per player", "Each player fitted alone (RE, sampled alternatives). "
                    "Filled: the 95 % interval excludes 0; hollow grey: it covers 0 (the data cannot tell its sign)."),
    "weights_1.png": ("Weights with intervals, per player", "Each player fitted alone (RE, sampled alternatives), "
                      "four players per panel. Filled: the 95 % interval excludes 0; hollow grey: it covers 0 (the "
                      "data cannot tell its sign)."),
    "weights_2.png": ("", "The other players."),
    "weights_experts.png": ("The experts against the naive players, per method",
                            "RE, MMS and MMG on the same strokes, with intervals."),
    "cells.png": ("Table-cell preferences over the receiver's half",
                  "Seen from the hitter's end: net at the bottom; hatched cells cannot be told from the average."),
    "horizons.png": ("Horizon curves", "Held-out log-likelihood per shot, reward difference and AUC against the "
                     "horizon, per player (features that stand for future value left out)."),
    "skill.png": ("Skill scores", "Each player's leave-one-player-out score with its interval, and the threshold."),
    "coassignment.png": ("Style clusters: posterior co-assignment", "How often two players share a cluster."),
    "styles.png": ("Players placed by style", "The first two principal components of the players' weights."),
    "rally_1.png": ("Example rallies", "A rally of typical length, from above and from the side."),
    "rally_2.png": ("", "A long rally."),
    "rally_3.png": ("", "A rally won outright."),
    "availability.png": ("What the data can and cannot supply", "Each feature the stroke table supports or not."),
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="paper")
    parser.add_argument("--seed", type=int, default=None)
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--n-jobs", type=int, default=2)
    parser.add_argument("--docs", type=Path, default=DOCS)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "demo"
        text = write_demo(out, scenario=args.scenario, seed=args.seed, quick=args.quick, n_jobs=args.n_jobs)
        summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
        figures = args.docs / "figures"
        figures.mkdir(parents=True, exist_ok=True)
        for old in FIGURES:  # this script's figures only (other studies keep theirs here too)
            (figures / old).unlink(missing_ok=True)
        drawn = sorted(p.name for p in (out / "figures").glob("*.png"))
        for name in drawn:
            shutil.copyfile(out / "figures" / name, figures / name)
        note = None
        if find_chromium() is None:
            note = "Chromium not found: the screenshot was not regenerated"
        else:
            rendered = render(out / "index.html", screenshot=args.docs / "report_screenshot.png", width=1280,
                              height=4000)
            if rendered.console:
                raise SystemExit(f"paper_study: the page logged console messages: {rendered.console}")
    command = "python analysis/paper_study.py" + (" --quick" if args.quick else "")
    (args.docs / "gallery.md").write_text(_gallery(drawn, summary, note, command), encoding="utf-8")
    (args.docs / "paper_study.md").write_text(_study(text, summary, command), encoding="utf-8")
    print(f"wrote {args.docs / 'paper_study.md'}, {args.docs / 'gallery.md'} and {len(drawn)} figures")


def _gallery(drawn: list[str], summary: dict, note: str | None, command: str) -> str:
    lines = ["# Figure gallery", "",
             "Every figure of the report (`pingpong-irl report`, `pingpong-irl demo`), as the main job draws them on",
             f"the simulated {summary['scenario']} study ({summary['simulation'].get('strokes', '?')} strokes). "
             f"Generated by `{command}`; do not edit by hand. What the study finds is in",
             "[paper_study.md](paper_study.md).", "", "## The report page", "",
             "![The report page in headless Chromium](report_screenshot.png)" if note is None else f"({note})", ""]
    for name in [n for n in FIGURES if n in drawn] + [n for n in drawn if n not in FIGURES]:
        title, caption = FIGURES.get(name, (name, ""))
        if title:
            lines += [f"## {title}", ""]
        lines += [caption, "", f"![{name[:-4]}](figures/{name})", ""]
    return "\n".join(lines)


def _study(text: str, summary: dict, command: str) -> str:
    rewards = summary["rewards"]["experts_against_novices"]
    horizons = sorted({h for table in rewards.values() for h in table})
    lines = ["# The source study on the simulated paper scenario", "",
             f"Generated by `{command}`; do not edit by hand. The main job (`pingpong-irl demo`) on the built-in",
             f"`{summary['scenario']}` scenario: experts {', '.join(summary['experts'])} against the naive players "
             f"{', '.join(summary['novices'])}. The simulation knows every player's reward and horizon, so every",
             "answer below is checked against the truth. How long the main job takes, from an empty cache and "
             "warm: `benchmarks/demo.py` (`benchmarks/results/demo_*.json`).", "", "## What the coach reads", "", "```",
             "\n".join(line if not line.startswith("Report: ") else "Report: demo-output/index.html"
                       for line in text.strip().splitlines()), "```", "",
             "## How well the experts' reward is recovered, per method and horizon", "",
             "Cosine of the learned to the true reward (standardised, cells centred; 1 is perfect), the experts "
             "fitted together against the naive players:", "",
             "| method | " + " | ".join(horizons) + " |", "|---|" + "---|" * len(horizons)]
    for method, table in rewards.items():
        lines.append(f"| {method.upper()} | " + " | ".join(f"{table.get(h, float('nan')):+.2f}" for h in horizons)
                     + " |")
    lines += ["", "Each expert alone (RE at its true horizon):", "", "| expert | H | cosine | strongest weights |",
              "|---|---|---|---|"]
    for expert, alone in summary["rewards"]["experts_alone"].items():
        strongest = ", ".join([f"{k} {v:+.2f}" for k, v in alone["strongest_per_std"].items() if v][:3]) or "none"
        lines.append(f"| {expert} | {alone['horizon']} | {alone['cosine_to_truth']:+.2f} | {strongest} |")
    lines += ["", "## How far ahead each player plans", "",
              "| player | true H | picked | reason |", "|---|---|---|---|"]
    for player, found in summary["horizons"].items():
        picked = "cannot tell" if found["best_horizon"] is None else found["best_horizon"]
        lines.append(f"| {player} | {found['true_horizon']} | {picked} | {found['reason']} |")
    if summary.get("classify"):
        c = summary["classify"]
        lines += ["", "## Expert or novice", "", f"Leave-one-player-out accuracy {c['accuracy']:.2f}, AUC "
                  f"{c['auc'] if c['auc'] is None else round(c['auc'], 2)}.", ""]
    if summary.get("cluster"):
        k = summary["cluster"]
        lines += ["", "## Styles", "", f"{k.get('n_clusters')} styles found: " + "; ".join(
            f"{label}: " + ", ".join(p for p, c in k["assignments"].items() if c == label)
            for label in sorted(set(k["assignments"].values()), key=str)) + "."]
    steps = ", ".join(f"{k} {v}" for k, v in summary["timings_s"].items())
    lines += ["", f"Timings of each step when it was computed [s]: {steps}."]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main()

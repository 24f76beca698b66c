"""Expert or novice on real players: regenerates the real-data part of docs/skill.md.

Sony Ace (robot against humans): the professionals ``Pro 1`` and ``Pro 2`` against the
elite amateurs ``Elite A``–``E``, leave one player out, with ``pingpong-irl classify`` at
its defaults (MMS and MMG joined, H = 1) and with MMS, MMG, RE and MMS at H = 2 beside it;
the robot is their common opponent and no label. Lyon (hand-annotated professional
matches): each file's players are scored with ``--unknown`` by the model of every labelled
Sony player, on the features both datasets supply (a feature one of them lacks cannot enter
a reward the other is scored with); the Sony figures on that same feature set are given beside them, and a
placement-only variant (without ``won`` and ``lost``) shows what the outcomes carry.

    python analysis/skill_realdata.py [--data ../shared/data] [--out docs/skill.md]
"""

from __future__ import annotations

import argparse
import json
import re
import sys
import tempfile
from pathlib import Path

import pandas as pd
from rewards_realdata import load, run

from pingpong_irl.features import compute_features
from pingpong_irl.fileio import replace_block
from pingpong_irl.strokes import read_strokes, write_strokes

REPO = Path(__file__).resolve().parents[1]
BEGIN = "<!-- begin realdata (analysis/skill_realdata.py) -->"
END = "<!-- end realdata (analysis/skill_realdata.py) -->"
EXPERTS = ("Pro 1", "Pro 2")
NOVICES = ("Elite A", "Elite B", "Elite C", "Elite D", "Elite E")
SONY_SETTINGS = {"MMS+MMG, H = 1 (defaults)": [], "MMS, H = 1": ["--method", "mms"], "MMG, H = 1": ["--method", "mmg"],
                 "RE, H = 1": ["--method", "re"], "MMS, H = 2": ["--method", "mms", "--horizon", "2"]}
LYON = {"Lebrun vs Ma Long, 2024 (enriched)": "ALEXIS-LEBRUN_vs_MA-LONG_annotation_enrichi2.csv",
        "Lebrun vs Jorgic (no tracking)": "ALEXIS-LEBRUN_vs_DARKO-JORGIC_annotation.csv",
        "Macao 2022 (zones)": "2022_macao_china_annotation_all.csv"}
OUTCOMES = ("won", "lost")


def classify(strokes: Path, work: Path, name: str, extra: list[str]) -> tuple[dict | None, str]:
    """Run ``pingpong-irl classify`` on the Sony labels; give its JSON (or None) and what it said."""
    out = work / f"{name}.json"
    code, said = run(["classify", str(strokes), "--experts", ",".join(EXPERTS), "--novices", ",".join(NOVICES),
                      "--json", str(out), "--quiet", "--force", *extra])
    return (json.loads(out.read_text()) if code == 0 else None), said


def available(path: Path) -> set[str]:
    """Give the features a loaded table supplies for most of its strokes."""
    values = compute_features(read_strokes(path)).values
    return {c for c in values.columns if values[c].notna().mean() > 0.5}


def _ci(values) -> str:
    return "—" if values is None else f"[{values[0]:.2f}, {values[1]:.2f}]"


def figures_row(label: str, result: dict) -> str:
    """Give one table row: each classifier's accuracy and AUC with their intervals."""
    cells = []
    for block in (result, result["baselines"]["statistics"], result["baselines"]["reward difference"]):
        cells.append(f"{block['accuracy']:.2f} {_ci(block['accuracy_ci'])}")
        cells.append("—" if block["auc"] is None else f"{block['auc']:.2f} {_ci(block['auc_ci'])}")
    return f"| {label} | " + " | ".join(cells) + " |"


def player_rows(result: dict) -> list[str]:
    """Give the per-player table of one study: IRL score, interval, call and confidence, and the baselines' calls."""
    lines = ["| player | label | IRL score | 95 % interval | IRL call (sure) | statistics call | "
             "reward-difference call |", "|---|---|---|---|---|---|---|"]
    for player, row in result["players"].items():
        others = [result["baselines"][b]["players"][player]["predicted"] for b in ("statistics", "reward difference")]
        lines.append(f"| {player} | {row['label']} | {row['score']:+.3f} | {_ci(row['score_ci'])} | "
                     f"{row['predicted']} ({row['confidence']:.2f}) | {others[0]} | {others[1]} |")
    return lines


def sony_part(sony: Path, work: Path) -> tuple[list[str], dict | None]:
    header = ["| setting | IRL accuracy [95 %] | IRL AUC [95 %] | statistics accuracy | statistics AUC | "
              "reward-difference accuracy | reward-difference AUC |", "|---|---|---|---|---|---|---|"]
    rows, default = [], None
    for label, extra in SONY_SETTINGS.items():
        result, said = classify(sony, work, re.sub(r"\W+", "_", label), extra)
        if result is None:
            rows.append(f"| {label} | {said} | | | | | |")
            continue
        default = default or result
        rows.append(figures_row(label, result))
    if default is None:
        return ["Sony Ace could not be classified: every setting failed (see the table).", "", *header, *rows], None
    top = sorted(default["weights"].items(), key=lambda kv: -abs(kv[1]["per_std"]))[:5]
    reason = ", ".join(f"{k} {w['per_std']:+.2f}" + ("" if w["ci"] is None else f" {_ci(w['ci'])}")
                       for k, w in top)
    return [f"**{default['labels_note']}.** Every figure below rests on seven players.", "", *header, *rows, "",
            "Per player at the defaults (score: held-out mean reward minus its fold's threshold; expert above 0):",
            "", *player_rows(default), "",
            f"What sets the professionals apart (defaults, fitted on all seven, per std, 95 % rally-bootstrap "
            f"interval): {reason}."], default


def lyon_part(data: Path, sony: Path, sony_features: set[str], work: Path) -> list[str]:
    lines = []
    for label, name in LYON.items():
        path, said = load("lyon", [data / "lyon" / name], work, re.sub(r"\W+", "_", label))
        if path is None:
            lines += [f"- {label}: not loaded ({said})."]
            continue
        lyon_features = available(path)
        shared = sorted(sony_features & lyon_features)
        missing = sorted(sony_features - lyon_features)
        players = sorted(read_strokes(path)["hitter"].astype(str).unique())
        lines += ["", f"#### {label}", "",
                  f"Players: {', '.join(players)}. Features both supply ({len(shared)}): {', '.join(shared)}. "
                  f"Sony features this file lacks: {', '.join(missing) or 'none'}; Lyon features Sony lacks: "
                  f"{', '.join(sorted(lyon_features - sony_features)) or 'none'}."]
        if not shared:
            lines.append("No shared feature: a Sony-trained reward cannot score these strokes.")
            continue
        combined = work / f"sony_plus_{path.stem}.parquet"
        write_strokes(pd.concat([read_strokes(sony), read_strokes(path)], ignore_index=True), combined, force=True)
        table = ["| features | Sony IRL accuracy [95 %] | Sony IRL AUC | " +
                 " | ".join(f"{p}: IRL score [95 %], call (sure)" for p in players) + " | statistics calls |",
                 "|---|---|---|" + "---|" * len(players) + "---|"]
        for variant, features in (("shared", shared), ("placement only", [f for f in shared if f not in OUTCOMES])):
            if not features:
                continue
            result, said = classify(combined, work, f"{path.stem}_{variant}",
                                    ["--features", ",".join(features), "--unknown", ",".join(players)])
            if result is None:
                table.append(f"| {variant} | {said} |" + " |" * (len(players) + 2))
                continue
            calls = []
            for p in players:
                row = result["unknown"][p]
                calls.append("no usable stroke" if row["score"] is None else f"{row['score']:+.3f} "
                             f"{_ci(row['score_ci'])}, {row['predicted']} ({row['confidence']:.2f})")
            stats = result["baselines"]["statistics"]["unknown"]
            table.append(f"| {variant} ({len(features)}) | {result['accuracy']:.2f} {_ci(result['accuracy_ci'])} | "
                         f"{result['auc']:.2f} | " + " | ".join(calls) + " | " +
                         ", ".join(f"{p} {stats[p]['predicted']}" for p in players) + " |")
        lines += ["", *table]
    return lines


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=REPO.parent / "shared" / "data")
    parser.add_argument("--out", type=Path, default=REPO / "docs" / "skill.md")
    args = parser.parse_args()
    if not (args.data / "sony_ace" / "match_data.csv").is_file():
        sys.exit(f"{args.data}: no sony_ace/match_data.csv; expected the shared real-data folder (see its README).")
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        sony, said = load("sony-ace", [args.data / "sony_ace" / "match_data.csv"], work, "sony")
        if sony is None:
            body = [f"Sony Ace could not be loaded: {said}"]
        else:
            sony_lines, _ = sony_part(sony, work)
            body = ["Generated by `analysis/skill_realdata.py`; do not edit by hand.", "",
                    "### Sony Ace: professionals against elite amateurs, leave one player out", "", *sony_lines, "",
                    "### Lyon professionals scored by the Sony-trained model (`--unknown`)", "",
                    "The model is fitted on every labelled Sony player, on the features both tables supply; the "
                    "Sony accuracy beside it is the leave-one-player-out figure on that same feature set.",
                    *lyon_part(args.data, sony, available(sony), work)]
    replace_block(args.out, BEGIN, END, body)
    print("\n".join(body))




if __name__ == "__main__":
    main()

"""Default fits on every recorded dataset, as a new user runs them: regenerates the real-data part of docs/rewards.md.

Each dataset is loaded with ``pingpong-irl load`` and fitted with ``pingpong-irl infer``
at its defaults (RE, MMS and MMG; H = 1 and 2); the figures are read from the JSON the
command writes. Sony Ace: every player fitted alone, with the signs of ``won`` and ``lost``
and a rally bootstrap (``--bootstrap 50``) that marks the weights whose interval covers 0;
Lyon (the enriched file, the older schema with player distances,
the one without tracking, the Macao zones file), TT3D and PaLSim: the exit code and what
was learned, or the one-sentence reason the command gives.

    python analysis/rewards_realdata.py [--data ../shared/data] [--out docs/rewards.md]
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import re
import tempfile
import warnings
from pathlib import Path

from pingpong_irl.cli import main as cli
from pingpong_irl.fileio import replace_block

REPO = Path(__file__).resolve().parents[1]
BEGIN, END = "<!-- begin realdata (analysis/rewards_realdata.py) -->", "<!-- end realdata -->"
SONY_BOOTSTRAP = ("--bootstrap", "50", "--n-jobs", "1")
"""The Sony fits' rally bootstrap: about 100 choice sets per human player, so the intervals say which signs hold."""
SONY_PLAYERS = ("robot", "Elite A", "Elite B", "Elite C", "Elite D", "Elite E", "Pro 1", "Pro 2")
LYON = {"Lyon enriched (Lebrun vs Ma Long, 2024)": "ALEXIS-LEBRUN_vs_MA-LONG_annotation_enrichi2.csv",
        "Lyon with player distances (Lebrun vs Ma Long)": "ALEXIS-LEBRUN_vs_MA-LONG_annotation.csv",
        "Lyon without tracking (Lebrun vs Jorgic)": "ALEXIS-LEBRUN_vs_DARKO-JORGIC_annotation.csv",
        "Lyon Macao zones (2022)": "2022_macao_china_annotation_all.csv"}


def run(argv: list[str]) -> tuple[int, str]:
    """Run the command line; give its exit code and what it printed to stderr (the one-sentence reason)."""
    err, out = io.StringIO(), io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out), warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        code = cli(argv)
    notes = sorted({str(x.message) for x in w})
    return code, " ".join([err.getvalue().strip(), *notes]).strip()


def load(fmt: str, paths: list[Path], work: Path, name: str) -> tuple[Path | None, str]:
    out = work / f"{name}.parquet"
    code, said = run(["load", fmt, *map(str, paths), "--out", str(out), "--quiet", "--force"])
    return (out if code == 0 else None), said


def players_of(path: Path) -> list[str]:
    import pandas as pd

    return sorted(pd.read_parquet(path, columns=["hitter"])["hitter"].astype(str).unique())


def infer(strokes: Path, method: str, horizon: int, experts: list[str], work: Path, per_player: bool = False,
          extra: tuple[str, ...] = ()):
    """Fit at the defaults (plus ``extra`` arguments); give (exit code, JSON or None, what it said)."""
    out = work / f"{strokes.stem}_{method}_{horizon}.json"
    argv = ["infer", str(strokes), "--method", method, "--horizon", str(horizon), "--experts", ",".join(experts),
            "--json", str(out), "--quiet", "--force"]
    code, said = run(argv + (["--per-player"] if per_player else []) + list(extra))
    return code, (json.loads(out.read_text()) if code == 0 else None), said


def _signs(weights: dict) -> str:
    if "won" not in weights or "lost" not in weights:
        return "won or lost left out (see the fit's notes)"
    won, lost = weights["won"]["raw"], weights["lost"]["raw"]
    mark = lambda f: "?" if weights[f]["uncertain"] else ""  # noqa: E731
    verdict = "won > lost" if won > lost else "**won ≤ lost**"
    return f"{won:+.2f}{mark('won')} / {lost:+.2f}{mark('lost')} ({verdict})"


def sony_table(data: Path, work: Path) -> list[str]:
    path, said = load("sony-ace", [data / "sony_ace" / "match_data.csv"], work, "sony")
    if path is None:
        return [f"Sony Ace could not be loaded: {said}"]
    lines = ["| player | choice sets | RE won / lost | MMS won / lost | MMG won / lost |", "|---|---|---|---|---|"]
    check = {}
    for player in SONY_PLAYERS:
        cells, sets = [], ""
        for method in ("re", "mms", "mmg"):
            code, result, said = infer(path, method, 1, [player], work, extra=SONY_BOOTSTRAP)
            if result is None:
                cells.append(f"exit {code}: {said}")
                continue
            cells.append(_signs(result["weights"]))
            if method == "re":
                sets = result["diagnostics"].get("n_windows", "")
                check = result["diagnostics"].get("alternatives", {}).get("flight_model_check", check)
        lines.append(f"| {player} | {sets} | " + " | ".join(cells) + " |")
    if check:
        lines += ["", f"Flight-model check (RE, last player): recorded launches land a median "
                      f"{check['median_landing_error_m']:.2f} m from their recorded bounces "
                      f"({check['landings_compared']} compared; launches trusted within {check['tolerance_m']} m), "
                      f"so every Sony fit draws elevations within the recorded range and says so."]
    return lines


def other_tables(data: Path, work: Path) -> list[str]:
    datasets = {label: ("lyon", [data / "lyon" / name]) for label, name in LYON.items()}
    datasets["TT3D"] = ("tt3d", [data / "tt3d"])
    datasets["PaLSim"] = ("palsim", sorted((data / "palsim").glob("20*.json")))
    lines = ["| dataset | method | H | exit | non-zero weights | largest (per std) | note |",
             "|---|---|---|---|---|---|---|"]
    for label, (fmt, paths) in datasets.items():
        path, said = load(fmt, paths, work, re.sub(r"\W+", "_", label))
        if path is None:
            lines.append(f"| {label} | load | | 1 | | | {said} |")
            continue
        experts = players_of(path)[:1]
        for method in ("re", "mms", "mmg"):
            for horizon in (1, 2):
                code, result, said = infer(path, method, horizon, experts, work)
                if result is None:
                    lines.append(f"| {label} | {method} | {horizon} | {code} | | | {said} |")
                    continue
                weights = {k: v["per_std"] for k, v in result["weights"].items()}
                nonzero = sum(abs(v) > 1e-6 for v in weights.values())
                top = sorted(weights, key=lambda k: -abs(weights[k]))[:3]
                largest = ", ".join(f"{k} {weights[k]:+.2f}" for k in top)
                diagnostics = result["diagnostics"]
                notes = [*diagnostics.get("warnings", []), *(
                    [f"left out as mostly missing: {', '.join(diagnostics['left_out_mostly_missing'])}"]
                    if diagnostics.get("left_out_mostly_missing") else [])]
                more = f" (+{len(notes) - 1} more in the JSON's diagnostics)" if len(notes) > 1 else ""
                note = (notes[0] + more).replace("|", "/") if notes else ""
                lines.append(f"| {label} ({experts[0]}) | {method} | {horizon} | {code} | {nonzero}/{len(weights)} | "
                             f"{largest} | {note} |")
    return lines




def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=REPO.parent / "shared" / "data")
    parser.add_argument("--out", type=Path, default=REPO / "docs" / "rewards.md")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        body = ["Generated by `analysis/rewards_realdata.py`; do not edit by hand. `?` marks a weight whose "
                "bootstrap interval covers 0 (no interval without `--bootstrap`).", "",
                "### Sony Ace: every player fitted alone (defaults, H = 1, `--experts <player> --bootstrap 50`, "
                "others as baseline)",
                "", *sony_table(args.data, work), "",
                "### Lyon, TT3D and PaLSim: default fits of the first player", "", *other_tables(args.data, work)]
    replace_block(args.out, BEGIN, END, body)
    print("\n".join(body))


if __name__ == "__main__":
    main()

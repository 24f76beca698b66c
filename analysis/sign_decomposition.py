"""Why a simulated player's learned won and lost can get the wrong signs: oracle swaps on one player of the grid.

The player of ``benchmarks/irl_recovery.py``'s grid (default ``paper.toml``'s naive_1, the one
player whose signs failed) plays the skilled opponent; its first 1,000 strokes are fitted at
H = 1 by RE, MMS and MMG with sampled alternatives (the grid's simulations and fits, so the
default row is the grid's). Each swap changes one ingredient:

* **winner trees without the launch elevation** (by default the elevation is a winner input
  when launches are trusted);
* **planner's odds, every candidate**: the player's own P(won) and P(lost) of the alternatives
  and the latent aims (one model for all of them), instead of the cross-fitted outcome model;
* **planner's won** / **planner's lost**: only one of the two odds;
* **planner's odds, alternatives only**: the latent aims keep the learned odds (two models);
* **proposal**: the planner's speed cap for the alternatives;
* **intended shots**: every shot as it was aimed (no execution error), one candidate each;
* **landing as one candidate**: no latent aims, the observed shot where it came down;
* **latent aims at the true error**: the latent aims drawn with the planner's execution error;
* **ε = 0** (RE only).

Gives, per swap, method and seed, the learned ``won`` and ``lost`` per standard deviation and
raw, and writes the summary into docs/rewards.md (between its markers) and every row into
``benchmarks/results/sign_decomposition.json``.

    python analysis/sign_decomposition.py [--player naive_1] [--seeds 5] [--out docs/rewards.md]
"""

from __future__ import annotations

import argparse
import contextlib
import importlib.util
import json
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
from reward_decomposition import Planner, as_intended, forget_fits, oracle_outcomes, oracle_proposal

from pingpong_irl import MaxMarginGameIRL, MaxMarginStateIRL, RelativeEntropyIRL, reward_cosine
from pingpong_irl.fileio import replace_block
from pingpong_irl.irl import ShotSampler, outcomes
from pingpong_irl.sim import load_scenario
from pingpong_irl.sim.planning import MODEL_ERROR, error_std

REPO = Path(__file__).resolve().parents[1]
BEGIN, END = "<!-- begin signs (analysis/sign_decomposition.py) -->", "<!-- end signs -->"
METHODS = {"re": RelativeEntropyIRL, "mms": MaxMarginStateIRL, "mmg": MaxMarginGameIRL}
STROKES = 1000


def grid():
    """Give the recovery benchmark's module (its simulations, cache and scenario files)."""
    spec = importlib.util.spec_from_file_location("irl_recovery", REPO / "benchmarks" / "irl_recovery.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@contextlib.contextmanager
def winner_trees_without_elevation():
    """Learn the winner trees without the launch elevation, also where launches are trusted."""
    before = outcomes.LAUNCH_INPUTS
    outcomes.LAUNCH_INPUTS = tuple(name for name in before if name != "angle_elevation")
    try:
        yield
    finally:
        outcomes.LAUNCH_INPUTS = before


@contextlib.contextmanager
def true_error(planner: Planner):
    """Draw the latent aims with the planner's execution error at each stroke (the kernel's σ)."""
    learned = outcomes.OutcomeModel.sigma

    def sigma(self, stroke_shots, rows, speed):
        if speed.shape[1] != 1:  # the failure model's σ of candidates: unchanged
            return learned(self, stroke_shots, rows, speed)
        comfort = stroke_shots.strokes.iloc[rows]["comfort"].to_numpy(dtype=float)[:, None]
        return np.hypot(error_std(planner.hitter, speed, comfort, stroke_shots.hit[rows, 2:3]), MODEL_ERROR)

    outcomes.OutcomeModel.sigma = sigma
    try:
        yield
    finally:
        outcomes.OutcomeModel.sigma = learned


def fits(strokes, truth: dict, player: str, *, n_aims: int = 16, methods=tuple(METHODS), epsilon="auto") -> list[dict]:
    """Fit each method at H = 1 and give its cosine and learned won and lost (per std and raw)."""
    out = []
    for method in methods:
        forget_fits()
        extra = {"epsilon": epsilon} if method == "re" else {}
        est = METHODS[method](horizon=1, alternatives=ShotSampler(n_aims=n_aims), random_state=0, **extra)
        est.fit(strokes, player)
        std, learned = est.feature_scale_["std"], est.raw_weights_
        row = {"method": method, "cosine": round(reward_cosine(truth, learned, std), 3)}
        for name in ("won", "lost"):
            row[name] = round(float(learned.get(name, 0.0) * std.get(name, 0.0)), 3)
            row[f"{name}_raw"] = round(float(learned.get(name, 0.0)), 3)
        out.append(row)
    return out


def swaps(strokes, truth: dict, profile, planner: Planner) -> dict:
    """Give the fits of every swap on one simulation (see the module docstring)."""
    k, m = ShotSampler().n_alternatives, ShotSampler().n_aims
    pid = profile.id
    intended = as_intended(strokes, profile)
    out = {"default": fits(strokes, truth, pid), "ε = 0": fits(strokes, truth, pid, methods=("re",), epsilon=0.0)}
    with winner_trees_without_elevation():
        out["winner trees without the launch elevation"] = fits(strokes, truth, pid)
    for label, part, which in (("planner's odds, every candidate", "all", "both"),
                               ("planner's won, every candidate", "all", "won"),
                               ("planner's lost, every candidate", "all", "lost"),
                               ("planner's odds, alternatives only", "alternatives", "both")):
        with oracle_outcomes(planner, part, k, m, which):
            out[label] = fits(strokes, truth, pid)
    with oracle_proposal(planner):
        out["proposal"] = fits(strokes, truth, pid)
    out["intended shots"] = fits(intended, truth, pid, n_aims=0)
    out["landing as one candidate"] = fits(strokes, truth, pid, n_aims=0)
    with true_error(planner):
        out["latent aims at the true error"] = fits(strokes, truth, pid)
    return out


def summary(rows: pd.DataFrame, player: str, seeds: list[int]) -> list[str]:
    """Give the Markdown block: per swap and method, signs right, median cosine, won/lost per seed."""
    rows = rows.assign(right=(rows["won"] > 0) & (rows["lost"] < 0))
    lines = ["Generated by `analysis/sign_decomposition.py`; do not edit by hand.", "",
             f"`{player}` against the skilled opponent, its first {STROKES} strokes, H = 1, seeds "
             f"{', '.join(map(str, seeds))} of the grid; learned won / lost per std (raw in brackets) per seed.", "",
             "| swap | method | signs right | median cosine | won / lost per std (raw) by seed |",
             "|---|---|---|---|---|"]
    for (swap, method), group in rows.groupby(["swap", "method"], sort=False):
        cells = "; ".join(f"{r.won:+.2f} / {r.lost:+.2f} ({r.won_raw:+.2f} / {r.lost_raw:+.2f})"
                          for r in group.sort_values("seed").itertuples())
        lines.append(f"| {swap} | {method} | {int(group['right'].sum())} of {len(group)} | "
                     f"{group['cosine'].median():.3f} | {cells} |")
    return lines


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--player", default="naive_1")
    parser.add_argument("--file", default="paper", help="scenario file of the player (paper or styles)")
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--out", type=Path, default=REPO / "docs" / "rewards.md")
    parser.add_argument("--json", type=Path, default=REPO / "benchmarks" / "results" / "sign_decomposition.json")
    args = parser.parse_args()
    warnings.simplefilter("ignore")
    bench = grid()
    opponent = load_scenario(bench.SCENARIOS / f"{args.file}.toml").players["opponent"]
    seeds = [100 + s for s in range(args.seeds)]  # the grid's seeds
    rows = []
    for seed in seeds:
        strokes, profile = bench.simulated(args.file, args.player, False, "skilled", STROKES, seed, bench.CACHE)
        part = bench.first_strokes(strokes, profile.id, STROKES)
        for swap, results in swaps(part, dict(profile.weights), profile, Planner(profile, opponent)).items():
            rows += [{"seed": seed, "swap": swap, **r} for r in results]
            print(json.dumps(rows[-1], ensure_ascii=False), flush=True)
    table = pd.DataFrame(rows)
    args.json.write_text(json.dumps({"player": args.player, "strokes": STROKES, "rows": rows}, ensure_ascii=False,
                                    indent=0) + "\n")
    body = summary(table, args.player, seeds)
    replace_block(args.out, BEGIN, END, body)
    print("\n".join(body))


if __name__ == "__main__":
    main()

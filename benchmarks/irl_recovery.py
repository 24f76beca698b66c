"""Benchmark: how well RE, MMS and MMG recover the known reward of simulated players, over a grid of cells.

The cells: every player of ``paper.toml`` and ``styles.toml`` (their own rationality,
noise, footwork and horizon), each against the scenario's skilled opponent and against a
random feeder (rationality 0); left-handers (the left-handed players of the files and,
with ``--full``, left-handed copies of the style players); 300–3,000 expert strokes (the
first rallies of one simulation); several seeds; fitted at H = 1 and at the player's
true horizon. Per fit and method (RE, MMS, MMG; ``sampled`` alternatives and the source
study's ``players`` setting against the scenario's random player), it gives the cosine of
learned to true reward (:func:`pingpong_irl.reward_cosine`), the same without ``won`` and
``lost`` (the style cosine: large outcome weights can carry the full cosine), whether the learned ``won``
and ``lost`` have the true signs, and the share of the true top-3 features (|w|·std, cells
centred, outcomes aside) among the learned top 3; then medians per cell.

Simulations are cached on disk (``--cache``, outside the repository); the sampled
methods of one fit share the seed, so they draw the same choice sets. The default grid
is reduced so that it runs in minutes on an idle two-core machine; ``--full`` is
the grid of the requirement (five seeds, 300/1,000/3,000 strokes, every player).

    python benchmarks/irl_recovery.py [--full] [--seeds 3] [--sizes 300 800] [--n-jobs 1] [--json rows.jsonl]
    python benchmarks/irl_recovery.py --markdown docs/rewards.md --from-rows rows.jsonl
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
from joblib import Parallel, delayed

from pingpong_irl import MaxMarginGameIRL, MaxMarginStateIRL, RelativeEntropyIRL, reward_cosine
from pingpong_irl.errors import FitError
from pingpong_irl.fileio import replace_block
from pingpong_irl.irl.weights import centre_cells
from pingpong_irl.sim import load_scenario, simulate
from pingpong_irl.sim.scenario import Match
from pingpong_irl.studies.simulation_cache import _key, cache_folder

SCENARIOS = Path(__file__).resolve().parents[1] / "pingpong_irl" / "scenarios"
CACHE = cache_folder() / "recovery"
OUTCOMES = ("won", "lost")
METHODS = {
    "re": lambda h: RelativeEntropyIRL(horizon=h, random_state=0),
    "re_players": lambda h: RelativeEntropyIRL(horizon=h, alternatives="players", random_state=0),
    "mms": lambda h: MaxMarginStateIRL(horizon=h, random_state=0),
    "mms_players": lambda h: MaxMarginStateIRL(horizon=h, alternatives="players", random_state=0),
    "mmg": lambda h: MaxMarginGameIRL(horizon=h, random_state=0),
    "mmg_players": lambda h: MaxMarginGameIRL(horizon=h, alternatives="players", random_state=0),
}
REDUCED_PLAYERS = {"paper": ("expert_1", "expert_2", "naive_1"), "styles": ("attacker_1", "placer_1", "jammer_1")}


def grid_players(full: bool) -> list[tuple[str, str, bool]]:
    """Give (scenario file, player id, mirrored to left-handed) of the grid's players."""
    out = []
    for name in ("paper", "styles"):
        scenario = load_scenario(SCENARIOS / f"{name}.toml")
        ids = [pid for pid, p in scenario.players.items() if pid not in ("opponent", "random") and p.rationality > 0]
        out += [(name, pid, False) for pid in ids if full or pid in REDUCED_PLAYERS[name]]
        if full and name == "styles":
            out += [(name, pid, True) for pid in ids]
    return out


def player_scenario(name: str, player: str, left: bool, opponent: str, rallies: int, seed: int):
    """Give the scenario of one player against ``opponent`` ('skilled' or 'feeder'), and the random player's match."""
    base = load_scenario(SCENARIOS / f"{name}.toml")
    players = dict(base.players)
    profile = players[player]
    if left:
        profile = dataclasses.replace(profile, handedness="left", id=f"{player}_left")
    rival = "opponent" if opponent == "skilled" else "random"
    matches = (Match((profile.id, rival), rallies), Match(("random", "opponent"), max(rallies // 3, 60)))
    keep = {profile.id: profile, "opponent": players["opponent"], "random": players["random"]}
    return dataclasses.replace(base, players=keep, matches=matches, name=f"{name}_{profile.id}_{opponent}"), profile


def simulated(name: str, player: str, left: bool, opponent: str, strokes_needed: int, seed: int, cache: Path):
    """Give (strokes, truth profile) with at least ``strokes_needed`` of the player's strokes, cached on disk."""
    rallies = max(strokes_needed // 2, 60)
    while True:
        scenario, profile = player_scenario(name, player, left, opponent, rallies, seed)
        key = _key(json.dumps(scenario.to_dict(), sort_keys=True, default=str).encode(), seed)[:16]
        path = cache / f"{scenario.name}_s{seed}_r{rallies}_{key}.parquet"
        if path.exists():
            strokes = pd.read_parquet(path)
        else:
            strokes = simulate(scenario, seed=seed).strokes
            cache.mkdir(parents=True, exist_ok=True)
            strokes.to_parquet(path)
        if (strokes["hitter"] == profile.id).sum() >= strokes_needed or rallies > 20 * strokes_needed:
            return strokes, profile
        rallies *= 2


def first_strokes(strokes: pd.DataFrame, player: str, n: int) -> pd.DataFrame:
    """Give the first rallies of the player's match that hold ``n`` of its strokes, and the random player's match."""
    own = strokes["match_id"].str.contains(f"_{player}_vs_", regex=False)
    part = strokes[own]
    count = (part["hitter"] == player).groupby(part["rally_id"], sort=True).sum().cumsum()
    last = count.index[min(int(np.searchsorted(count.to_numpy(), n)), len(count) - 1)]
    keep = ~own | (strokes["rally_id"] <= last)
    return strokes[keep].reset_index(drop=True)


def top3(weights: pd.Series, std: pd.Series) -> set[str]:
    """Give the three style features of largest |weight|·std (cells centred; won and lost aside)."""
    scaled = (centre_cells(weights.reindex(std.index, fill_value=0.0)) * std).drop(list(OUTCOMES), errors="ignore")
    return set(scaled.abs().sort_values(ascending=False).index[:3])


def score(truth: dict, est) -> dict:
    """Give cosine, sign agreement of won/lost and top-3 agreement of one fitted estimator."""
    std = est.feature_scale_["std"]
    learned = est.raw_weights_
    true = pd.Series(truth, dtype=float)
    signs = all(np.sign(learned.get(f, 0.0)) == np.sign(true.get(f, 0.0)) for f in OUTCOMES if true.get(f, 0.0))
    style = std.drop(list(OUTCOMES), errors="ignore")
    return {"cosine": round(reward_cosine(truth, learned, std), 3),
            "style_cosine": round(reward_cosine(truth, learned, style), 3), "signs": bool(signs),
            "won_gt_lost": bool(learned.get("won", 0.0) > learned.get("lost", 0.0)),
            "top3": round(len(top3(true, std) & top3(learned, std)) / 3, 3),
            "learned_raw": {k: round(float(v), 5) for k, v in learned.items()},
            "std": {k: round(float(v), 5) for k, v in std.items()}}


def run_cell(task: dict, cache: Path, methods: list[str]) -> list[dict]:
    """Fit every method at H = 1 and the true horizon on one (player, opponent, seed) at each size and score them."""
    warnings.simplefilter("ignore")
    strokes, profile = simulated(task["file"], task["player"], task["left"], task["opponent"], max(task["sizes"]),
                                 task["seed"], cache)
    truth = dict(profile.weights)
    rows = []
    for size in task["sizes"]:
        part = first_strokes(strokes, profile.id, size)
        for horizon in sorted({1, profile.horizon}):
            for method in methods:
                row = {**{k: task[k] for k in ("file", "opponent", "seed")}, "size": size, "player": profile.id,
                       "left": profile.handedness == "left", "true_horizon": profile.horizon, "horizon": horizon,
                       "method": method, "strokes": int((part["hitter"] == profile.id).sum())}
                started, cpu = time.perf_counter(), time.process_time()
                try:
                    est = METHODS[method](horizon).fit(part, profile.id, ["random"] if "players" in method else None)
                    row.update(score(truth, est))
                except FitError as exc:
                    row["error"] = str(exc)
                row["seconds"] = round(time.perf_counter() - started, 2)
                row["cpu_seconds"] = round(time.process_time() - cpu, 2)
                rows.append(row)
    return rows


def medians(rows: pd.DataFrame) -> pd.DataFrame:
    """Give median cosine, share of sign agreement and median top-3 agreement per cell and method."""
    rows = rows.copy()
    rows["cell"] = np.where(rows["left"], "left-handed", rows["file"]) + " vs " + rows["opponent"]
    keys = ["cell", "size", "horizon_kind", "method"]
    rows["horizon_kind"] = np.where(rows["horizon"] == 1, "H=1", "H=true")
    rows = rows[(rows["horizon"] == 1) | (rows["true_horizon"] > 1)]
    table = rows.groupby(keys).agg(fits=("cosine", "size"), cosine=("cosine", "median"),
                                   style_cosine=("style_cosine", "median"), signs=("signs", "mean"),
                                   won_gt_lost=("won_gt_lost", "mean"), top3=("top3", "median"),
                                   seconds=("seconds", "median"))
    return table.round(3).reset_index()


def headline(rows: pd.DataFrame) -> list[str]:
    """Give the requirement's figures: skilled opponents at 600–1,000 strokes, median cosine and sign agreement."""
    done = rows.dropna(subset=["cosine"])
    part = done[(done["opponent"] == "skilled") & done["size"].between(600, 1000)]
    if part.empty:
        return []
    out = ["**Against skilled opponents at 600–1,000 expert strokes** (every player and seed of the grid):", ""]
    at_true = part["horizon"] == part["true_horizon"]
    for kind, fits in (("H = 1", part[part["horizon"] == 1]), ("the true H", part[at_true])):
        cells = []
        for method, group in fits.groupby("method"):
            cells.append(f"{method} median cosine {group['cosine'].median():.3f} "
                         f"(style {group['style_cosine'].median():.3f}), "
                         f"won/lost signs right in {int(group['signs'].sum())} of {len(group)} fits, "
                         f"top-3 {group['top3'].median():.2f}")
        out.append(f"- fitted at {kind}: " + "; ".join(cells) + ".")
    return out


BEGIN, END = "<!-- begin recovery (benchmarks/irl_recovery.py) -->", "<!-- end recovery -->"


def write_markdown(path: Path, table: pd.DataFrame, rows: pd.DataFrame) -> None:
    """Rewrite the recovery block of ``path``: medians per cell, size, horizon and method."""
    seeds = rows.groupby(["player", "opponent", "size"])["seed"].nunique().max()
    head = ["Generated by `benchmarks/irl_recovery.py --from-rows`; do not edit by hand.", "",
            f"{rows['player'].nunique()} players ({', '.join(sorted(rows['player'].unique()))}), up to {seeds} seeds "
            "per cell; median cosine (every feature), median style cosine (won and lost left out), share of fits "
            "whose won and lost have the true signs, share whose learned "
            "won exceeds lost, median top-3 agreement, median seconds per fit (a loaded shared machine).", ""]
    head += headline(rows) + [""] + ["| cell | strokes | fitted H | method | fits | cosine | style cosine | signs | "
                                     "won > lost | top-3 | s |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    body = [f"| {r.cell} | {r.size} | {r.horizon_kind} | {r.method} | {r.fits} | {r.cosine:.3f} | "
            f"{r.style_cosine:.3f} | {r.signs:.2f} | "
            f"{r.won_gt_lost:.2f} | {r.top3:.2f} | {r.seconds:.1f} |" for r in table.itertuples()]
    failed = rows[rows["cosine"].isna()] if "error" in rows else rows.iloc[:0]
    tail = ["", f"Fits that stopped with an error: {len(failed)}."] + [
        f"- {r.player}, {r.method}, H = {r.horizon}, {r.size} strokes: {r.error}" for r in failed.itertuples()]
    replace_block(path, BEGIN, END, [*head, *body, *tail])
    print("\n".join([BEGIN, "", *head, *body, *tail, "", END]))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--full", action="store_true", help="the requirement's grid (five seeds, every player)")
    parser.add_argument("--seeds", type=int, default=None, help="seeds per cell (default 3, 5 with --full)")
    parser.add_argument("--sizes", type=int, nargs="+", default=None,
                        help="expert strokes per fit (default 300 800; 300 1000 3000 with --full)")
    parser.add_argument("--opponents", nargs="+", default=["skilled", "feeder"], choices=["skilled", "feeder"])
    parser.add_argument("--methods", nargs="+", default=list(METHODS), choices=list(METHODS))
    parser.add_argument("--players", nargs="+", default=None, help="only these player ids")
    parser.add_argument("--n-jobs", type=int, default=1)
    parser.add_argument("--cache", type=Path, default=CACHE, help="directory of cached simulations")
    parser.add_argument("--json", type=Path, default=None, help="also write every fit's row here (JSON lines)")
    parser.add_argument("--from-rows", type=Path, nargs="+", default=None,
                        help="summarise the rows of earlier runs (JSON lines) instead of running")
    parser.add_argument("--markdown", type=Path, default=Path(__file__).resolve().parents[1] / "docs" / "rewards.md",
                        help="document whose recovery block --from-rows rewrites")
    args = parser.parse_args()
    seeds = args.seeds or (5 if args.full else 3)
    sizes = args.sizes or ([300, 1000, 3000] if args.full else [300, 800])
    players = [p for p in grid_players(args.full) if args.players is None or p[1] in args.players]
    tasks = [{"file": f, "player": p, "left": left, "opponent": o, "seed": 100 + s, "sizes": sizes}
             for f, p, left in players for o in args.opponents for s in range(seeds)]
    started = time.perf_counter()
    if args.from_rows:
        rows = pd.concat([pd.read_json(path, lines=True) for path in args.from_rows], ignore_index=True)
        write_markdown(args.markdown, medians(rows.dropna(subset=["cosine"])), rows)
        return
    done = []
    if args.json:
        args.json.write_text("")
    parts = Parallel(n_jobs=args.n_jobs, return_as="generator")(delayed(run_cell)(t, args.cache, args.methods)
                                                                for t in tasks)
    for part in parts:  # every fit's row as it comes (JSON lines), so that a long run keeps what it measured
        done += part
        if args.json:
            with args.json.open("a") as out:
                out.writelines(json.dumps(r) + "\n" for r in part)
    rows = pd.DataFrame(done)
    table = medians(rows.dropna(subset=["cosine"]))
    errors = rows[rows["cosine"].isna()] if "cosine" in rows else rows
    head = {"benchmark": "irl_recovery", "grid": "full" if args.full else "reduced", "seeds": seeds, "sizes": sizes,
            "players": [p[1] + ("_left" if p[2] else "") for p in players],
            "seconds": round(time.perf_counter() - started, 1)}
    failed = (errors[["player", "method", "horizon", "size", "error"]].to_dict(orient="records")
              if "error" in errors else [])
    lines = ",\n  ".join(json.dumps(r) for r in table.to_dict(orient="records"))
    print(json.dumps(head)[:-1] + f', "errors": {json.dumps(failed)},\n "medians": [\n  {lines}\n ]}}')


if __name__ == "__main__":
    main()

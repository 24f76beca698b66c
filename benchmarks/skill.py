"""Benchmark: expert or novice on simulated populations with known labels, as strokes per player grow.

Each population (``benchmarks/skill_population.py``: 12 experts and 12 novices with
varied rewards, horizons, rationality, execution noise and footwork, cached on disk) is
cut to its players' first N strokes (whole rallies, N = 50, 100, 200, 400) and the skill
study (:func:`pingpong_irl.studies.skill.classify_skill`) runs on it: leave-one-player-out
accuracy and AUC of the IRL classifier, the statistics baseline and the reward-difference
rule, with 95 % intervals. ``same``: everyone faced one opponent; ``crossed``: most
experts faced a strong opponent and most novices a weak one (a quarter of each the other
way round). Prints JSON, writes it to ``benchmarks/results/skill_<method>_h<H>.json`` and the tables
to ``docs/skill.md``.

    python benchmarks/skill.py [--seeds 0 1 2] [--opponents same crossed] [--strokes 50 100 200 400]
                               [--method mms+mmg] [--threshold midpoint] [--horizon 1] [--alternatives players]
                               [--resamples 300] [--n-jobs 2] [--add]
    python benchmarks/skill.py --paper    # the demo's classification of the paper scenario's subjects
"""

from __future__ import annotations

import argparse
import json
import os
import time
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
from skill_population import population

from pingpong_irl.fileio import replace_block
from pingpong_irl.strokes import rally_codes
from pingpong_irl.studies.skill import classify_skill

REPO = Path(__file__).resolve().parents[1]
CLASSIFIERS = ("irl", "statistics", "reward difference")
TARGET = {"strokes": 200, "accuracy": 0.95}
"""The issue's target: IRL accuracy at 200 strokes per player."""
SIMULATED = ("<!-- begin simulated {method} H{horizon} (benchmarks/skill.py) -->",
             "<!-- end simulated {method} H{horizon} -->")
"""The markers of one setting's tables in docs/skill.md."""
PAPER_BEGIN, PAPER_END = "<!-- begin paper (benchmarks/skill.py --paper) -->", "<!-- end paper -->"


def first_strokes(strokes: pd.DataFrame, players, n: int) -> pd.DataFrame:
    """Give the table cut to each of ``players``' first rallies holding ``n`` of its strokes (whole rallies)."""
    codes = rally_codes(strokes)
    hitter = strokes["hitter"].astype(str).to_numpy()
    keep = np.zeros(len(strokes), dtype=bool)
    for player in players:
        own = hitter == player
        rallies, first = np.unique(codes[own], return_index=True)
        order = rallies[np.argsort(first)]
        per_rally = pd.Series(own).groupby(codes).sum().reindex(order).to_numpy()
        before = np.cumsum(per_rally) - per_rally
        keep |= np.isin(codes, order[before < n])
    return strokes[keep]


def one_run(opponents: str, seed: int, n: int, args) -> dict:
    """Run the skill study on one population cut to ``n`` strokes per player; give its figures."""
    strokes, data = population(seed, opponents)
    labels = data["meta"]["skill"]
    experts = sorted(p for p, g in labels.items() if g == "expert")
    novices = sorted(p for p, g in labels.items() if g == "novice")
    table = first_strokes(strokes, experts + novices, n)
    counts = table["hitter"].astype(str).value_counts().reindex(experts + novices)
    begin, cpu = time.perf_counter(), time.process_time()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        study = classify_skill(table, experts, novices, method=args.method, horizon=args.horizon, score=args.score,
                               alternatives=args.alternatives, threshold=args.threshold, random_state=seed,
                               resamples=args.resamples, reason_bootstrap=0, n_jobs=args.n_jobs)
    result = study.to_dict()
    row = {"opponents": opponents, "seed": seed, "strokes_per_player": n,
           "strokes_held": {"min": int(counts.min()), "median": float(counts.median())},
           "wall_s": round(time.perf_counter() - begin, 1), "cpu_s_main": round(time.process_time() - cpu, 1)}
    blocks = {"irl": result, **result["baselines"]}
    for name in CLASSIFIERS:
        block = blocks[name]
        wrong = sorted(p for p, r in block["players"].items() if r["predicted"] != r["label"])
        row[name] = {"accuracy": block["accuracy"], "accuracy_ci": block["accuracy_ci"], "auc": block["auc"],
                     "auc_ci": block["auc_ci"], "misclassified": wrong}
    if opponents == "crossed":
        faced = data["meta"]["opponent_of"]
        row["crossed_players"] = sorted(p for p in experts + novices
                                        if faced[p] != ("strong" if labels[p] == "expert" else "weak"))
    top = sorted(result["weights"].items(), key=lambda kv: -abs(kv[1]["per_std"]))[:4]
    row["sets_experts_apart"] = {k: round(w["per_std"], 3) for k, w in top}
    return row


def paper(args) -> dict:
    """Classify the built-in paper scenario's subjects as the demo does (skilled: expert_*, naive: naive_*)."""
    from pingpong_irl.studies.simulation_cache import cached_simulation

    result, _ = cached_simulation("paper", n_jobs=1)
    players = result.truth["players"]
    experts = sorted(p for p in players if p.startswith("expert"))
    novices = sorted(p for p in players if p.startswith("naive"))
    begin = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        study = classify_skill(result.strokes, experts, novices, n_jobs=args.n_jobs)
    found = study.to_dict()
    lines = [f"Generated by `benchmarks/skill.py --paper`: the demo's call, `classify_skill(strokes, experts=..., "
             f"novices=...)` at its defaults, on the built-in `paper` scenario ({len(result.strokes)} strokes; "
             f"{study.labels_note()}; {time.perf_counter() - begin:.0f} s).", "",
             "| subject | truth | IRL score | 95 % interval | IRL call (sure) | statistics call | "
             "reward-difference call |", "|---|---|---|---|---|---|---|"]
    for player, row in found["players"].items():
        others = [found["baselines"][b]["players"][player]["predicted"] for b in ("statistics", "reward difference")]
        lines.append(f"| {player} | {row['label']} | {row['score']:+.3f} | [{row['score_ci'][0]:+.2f}, "
                     f"{row['score_ci'][1]:+.2f}] | {row['predicted']} ({row['confidence']:.2f}) | {others[0]} | "
                     f"{others[1]} |")
    lines += ["", "Accuracy (AUC): " + "; ".join(
        f"{name} {b['accuracy']:.2f} ({b['auc']:.2f})" for name, b in
        {"IRL": found, **found["baselines"]}.items()) + "."]
    replace_block(args.doc, PAPER_BEGIN, PAPER_END, lines)
    print("\n".join(lines))
    return found


def summarise(rows: list[dict]) -> list[dict]:
    """Give, per setting and strokes per player, each classifier's accuracy and AUC over the seeds."""
    out = []
    keys = sorted({(r["opponents"], r["strokes_per_player"]) for r in rows}, key=lambda k: (k[0] != "same", k[1]))
    for opponents, n in keys:
        runs = [r for r in rows if r["opponents"] == opponents and r["strokes_per_player"] == n]
        entry = {"opponents": opponents, "strokes_per_player": n, "seeds": len(runs)}
        for name in CLASSIFIERS:
            acc = [r[name]["accuracy"] for r in runs]
            auc = [r[name]["auc"] for r in runs if r[name]["auc"] is not None]
            entry[name] = {"accuracy_mean": round(float(np.mean(acc)), 3), "accuracy_min": round(min(acc), 3),
                           "auc_mean": round(float(np.mean(auc)), 3) if auc else None,
                           "players_right": int(round(sum(a * 24 for a in acc))), "players": 24 * len(runs)}
        irl, stats = entry["irl"], entry["statistics"]
        diff = irl["accuracy_mean"] - stats["accuracy_mean"]
        entry["irl_vs_statistics"] = "beats" if diff > 1e-9 else ("ties" if abs(diff) <= 1e-9 else "loses")
        out.append(entry)
    return out


def markdown(summary: list[dict], rows: list[dict], settings: dict) -> list[str]:
    """Give the tables of ``docs/skill.md``'s simulated part."""
    lines = [f"Generated by `benchmarks/skill.py` ({settings['method'].upper()}, H = {settings['horizon']}, "
             f"{settings['alternatives']} alternatives, score '{settings['score']}', threshold "
             f"'{settings['threshold']}'; seeds "
             f"{', '.join(map(str, settings['seeds']))}; 12 experts and 12 novices per population; "
             f"{settings['resamples']} resamples); do not edit by "
             "hand. Accuracy is the mean over seeds (players right of all players in brackets); AUC the mean over "
             "seeds.", "",
             "| opponents | strokes / player | IRL accuracy | IRL AUC | statistics accuracy | statistics AUC | "
             "reward difference accuracy | reward difference AUC | IRL vs statistics |",
             "|---|---|---|---|---|---|---|---|---|"]
    for e in summary:
        cells = []
        for name in CLASSIFIERS:
            b = e[name]
            cells += [f"{b['accuracy_mean']:.3f} ({b['players_right']}/{b['players']})",
                      "—" if b["auc_mean"] is None else f"{b['auc_mean']:.3f}"]
        lines.append(f"| {e['opponents']} | {e['strokes_per_player']} | " + " | ".join(cells) +
                     f" | {e['irl_vs_statistics']} |")
    lines += ["", "Per run (95 % intervals resample players within each group; misclassified players named):", "",
              "| opponents | seed | strokes / player (fewest held) | IRL accuracy [95 %] | IRL AUC [95 %] | "
              "statistics accuracy | reward difference accuracy | IRL misclassified | statistics misclassified |",
              "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        irl = r["irl"]
        lines.append(f"| {r['opponents']} | {r['seed']} | {r['strokes_per_player']} ({r['strokes_held']['min']}) | "
                     f"{irl['accuracy']:.3f} [{irl['accuracy_ci'][0]:.2f}, {irl['accuracy_ci'][1]:.2f}] | "
                     f"{irl['auc']:.3f} [{irl['auc_ci'][0]:.2f}, {irl['auc_ci'][1]:.2f}] | "
                     f"{r['statistics']['accuracy']:.3f} | {r['reward difference']['accuracy']:.3f} | "
                     f"{', '.join(irl['misclassified']) or '—'} | "
                     f"{', '.join(r['statistics']['misclassified']) or '—'} |")
    return lines


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--opponents", nargs="+", default=["same", "crossed"])
    parser.add_argument("--strokes", type=int, nargs="+", default=[50, 100, 200, 400])
    parser.add_argument("--method", default="mms+mmg")
    parser.add_argument("--threshold", default="midpoint", choices=("midpoint", "cut"))
    parser.add_argument("--horizon", type=int, default=1)
    parser.add_argument("--score", default="value")
    parser.add_argument("--alternatives", default="players")
    parser.add_argument("--resamples", type=int, default=500)
    parser.add_argument("--n-jobs", type=int, default=2)
    parser.add_argument("--out", type=Path, default=None,
                        help="JSON output (default benchmarks/results/skill_<method>_h<H>.json)")
    parser.add_argument("--doc", type=Path, default=REPO / "docs" / "skill.md")
    parser.add_argument("--paper", action="store_true",
                        help="only classify the built-in paper scenario's subjects, as the demo does")
    parser.add_argument("--add", action="store_true",
                        help="keep the runs already in --out (other settings or seeds) and add these")
    args = parser.parse_args()
    if args.out is None:
        args.out = REPO / "benchmarks" / "results" / f"skill_{args.method}_h{args.horizon}.json"
    if args.paper:
        paper(args)
        return
    begin = time.perf_counter()
    settings = {"method": args.method, "horizon": args.horizon, "score": args.score, "threshold": args.threshold,
                "alternatives": args.alternatives, "resamples": args.resamples}
    rows = []
    if args.add and args.out.exists():
        old = json.loads(args.out.read_text())
        # runs written before the threshold rule was a setting used the best cut
        rows = [r for r in old["runs"] if all(old.get(k, "cut" if k == "threshold" else None) == v
                                              for k, v in settings.items())]
    done = {(r["opponents"], r["seed"], r["strokes_per_player"]) for r in rows}
    for opponents in args.opponents:
        for seed in args.seeds:
            for n in args.strokes:
                if (opponents, seed, n) in done:
                    continue
                rows.append(one_run(opponents, seed, n, args))
                print(json.dumps({k: rows[-1][k] for k in ("opponents", "seed", "strokes_per_player", "wall_s")} |
                                 {c: rows[-1][c]["accuracy"] for c in CLASSIFIERS}), flush=True)
                write(args, settings, rows, begin)
    payload = write(args, settings, rows, begin)
    print(json.dumps(payload["summary"], indent=2))


def write(args, settings: dict, rows: list[dict], begin: float) -> dict:
    """Write the runs so far as JSON (``--out``) and as the tables of ``--doc``; give the JSON."""
    rows = sorted(rows, key=lambda r: (r["opponents"] != "same", r["seed"], r["strokes_per_player"]))
    summary = summarise(rows)
    seeds = sorted({r["seed"] for r in rows})
    at_target = [e for e in summary if e["strokes_per_player"] == TARGET["strokes"]]
    payload = {"benchmark": "skill", **settings, "seeds": seeds, "target": TARGET,
               "target_met": {e["opponents"]: e["irl"]["accuracy_mean"] >= TARGET["accuracy"] for e in at_target},
               "summary": summary, "runs": rows, "wall_s": round(time.perf_counter() - begin, 1),
               "cpus": os.cpu_count(), "load_average": [round(v, 2) for v in os.getloadavg()]}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(payload, indent=2))
    begin_mark, end_mark = (m.format(**settings) for m in SIMULATED)
    replace_block(args.doc, begin_mark, end_mark, markdown(summary, rows, {**settings, "seeds": seeds}))
    return payload


if __name__ == "__main__":
    main()

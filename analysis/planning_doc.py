"""Regenerate docs/planning.md from the saved benchmark JSON of benchmarks/results/.

Reads ``planning_twins.json`` and ``planning_paper.json`` (``benchmarks/planning.py``),
``simulate.json`` (``benchmarks/simulate.py``) and ``horizons.json``
(``benchmarks/horizons.py``); every figure of the page comes from them, and each target
is marked met or not met from the figures themselves.

    python analysis/planning_doc.py [--results benchmarks/results] [--out docs/planning.md]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TEXT = Path(__file__).with_name("planning_doc_text.md")
"""The page's prose, with ``{name}`` slots the figures fill."""


def load(folder: Path, name: str) -> dict | None:
    """Give a saved benchmark result, or None when it has not been run."""
    path = folder / name
    return json.loads(path.read_text(encoding="utf-8")) if path.is_file() else None


def interval(entry: dict) -> str:
    low, high = entry["ci95"]
    return f"{entry['gain']:+.1f} [{low:+.1f}, {high:+.1f}]"


def planning_rows(runs: dict[str, dict]) -> str:
    """Give the table of what planning pays, one row per scenario."""
    lines = ["| scenario (subject) | rallies per H | won per 100 at H = 1 / 2 / 3 | H = 2 over H = 1 | "
             "H = 3 over H = 1 | mean rally length (strokes) | KL(H3 ‖ H1) nats | set-up share H = 1 / 2 / 3 |",
             "|---|---|---|---|---|---|---|---|"]
    for name, s in runs.items():
        won = " / ".join(f"{s['points_per_100'][f'H{h}']:.1f}" for h in (1, 2, 3))
        length = " / ".join(f"{s['mean_rally_length'][f'H{h}']:.2f}" for h in (1, 2, 3))
        share = " / ".join(f"{100 * s['setup_share'][f'H{h}']['share']:.1f} %" for h in (1, 2, 3))
        label = f"{name.split('_')[0]} ({s['subject']}), seed {s['seed']}"
        lines.append(f"| {label} | {s['rallies_per_horizon']} | {won} | "
                     f"{interval(s['gain_per_100']['H2'])} | {interval(s['gain_per_100']['H3'])} | {length} | "
                     f"{s['kl_nats']['H3_vs_H1']:.3f} | {share} |")
    return "\n".join(lines)


def setup_rows(runs: dict[str, dict]) -> str:
    """Give the table of what a set-up buys and how often the subject wins or fails straight away."""
    lines = ["| scenario | H | next shot a winner after a set-up | after any other returned ball | "
             "subject's shots that are winners | subject's shots that fail | fast shots from low balls | "
             "their winners / errors | other shots from low balls: winners / errors |",
             "|---|---|---|---|---|---|---|---|---|"]
    for name, s in runs.items():
        for h in (1, 2, 3):
            e = s["setup_share"][f"H{h}"]
            fast, other = e.get("fast", {}), e.get("other_from_low", {})
            lines.append(f"| {name} | {h} | {100 * e['next_shot_winner_after_setup']:.1f} % | "
                         f"{100 * e['next_shot_winner_otherwise']:.1f} % | {100 * e['subject_winner_rate']:.1f} % | "
                         f"{100 * e['subject_error_rate']:.1f} % | {_pct(e.get('fast_share'))} | "
                         f"{_pct(fast.get('winner_rate'))} / {_pct(fast.get('error_rate'))} | "
                         f"{_pct(other.get('winner_rate'))} / {_pct(other.get('error_rate'))} |")
    return "\n".join(lines)


def oracle_rows(runs: dict[str, dict]) -> str:
    """Give the planner's own per-shot separation of the true horizon from the others."""
    lines = ["| scenario | true H | shots | lead over | nats per shot [95 %] | shots a 95 % interval above 0 needs |",
             "|---|---|---|---|---|---|"]
    for name, s in runs.items():
        for truth, entry in s["oracle_separation"].items():
            for key, lead in entry.items():
                if not key.startswith("over_"):
                    continue
                low, high = lead["ci95"]
                needed = lead["shots_needed"] or "—"
                label = f"{name.split('_')[0]}, seed {s['seed']}"
                lines.append(f"| {label} | {truth[-1]} | {entry['shots']} | H = {key[-1]} | "
                             f"{lead['nats_per_shot']:+.3f} [{low:+.3f}, {high:+.3f}] | {needed} |")
    return "\n".join(lines)


def horizon_rows(result: dict) -> str:
    """Give the rates of true, confidently wrong and undecided picks per feature set and true horizon."""
    titles = {"full": "every feature", "horizon_test": "horizon-test set (no proxies of future value)"}
    lines = ["| feature set | players | truth picked | confidently wrong | not distinguishable | "
             "truth picked at H = 1 / 2 / 3 |", "|---|---|---|---|---|---|"]
    for name, rates in result["rates"].items():
        o = rates["overall"]
        per = " / ".join(f"{100 * rates[f'true_H{h}']['truth_picked']:.0f} %" for h in (1, 2, 3))
        lines.append(f"| {titles.get(name, name)} | {o['players']} | {100 * o['truth_picked']:.0f} % | "
                     f"{100 * o['confident_wrong']:.0f} % | {100 * o['not_distinguishable']:.0f} % | {per} |")
    return "\n".join(lines)


def verdict_rows(result: dict) -> str:
    """Give every simulated player's held-out log-likelihoods and picks."""
    lines = ["| seed | true H | strokes | held-out log-likelihood H = 1 … 3, every feature | pick | "
             "same, horizon-test set | pick |", "|---|---|---|---|---|---|---|"]
    for v in result["verdicts"]:
        cells = []
        for name in ("full", "horizon_test"):
            cells.append(" / ".join(f"{x:.3f}" for x in v["heldout_loglik"][name]))
            cells.append("—" if v["picks"][name] is None else str(v["picks"][name]))
        lines.append(f"| {v['seed']} | {v['true_horizon']} | {v['strokes']} | {' | '.join(cells)} |")
    return "\n".join(lines)


def limits_rows(result: dict) -> str:
    """Give the out-of-fold R² of each predictor of a shot's payoff on the player's next shot."""
    names = {"table_quadratic": "table, quadratic (the continuation)", "table_neighbours": "table, k-NN",
             "table_boosted": "table, boosted trees", "receiver_comfort": "receiver's comfort (simulator truth)",
             "planner_next": "planner's next-shot winner chance"}
    lines = ["| seed | true H | returned shots | next shot a winner | " + " | ".join(names.values()) + " |",
             "|---|---|---|---|" + "---|" * len(names)]
    for seed, twins in result["r2_of_next_shot_winner"].items():
        for h, e in twins.items():
            lines.append(f"| {seed} | {h[-1]} | {e['shots']} | {100 * e['next_winner_rate']:.0f} % | "
                         + " | ".join(f"{e[k]:+.3f}" if k in e else "—" for k in names) + " |")
    return "\n".join(lines)


def lead_rows(result: dict) -> str:
    """Give, per true horizon and feature set, the held-out lead of H = 1 over the longest horizon (mean, range)."""
    lines = ["| true H | feature set | lead of H = 1 over H = 3 [nats per shot]: mean (min … max over seeds) |",
             "|---|---|---|"]
    for truth in (1, 2, 3):
        for name in ("full", "horizon_test"):
            leads = [v["heldout_loglik"][name][0] - v["heldout_loglik"][name][-1] for v in result["verdicts"]
                     if v["true_horizon"] == truth]
            lines.append(f"| {truth} | {name} | {sum(leads) / len(leads):+.4f} ({min(leads):+.4f} … "
                         f"{max(leads):+.4f}) |")
    return "\n".join(lines)


def twins_pick(result: dict, truth: int) -> str:
    """Give how often the horizon-test study picks ``truth`` for the twin that plays it."""
    own = [v for v in result["verdicts"] if v["true_horizon"] == truth]
    hits = sum(v["picks"]["horizon_test"] == truth for v in own)
    return f"{hits} of {len(own)}"


def _pct(value) -> str:
    return "—" if value is None else f"{100 * value:.1f} %"


def mark(ok: bool) -> str:
    return "met" if ok else "**not met**"


def slots(results: Path) -> dict[str, str]:
    """Give every figure the page's prose refers to."""
    everything = {}
    twins_first = lambda p: (not p.stem.startswith("planning_twins"), p.stem)  # noqa: E731
    for path in sorted(results.glob("planning_*.json"), key=twins_first):  # planning_<scenario>[_<replicate>].json
        scenario = path.stem.split("_")[1]
        everything[path.stem.removeprefix("planning_")] = load(results, path.name)["scenarios"][scenario]
    runs = {n: r for n, r in everything.items() if n in ("twins", "paper")}
    speed, study = load(results, "simulate.json"), load(results, "horizons.json")
    limit = load(results, "horizon_limits.json")
    out = {"planning_table": planning_rows(everything), "setup_table": setup_rows(runs),
           "oracle_table": oracle_rows({n: r for n, r in everything.items() if n.startswith("twins")} | runs)}
    replicates = [f"`python benchmarks/planning.py --rallies {r['rallies_per_horizon']} --seed {r['seed']} "
                  f"--scenarios {n.split('_')[0]}`" for n, r in everything.items() if n not in runs]
    out["replicates"] = (" Replicates on other seeds: " + ", ".join(replicates) + ".") if replicates else ""
    again = [f"seed {r['seed']}: {interval(r['gain_per_100']['H3'])}, H = 2 {interval(r['gain_per_100']['H2'])}"
             for n, r in everything.items() if n not in runs and n.startswith("twins")]
    cells = [r["setup_share"][f"H{h}"] for r in everything.values() for h in (1, 2, 3)]
    if cells and all("fast" in c for c in cells):
        span = lambda values: f"{100 * min(values):.0f}–{100 * max(values):.0f} %"  # noqa: E731
        riskier = sum(c["fast"]["error_rate"] > c["other_from_low"]["error_rate"] for c in cells)
        out["fast_summary"] = (f"Tries for a winner straight away stay rare ({span([c['fast_share'] for c in cells])} "
                               f"of a subject's shots). They win {span([c['fast']['winner_rate'] for c in cells])} of "
                               f"the time and fail {span([c['fast']['error_rate'] for c in cells])}, against "
                               f"{span([c['other_from_low']['winner_rate'] for c in cells])} and "
                               f"{span([c['other_from_low']['error_rate'] for c in cells])} for the other shots from "
                               f"low balls: riskier in {riskier} of {len(cells)} runs, each rate on a few dozen "
                               f"shots. After a set-up the next shot wins about half the time.")
    out["twins_replicates"] = f" (replicate {'; '.join(again)})" if again else ""
    if limit is not None:
        out["limits_table"] = limits_rows(limit)
        seeds = " ".join(limit["r2_of_next_shot_winner"])
        out["limits_command"] = f"python benchmarks/horizon_limits.py --seeds {seeds}"
    if "twins" in runs:
        out["twins_speed_h3"] = " and ".join(str(r["strokes_per_cpu_s"]["H3"]) for n, r in everything.items()
                                             if n.startswith("twins"))
    for name, s in runs.items():
        g3, g2 = s["gain_per_100"]["H3"], s["gain_per_100"]["H2"]
        lengths = [s["mean_rally_length"][f"H{h}"] for h in (1, 2, 3)]
        out[f"{name}_gain"] = interval(g3)
        out[f"{name}_gain_target"] = mark(g3["gain"] >= 8 and g3["ci95"][0] > 0)
        out[f"{name}_h2_target"] = mark(min(0, g3["gain"]) <= g2["gain"] <= max(0, g3["gain"]))
        out[f"{name}_length_target"] = mark(all(4 <= x <= 7 for x in lengths))
        out[f"{name}_command"] = f"python benchmarks/planning.py --rallies {s['rallies_per_horizon']} " \
                                 f"--seed {s['seed']} --scenarios {name}"
    if speed is not None:
        p = speed["parallel"]
        rate = speed["planning_strokes_per_s_per_core"]
        out["speed_h"] = " / ".join(str(rate[f"H{h}"]) for h in (1, 2, 3))
        out["speed_h3"] = str(rate["H3"])
        out["speed_target"] = mark(rate["H3"] >= 200)
        out["speed_issue16"] = mark(rate["H3"] >= 400)
        out["speed_load"] = ", ".join(f"{x:.1f}" for x in speed["load_average"])
        out["determinism"] = ("identical" if p["same_output_for_1_and_2_jobs"] else "**different**") + \
            f" ({p['strokes']} strokes, SHA-256 of the table {p['output_sha256']['1']})"
        out["speed_command"] = f"python benchmarks/simulate.py --rallies {speed['rallies_per_run']}" + (
            f" --baseline DIR --rounds {speed['baseline']['rounds']}" if "baseline" in speed else "")
        out["parallel_wall"], out["serial_wall"] = str(p["two_processes_s"]), str(p["one_process_s"])
        physics = speed.get("physics_only", {})
        out["physics_rate"] = str(physics.get("strokes_per_s", "(not measured)"))
        out["bare_rate"] = str(physics.get("bare_pymunk_flights_per_s", "(not measured)"))
        out["every_step_rate"] = str(physics.get("every_step_in_engine_strokes_per_s", "(not measured)"))
        out["coasting_speedup"] = str(physics.get("coasting_speedup", "(not measured)"))
        same = physics.get("coasted_flights_identical")
        out["coasting_identical"] = "(not checked)" if same is None else "yes" if same else "**no**"
        recorded = speed.get("same_strokes_as_recorded")
        out["recorded"] = ("(not checked)" if recorded is None else "yes, all "
                           f"{len(recorded)}" if all(recorded.values()) else
                           "**no**: " + ", ".join(n for n, ok in recorded.items() if not ok))
        base = speed.get("baseline")
        out["baseline_sentence"] = "" if base is None else (
            f"Against the previous code in the same run (`--baseline`, fresh processes in alternation, best of "
            f"{base['rounds']}): {' / '.join(str(base['rates_baseline'][f'H{h}']) for h in (1, 2, 3))} before, "
            f"{' / '.join(str(base['rates_current'][f'H{h}']) for h in (1, 2, 3))} now, "
            f"{' / '.join(str(base['ratio'][f'H{h}']) for h in (1, 2, 3))}× at H = 1 / 2 / 3"
            + (" (median of the rounds' ratios "
               f"{' / '.join(str(base['median_ratio_of_rounds'][f'H{h}']) for h in (1, 2, 3))}×)"
               if "median_ratio_of_rounds" in base else "")
            + "; strokes " + ("identical." if base["same_strokes"] else "**different**."))
    if study is not None:
        test = study["rates"]["horizon_test"]["overall"]
        full = study["rates"]["full"]["overall"]
        out["horizon_table"] = horizon_rows(study)
        out["verdict_table"] = verdict_rows(study)
        out["lead_table"] = lead_rows(study)
        out["truth_target"] = mark(min(test["truth_picked"], full["truth_picked"]) >= 0.8)
        out["wrong_target"] = mark(max(test["confident_wrong"], full["confident_wrong"]) <= 0.05)
        out["twin1_pick"], out["twin3_pick"] = twins_pick(study, 1), twins_pick(study, 3)
        out["horizons_command"] = f"python benchmarks/horizons.py --seeds {study['seeds']} --jobs 2"
        out["horizons_wall"] = f"{study['wall_s'] / 60:.0f}"
    return out


class Missing(dict):
    """The figures, with "(not measured)" for those of a benchmark whose JSON is not there."""

    def __missing__(self, key: str) -> str:
        return "(not measured)"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--results", type=Path, default=ROOT / "benchmarks" / "results")
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "planning.md")
    args = parser.parse_args()
    page = TEXT.read_text(encoding="utf-8").format_map(Missing(slots(args.results)))
    args.out.write_text(page, encoding="utf-8")
    print(f"-> {args.out}")


if __name__ == "__main__":
    main()

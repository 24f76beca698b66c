"""The demo's printed summary for a coach: who plans how far ahead, who is an expert, which styles, what each prefers.

Each answer is set beside the simulation's truth, and an answer the data cannot give is
said as such ("cannot tell"), never rounded into a verdict.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path


def coach_summary(studies, statements: Mapping[str, str], page: Path) -> str:
    """Give the demo's summary in plain words (``statements``: the report's sentence per player)."""
    sim = studies.simulation
    lines = [f"pingpong-irl demo: {studies.scenario}, {sim['strokes']} simulated strokes in {sim['rallies']} rallies "
             f"(mean rally {sim['mean_rally_length']:.1f} strokes); experts {', '.join(studies.experts)}, "
             f"novices {', '.join(studies.novices)}. The simulation knows every answer, so each is checked.", ""]
    lines += _horizons(studies.horizons)
    lines += _skill(studies.classify)
    lines += _styles(studies.cluster)
    lines += ["", "What each player prefers (RE at H = 1; only what the 95 % interval is sure of):"]
    lines += [f"  {sentence}" for player, sentence in statements.items()]
    lines += _recovery(studies.rewards)
    lines += ["", f"Report: {page}"]
    return "\n".join(lines)


def _horizons(found: Mapping) -> list[str]:
    from ..studies.horizons import ONE_SHOT_VERDICT

    lines = ["Who plans how far ahead (held-out likelihood per horizon, features that stand for future value "
             "left out):"]
    right = unsure = 0
    for player, entry in found.items():
        best, truth = entry["best_horizon"], entry["true_horizon"]
        if best is None:
            unsure += 1
            verdict = "cannot tell"
        else:
            right += best == truth
            verdict = (ONE_SHOT_VERDICT if best == 1 else f"plans {best} shots ahead") + (
                "" if best == truth else " (WRONG)")
        lines.append(f"  {player:<10} {verdict:<28} truth: {truth}")
    wrong = len(found) - right - unsure
    lines.append(f"  right for {right} of {len(found)} players, wrong for {wrong}, cannot tell for {unsure}.")
    return lines


def _skill(result: Mapping | None) -> list[str]:
    if result is None:
        return []
    lines = ["", "Who is an expert (leave one player out; score: how expert-like the player's shots are):"]
    for player, entry in result["players"].items():
        low, high = entry.get("score_ci") or (float("nan"), float("nan"))
        mark = "" if entry.get("predicted") == entry["label"] else " (WRONG)"
        lines.append(f"  {player:<10} classified {entry.get('predicted') or 'unknown':<7} truth: {entry['label']:<7} "
                     f"score {entry['score']:+.2f} [{low:+.2f}, {high:+.2f}]{mark}")
    accuracy, auc = result.get("accuracy"), result.get("auc")
    line = f"  accuracy {accuracy:.2f}" if accuracy is not None else "  accuracy unknown"
    if auc is not None:
        line += f", AUC {auc:.2f}"
    for name, baseline in (result.get("baselines") or {}).items():
        if baseline.get("accuracy") is not None:
            line += f"; {name.replace('_', ' ')} {baseline['accuracy']:.2f}"
    note = result.get("labels_note") if result.get("few_labels") else result.get("note")
    lines.append(line + (f" ({note})" if note else ""))
    return lines


def _styles(result: Mapping | None) -> list[str]:
    if result is None:
        return []
    groups: dict[str, list[str]] = {}
    for player, label in result["assignments"].items():
        groups.setdefault(str(label), []).append(player)
    truth = result.get("true_groups", {})
    lines = ["", f"Which styles exist (Dirichlet-process mixture, the number of styles not given): "
                 f"{result['n_clusters']} found"]
    for label, members in groups.items():
        kinds = sorted({truth.get(p, "?") for p in members})
        lines.append(f"  style {label}: {', '.join(members)}  (truly {' and '.join(kinds)})")
    return lines


def _recovery(rewards: Mapping) -> list[str]:
    table = rewards["experts_against_novices"]
    horizons = sorted({h for row in table.values() for h in row})
    lines = ["", "How well the experts' reward is recovered (cosine to the true reward, 1 is perfect; experts "
                 "against novices):", "  method " + "".join(f"{h:>7}" for h in horizons)]
    for method, row in table.items():
        lines.append(f"  {method.upper():<6} " + "".join(f"{row[h]:>+7.2f}" for h in horizons))
    for expert, entry in rewards["experts_alone"].items():
        lines.append(f"  {expert} alone (RE, H = {entry['horizon']}): {entry['cosine_to_truth']:+.2f}")
    return lines

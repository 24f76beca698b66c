"""The main job (``pingpong-irl demo``): the toolkit end to end on the built-in paper-like study.

It simulates the built-in ``paper`` scenario (``simulator/paper.toml``, installed as package
data: two skilled players who plan three shots ahead, five naive ones, one skilled
opponent, a random player), then asks the questions the
toolkit is for and checks every answer against the simulation's truth:

* what each expert tries to achieve: RE with sampled alternatives
  per expert at its horizon, and the expert-versus-naive rewards of MMG, MMS and RE (k-NN
  ), for horizons 1–3, each compared with the true reward (cosine of
  standardised, cell-centred weights);
* how far ahead each player plans: held-out log-likelihood of its shots (RE sampled with
  the default k-NN outcomes, fitted on half the rallies, scored on the other half) for H = 1, 2, 3, with the
  rally-bootstrap interval of the differences, so that a pick the data cannot support
  is reported as such;
* expert or novice: the reward difference between experts' and naive players' strokes
  under the learned reward (the source study's measure).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from ..fileio import atomic_output, check_output_path, write_json
from ..irl import RelativeEntropyIRL, make_estimator, reward_cosine
from ..irl.bootstrap import group_mean_interval
from ..sim import find_scenario, simulate, truth_path
from ..strokes import write_strokes

SCENARIO = "paper"
"""The built-in scenario the demo plays (package data, a copy of ``simulator/paper.toml``)."""
HORIZONS = (1, 2, 3)
HORIZON_RESAMPLES = 1000
"""Rally-bootstrap resamples of the held-out log-likelihood differences between horizons."""
METHODS = {"re": ("re", {}), "mms": ("mms", {}),
           "mmg": ("mmg", {})}
"""Rows of the method table: name → (method, parameters)."""
REWARD_MODEL: dict = {}
"""Parameters of the RE fits of the experts' own rewards (the defaults)."""


def run_demo(out_dir: str | Path, *, seed: int | None = None, force: bool = False, progress: bool = True,
             scenario: str | Path = SCENARIO) -> str:
    """Run the demo into ``out_dir`` and give a human-readable summary (also written as summary.txt).

    ``scenario`` is a scenario file or a built-in scenario's name (see :func:`pingpong_irl.sim.find_scenario`).
    """
    out = Path(out_dir)
    played = find_scenario(scenario)
    label = Path(scenario).name if Path(scenario).is_file() else f"{scenario}.toml"
    outputs = [out / "strokes.parquet", truth_path(out / "strokes.parquet"), out / "summary.json",
               out / "summary.txt"]
    for output in outputs:
        check_output_path(output, force=force)
    result = simulate(played, seed=seed, n_jobs=min(2, os.cpu_count() or 1), progress=progress)
    strokes, truth = result.strokes, result.truth
    out.mkdir(parents=True, exist_ok=True)
    write_strokes(strokes, outputs[0], force=force, metadata={"truth": truth})
    write_json(truth, outputs[1], force=force)

    players = truth["players"]
    experts = sorted(p for p in players if p.startswith("expert"))
    naive = sorted(p for p in players if p.startswith("naive"))
    summary: dict[str, Any] = {"scenario": label, "simulation": result.summary()}
    summary["expert_rewards"] = _expert_rewards(strokes, experts, players)
    summary["methods"] = _method_table(strokes, experts, naive, players)
    summary["horizons"] = _horizon_study(strokes, experts + naive, players, seed)
    summary["skill"] = _reward_difference(strokes, experts, naive)
    write_json(summary, outputs[2], force=force)
    text = _format(summary, out)
    with atomic_output(outputs[3], force=force) as tmp:
        tmp.write_text(text + "\n", encoding="utf-8")
    return text


def _expert_rewards(strokes: pd.DataFrame, experts: list[str], players: dict) -> dict:
    """Fit RE (sampled alternatives) on each expert alone at its true horizon; compare with truth."""
    found = {}
    for expert in experts:
        horizon = int(players[expert]["horizon"])
        est = RelativeEntropyIRL(horizon=horizon, random_state=0, **REWARD_MODEL).fit(strokes, [expert])
        std = est.feature_scale_["std"]
        top = est.weights_.abs().sort_values(ascending=False).index[:6]
        found[expert] = {
            "horizon": horizon,
            "cosine_to_truth": round(reward_cosine(players[expert]["weights"], est.raw_weights_, std), 3),
            "top_weights_per_std": {name: round(float(est.weights_[name]), 3) for name in top},
            "strokes": int(est.diagnostics_.get("n_windows", 0)),
        }
    return found


def _method_table(strokes: pd.DataFrame, experts: list[str], naive: list[str], players: dict) -> dict:
    """Fit every method and horizon on the experts against the naive players; cosine to the experts' mean truth."""
    truth = pd.DataFrame([players[p]["weights"] for p in experts]).fillna(0.0).mean().to_dict()
    table: dict[str, dict[str, float]] = {}
    for name, (method, params) in METHODS.items():
        row = {}
        for horizon in HORIZONS:
            est = make_estimator(method, horizon=horizon, random_state=0, **params).fit(strokes, experts, naive)
            row[f"H{horizon}"] = round(reward_cosine(truth, est.raw_weights_, est.feature_scale_["std"]), 3)
        table[name] = row
    return table


def _horizon_study(strokes: pd.DataFrame, who: list[str], players: dict, seed: int | None) -> dict:
    """Give each player's held-out log-likelihood per horizon, the horizon it picks and whether it is clear.

    The pick is clear when the held-out log-likelihood of every other horizon is lower
    with the rally-bootstrap interval of the per-shot difference above zero; otherwise
    the horizons it cannot be told from are listed.
    """
    key = (strokes["match_id"].astype(str) + "/" + strokes["rally_id"].astype(str)).to_numpy()
    rallies = np.unique(key)
    rng = np.random.default_rng(0 if seed is None else seed)
    held_out = np.isin(key, rng.choice(rallies, size=len(rallies) // 2, replace=False))
    train, held = strokes[~held_out], strokes[held_out]
    held_key = pd.Series(key[held_out], index=held.index)
    study = {}
    for player in who:
        per_shot = pd.DataFrame({
            horizon: RelativeEntropyIRL(horizon=horizon, random_state=0).fit(train, [player]).log_likelihood(
                held, [player], per_stroke=True, random_state=1)
            for horizon in HORIZONS}).dropna()
        means = per_shot.mean()
        best = int(means.idxmax())
        differences, ties = {}, []
        for other in (h for h in HORIZONS if h != best):
            _, low, high = group_mean_interval((per_shot[best] - per_shot[other]).to_numpy(),
                                               held_key[per_shot.index].to_numpy(), HORIZON_RESAMPLES,
                                               np.random.default_rng(0))
            differences[f"H{best}-H{other}"] = [round(low, 4), round(high, 4)]
            if low <= 0:
                ties.append(other)
        study[player] = {"true_horizon": int(players[player]["horizon"]), "picked": best,
                         "clear": not ties, "not_distinguishable_from": ties,
                         "held_out_log_likelihood": {f"H{h}": round(float(v), 4) for h, v in means.items()},
                         "difference_interval_95": differences, "held_out_shots": int(len(per_shot))}
    return study


def _reward_difference(strokes: pd.DataFrame, experts: list[str], naive: list[str]) -> dict:
    """Give the mean window value of experts' and naive players' strokes under the experts' RE reward."""
    out = {}
    for horizon in HORIZONS:
        est = RelativeEntropyIRL(horizon=horizon, random_state=0).fit(strokes, experts)
        value = est.reward(strokes)
        hitter = strokes.loc[value.index, "hitter"]
        e, n = value[hitter.isin(experts)], value[hitter.isin(naive)]
        out[f"H{horizon}"] = {"experts": round(float(e.mean()), 4), "naive": round(float(n.mean()), 4),
                              "difference": round(float(e.mean() - n.mean()), 4)}
    return out


def _format(summary: dict, out: Path) -> str:
    """Give the summary as a few readable tables."""
    sim = summary["simulation"]
    lines = [f"pingpong-irl demo — {summary['scenario']}: {sim['strokes']} strokes in {sim['rallies']} rallies "
             f"(mean rally {sim['mean_rally_length']:.1f} strokes) -> {out}", ""]
    lines.append("What each expert tries to achieve (RE, sampled alternatives, at its horizon):")
    for expert, found in summary["expert_rewards"].items():
        weights = ", ".join(f"{k} {v:+.2f}" for k, v in found["top_weights_per_std"].items())
        lines.append(f"  {expert}: cosine to the true reward {found['cosine_to_truth']:.2f}; strongest: {weights}")
    lines += ["", "Recovery of the experts' reward (cosine), experts against the naive players:",
              "  method      " + "  ".join(f"H={h}" for h in HORIZONS)]
    for method, row in summary["methods"].items():
        lines.append(f"  {method:<11} " + "  ".join(f"{row[f'H{h}']:+.2f}" for h in HORIZONS))
    lines += ["", "How far ahead each player plans (held-out log-likelihood per shot, RE sampled, k-NN outcomes;",
              "a pick is clear when the 95 % rally-bootstrap interval of its lead over every other horizon",
              "is above zero). A diagnostic, not a verdict: on the built-in scenario the simulator's own planner "
              "scores",
              "the experts' shots only ~0.05 nats better at H = 3 than a refitted one-shot model, so larger leads",
              "come from the estimator's continuation model:"]
    right = clear = 0
    for player, found in summary["horizons"].items():
        ll = found["held_out_log_likelihood"]
        right += found["picked"] == found["true_horizon"]
        clear += found["clear"]
        verdict = ("clear" if found["clear"] else "not distinguishable from "
                   + ", ".join(f"H={h}" for h in found["not_distinguishable_from"]))
        lines.append(f"  {player:<10} true H={found['true_horizon']}  picked H={found['picked']}  "
                     + "  ".join(f"{k} {v:.3f}" for k, v in ll.items()) + f"  ({verdict})")
    lines.append(f"  picked the true horizon for {right} of {len(summary['horizons'])} players, "
                 f"{clear} of the picks clear")
    lines += ["", "Expert or novice (mean window value under the experts' learned reward):"]
    for key, row in summary["skill"].items():
        lines.append(f"  {key}: experts {row['experts']:+.3f}, naive {row['naive']:+.3f}, "
                     f"difference {row['difference']:+.3f}")
    return "\n".join(lines)

"""Expert or novice? Leave-one-player-out skill classification by IRL, beside two baselines.

For each labelled player in turn, every rally it plays is removed; on the rest the
expert-versus-novice reward is learned (:class:`~.skill_scores.RewardScorer`), the
held-out player's strokes are scored under it and the player is called an expert when its
mean score is above a threshold chosen from the training players alone
(:mod:`.skill_folds`). Each player gets its score (given as the margin over its fold's
threshold, so one threshold, 0, holds for everyone), a 95 % interval by resampling its
rallies, the predicted class, and a confidence: the share of those resamples that fall on
the predicted side. The same folds run the statistics baseline (logistic regression on
mean documented features) and the source study's reward-difference rule. Accuracy and
AUC get 95 % intervals by resampling players within each group. ``unknown`` players are
scored by a model of every labelled player; they never enter a fit.
"""

from __future__ import annotations

import warnings
import zlib
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd
from joblib import delayed

from ..errors import FitError
from ..irl import make_estimator
from ..irl.data import player_list
from ..parallel import runner
from ..strokes import validate_strokes
from .skill_folds import FoldScore, IRLFolds, RewardDifferenceFolds, StatisticsFolds, without_players
from .skill_scores import SCORES, FittedScorer, RewardScorer, group_means

RESAMPLES = 1000
"""Bootstrap resamples: of a player's rallies (its score) and of the players (accuracy, AUC)."""
LEVEL = 0.95
FEW_LABELS = 6
"""Fewer players than this in either group: the figures are flagged as resting on few labels."""
REASON_BOOTSTRAP = 100
"""Bootstrap resamples of the reward fitted on every labelled player (which preferences set experts apart)."""


@dataclass(frozen=True)
class Classification:
    """One classifier's result: per labelled player and per unknown player, and accuracy and AUC with intervals."""

    name: str
    players: dict[str, dict[str, Any]]
    unknown: dict[str, dict[str, Any]]
    accuracy: float
    auc: float | None
    accuracy_ci: list[float]
    auc_ci: list[float] | None
    rules: list[str] = field(default_factory=list)

    def to_dict(self) -> dict:
        return {"accuracy": self.accuracy, "auc": self.auc, "accuracy_ci": self.accuracy_ci, "auc_ci": self.auc_ci,
                "threshold": 0.0, "players": self.players, "unknown": self.unknown,
                "threshold_rules": sorted(set(self.rules))}


@dataclass(frozen=True)
class SkillStudy:
    """The study: the IRL classifier, the baselines in the same folds, and the reward that sets experts apart."""

    experts: tuple[str, ...]
    novices: tuple[str, ...]
    settings: dict[str, Any]
    irl: Classification
    baselines: dict[str, Classification]
    weights: dict[str, Any]

    @property
    def few_labels(self) -> bool:
        return min(len(self.experts), len(self.novices)) < FEW_LABELS

    def labels_note(self) -> str:
        note = f"{len(self.experts)} experts against {len(self.novices)} novices"
        if self.few_labels:
            share = 1 / (len(self.experts) + len(self.novices))
            note += f": few labels — one player moves the accuracy by {share:.2f}, and the intervals are wide"
        return note

    def to_dict(self) -> dict:
        """Give the study as the JSON ``pingpong-irl classify`` writes."""
        return {**self.irl.to_dict(), "experts": list(self.experts), "novices": list(self.novices),
                "few_labels": self.few_labels, "labels_note": self.labels_note(), **self.settings,
                "weights": self.weights,
                "baselines": {name: c.to_dict() for name, c in self.baselines.items()},
                "diagnostics": {"score": "held-out mean score minus the fold's threshold (expert above 0)",
                                "score_ci": f"{LEVEL:.0%} interval, resampling the player's rallies",
                                "confidence": "share of the resamples on the predicted side of the threshold",
                                "accuracy_ci": "resampling players within each group", "resamples": RESAMPLES}}

    def summary(self) -> str:
        """Give the three classifiers' table and the per-player calls in plain words."""
        s = self.settings
        lines = [f"Expert or novice, leave one player out ({self.labels_note()})",
                 f"IRL: {s['method'].upper()} at H = {s['horizon']}, {s['alternatives']} alternatives, "
                 f"score '{s['score']}'", "", f"  {'classifier':<18} {'accuracy':<22} {'AUC':<22}"]
        for name, c in {"irl": self.irl, **self.baselines}.items():
            lines.append(f"  {name:<18} {_with_ci(c.accuracy, c.accuracy_ci):<22} {_with_ci(c.auc, c.auc_ci):<22}")
        lines += ["", f"  {'player':<14} {'label':<7} {'IRL score':>10} {'95 % interval':>20} {'predicted':>10} "
                      f"{'sure':>5}  " + "  ".join(self.baselines)]
        for player, row in self.irl.players.items():
            low, high = row["score_ci"]
            others = "  ".join(f"{self.baselines[b].players[player]['predicted']:<{len(b)}}" for b in self.baselines)
            lines.append(f"  {player:<14} {row['label']:<7} {row['score']:>+10.3f} {f'[{low:+.3f}, {high:+.3f}]':>20} "
                         f"{row['predicted']:>10} {row['confidence']:>5.2f}  {others}")
        for player, row in self.irl.unknown.items():
            lines.append(f"  {player:<14} {'?':<7} {row['score']:>+10.3f} "
                         f"{'[{:+.3f}, {:+.3f}]'.format(*row['score_ci']):>20} {row['predicted']:>10} "
                         f"{row['confidence']:>5.2f}  (scored by the model of every labelled player)")
        top = sorted(self.weights.items(), key=lambda kv: -abs(kv[1]["per_std"]))[:5]
        lines.append("  what sets the experts apart (per std, 95 % interval): " + ", ".join(
            f"{k} {w['per_std']:+.2f}" + ("" if w["ci"] is None else f" [{w['ci'][0]:+.2f}, {w['ci'][1]:+.2f}]")
            for k, w in top))
        return "\n".join(lines)


def classify_skill(strokes: pd.DataFrame, experts, novices, unknown=None, *, method: str = "mms+mmg",
                   horizon: int = 1, score: str = "value", alternatives: str = "players", threshold: str = "midpoint",
                   features=None, random_state: int = 0, resamples: int = RESAMPLES,
                   reason_bootstrap: int = REASON_BOOTSTRAP, baselines: bool = True, n_jobs=None, fit=None,
                   progress=None) -> SkillStudy:
    """Run the skill study (see the module docstring); give the :class:`SkillStudy`.

    The defaults (MMS and MMG joined, H = 1, the players' windows as alternatives, the threshold
    at the midpoint of the inner held-out groups' means) are the setting that reaches 95 %
    accuracy on the simulated populations at 200 and 400 strokes per player; MMS alone, MMG
    alone and RE fall short at one of them (docs/skill.md), and sampled alternatives cost about
    twenty times more per fit. ``method`` is 're', 'mms', 'mmg' or several joined by '+'.
    ``fit`` (a callable ``(table, experts, novices)`` giving a fitted scorer) replaces the
    IRL fits, for instrumenting them in tests; ``progress`` wraps the list of held-out players.
    """
    table = validate_strokes(strokes)
    experts, novices, unknown = _players(table, experts, novices, unknown)
    if score not in SCORES:
        raise FitError(f"score: expected one of {', '.join(SCORES)}, got {score!r}.",
                       cli=f"--score: expected one of {', '.join(SCORES)}, got {score!r}.")
    scorer = RewardScorer(method, int(horizon), score, alternatives, None if features is None else tuple(features),
                          int(random_state))
    source = RewardScorer(method.split("+")[0], int(horizon), "value", "players", scorer.features,
                          int(random_state))
    classifiers = [IRLFolds(scorer, fit, resamples=resamples, rule=threshold)]
    if baselines:
        classifiers += [StatisticsFolds(table, [*experts, *novices, *unknown], resamples=resamples,
                                        random_state=random_state), RewardDifferenceFolds(source, resamples=resamples)]
    labelled = [*experts, *novices]
    pool = without_players(table, unknown)
    held = progress(labelled) if progress else labelled
    folds = runner(n_jobs)(delayed(_one_fold)(classifiers, table, pool, experts, novices, p, random_state)
                                    for p in held)
    lopo = {c.name: {p: f[c.name] for p, f in zip(labelled, folds, strict=True)} for c in classifiers}
    results = {c.name: _classification(c, table, pool, experts, novices, unknown, lopo[c.name], random_state)
               for c in classifiers}
    weights = _reason(scorer, pool, experts, novices, int(reason_bootstrap), n_jobs)
    settings = {"method": method, "horizon": int(horizon), "score": score, "alternatives": alternatives,
                "threshold_rule": threshold, "random_state": int(random_state)}
    irl = results.pop("irl")
    return SkillStudy(tuple(experts), tuple(novices), settings, irl, results, weights)


def _reason(scorer: RewardScorer, pool, experts, novices, bootstrap: int, n_jobs) -> dict[str, Any]:
    """Give the reward that sets the experts apart, fitted on every labelled player, per std with intervals.

    A combined method's weights are the mean of its parts' weights, each over its groups' gap
    (as its score is, :class:`~.skill_scores.CombinedScorer`); their intervals are the mean of
    the parts' interval ends, which is at least as wide as the combination's own.
    """
    parts = scorer.method.split("+")
    out: dict[str, Any] = {}
    for method in parts:
        reason = make_estimator(method, horizon=scorer.horizon, alternatives=scorer.alternatives, bootstrap=bootstrap,
                                features=None if scorer.features is None else list(scorer.features),
                                random_state=scorer.random_state, n_jobs=n_jobs)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            reason.fit(pool, list(experts), list(novices))
        weights = reason.result_.to_dict()["weights"]
        if len(parts) == 1:
            return weights
        e, n = group_means(FittedScorer(scorer, reason, None), pool, experts, novices)
        gap = len(parts) * (e - n if e != n else 1.0)
        for k, w in weights.items():
            row = out.setdefault(k, {"per_std": 0.0, "raw": 0.0, "ci": [0.0, 0.0] if w["ci"] else None,
                                     "uncertain": False})
            row["per_std"] += w["per_std"] / gap
            row["raw"] += w["raw"] / gap
            row["uncertain"] |= w["uncertain"]
            if row["ci"] is not None and w["ci"] is not None:
                row["ci"] = [row["ci"][0] + w["ci"][0] / gap, row["ci"][1] + w["ci"][1] / gap]
            else:
                row["ci"] = None
    return out


def _one_fold(classifiers, table, pool, experts, novices, player, random_state) -> dict[str, FoldScore]:
    """Run every classifier's fold of held-out ``player`` on the pool without its rallies."""
    train = without_players(pool, [player])
    e = [p for p in experts if p != player]
    n = [p for p in novices if p != player]
    return {c.name: c.fold(table, train, e, n, player, _rng(random_state, player, c.name)) for c in classifiers}


def _classification(classifier, table, pool, experts, novices, unknown, lopo: dict[str, FoldScore],
                    random_state: int) -> Classification:
    """Turn one classifier's fold scores into per-player calls, accuracy and AUC; score the unknown players."""
    players = {p: {"label": "expert" if p in experts else "novice", **_call(f)} for p, f in lopo.items()}
    out = {}
    rules = [f.rule for f in lopo.values()]
    if unknown:
        model, threshold, rule = classifier.final(pool, experts, novices, lopo)
        rules.append(f"unknown players: {rule}")
        for p in unknown:
            out[p] = _call(classifier.score_unknown(model, table, p, threshold, rule, _rng(random_state, p, "final")))
    labels = np.array([row["label"] == "expert" for row in players.values()])
    margins = np.array([row["score"] for row in players.values()], dtype=float)
    accuracy, auc, accuracy_ci, auc_ci = _accuracy_auc(labels, margins, _rng(random_state, "players", "bootstrap"))
    return Classification(classifier.name, players, out, accuracy, auc, accuracy_ci, auc_ci, rules)


def _call(fold: FoldScore) -> dict[str, Any]:
    """Give a player's entry: margin over the threshold, its interval, the predicted class and the confidence."""
    if not np.isfinite(fold.score):
        return {"score": None, "score_ci": None, "predicted": None, "confidence": None, "strokes": 0,
                "fold_threshold": fold.threshold}
    margin = fold.resamples - fold.threshold
    low, high = np.nanpercentile(margin, [50 * (1 - LEVEL), 100 - 50 * (1 - LEVEL)])
    expert = fold.score > fold.threshold
    return {"score": float(fold.score - fold.threshold), "score_ci": [float(low), float(high)],
            "predicted": "expert" if expert else "novice",
            "confidence": float(np.mean(margin > 0) if expert else np.mean(margin <= 0)),
            "raw_score": fold.score, "fold_threshold": fold.threshold, "strokes": fold.strokes}


def _accuracy_auc(labels: np.ndarray, margins: np.ndarray, rng) -> tuple:
    """Give accuracy, AUC and their intervals, resampling players within each group (NaN scores count wrong)."""
    scored = np.where(np.isfinite(margins), margins, np.where(labels, -np.inf, np.inf))
    right = (scored > 0) == labels
    e, n = scored[labels], scored[~labels]
    pairs = (e[:, None] > n[None, :]) + 0.5 * (e[:, None] == n[None, :])
    ce = rng.multinomial(len(e), np.full(len(e), 1 / len(e)), size=RESAMPLES)
    cn = rng.multinomial(len(n), np.full(len(n), 1 / len(n)), size=RESAMPLES)
    accuracy = (ce @ right[labels] + cn @ right[~labels]) / (len(e) + len(n))
    aucs = np.einsum("bi,ij,bj->b", ce, pairs, cn) / (len(e) * len(n))
    tail = [50 * (1 - LEVEL), 100 - 50 * (1 - LEVEL)]
    return (float(right.mean()), float(pairs.mean()), [float(v) for v in np.percentile(accuracy, tail)],
            [float(v) for v in np.percentile(aucs, tail)])


def _players(table, experts, novices, unknown):
    """Give the three player lists, checked: disjoint, each hitting in the table, at least two in each group."""
    hitters = set(table["hitter"].astype(str))
    lists = {"experts": player_list(experts, "experts"), "novices": player_list(novices, "novices"),
             "unknown": player_list(unknown or (), "unknown")}
    seen: dict[str, str] = {}
    for where, ids in lists.items():
        for p in ids:
            if p not in hitters:
                raise _about(where, f"player '{p}' hits no stroke in the stroke table; expected one of "
                                    f"{', '.join(sorted(hitters))}.")
            if p in seen:
                raise _about(where, f"player '{p}' is also in {{{seen[p]}}}; expected each player in one group.",
                             seen[p])
            seen[p] = where
    for where in ("experts", "novices"):
        if len(lists[where]) < 2:
            raise _about(where, f"{len(lists[where])} player{'' if len(lists[where]) == 1 else 's'} given; "
                                f"expected at least two (one is held out and the group must stay in its fit).")
    return lists["experts"], lists["novices"], lists["unknown"]


def _about(argument: str, text: str, other: str | None = None) -> FitError:
    """Give the error about a player list, named as the API has it and as the command line's flag."""
    plain = text.replace("{" + other + "}", other) if other else text
    flagged = text.replace("{" + other + "}", f"--{other}") if other else text
    return FitError(f"{argument}: {plain}", cli=f"--{argument}: {flagged}")


def _rng(seed: int, *keys: str) -> np.random.Generator:
    """Give a generator that depends on the seed and the keys only (the same draws whatever runs in parallel)."""
    return np.random.default_rng([int(seed), *(zlib.crc32(k.encode()) for k in keys)])


def _with_ci(value, ci) -> str:
    if value is None:
        return "—"
    return f"{value:.2f}" + ("" if ci is None else f" [{ci[0]:.2f}, {ci[1]:.2f}]")

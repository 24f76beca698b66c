"""The main job's studies: every question the toolkit answers, asked of a simulation whose answers are known.

:func:`run_demo_studies` plays the built-in ``paper`` scenario (two skilled players who
plan three shots ahead, five naive ones who plan one, a skilled opponent and a random
player; the simulation is kept in the disk cache, :mod:`.simulation_cache`) and then:

* **what each player tries to achieve** — every method (RE, MMS, MMG) at H = 1–3 on the
  experts against the naive players, and RE on each expert alone at its horizon, each
  compared with the true reward (cosine of standardised, cell-centred weights);
* **how far ahead each subject plans** — the horizon study (:mod:`.horizons`) per subject, on
  the horizon-test features its verdict rests on (``pingpong-irl horizons`` adds every feature);
* **who is an expert** — the skill study (:mod:`.skill`), leave one player out;
* **which styles exist** — Dirichlet-process clustering of the subjects (:mod:`pingpong_irl.cluster`).

Every answer sits beside the truth it is checked against. Writing the folder and the
report is the report layer's job (:mod:`pingpong_irl.report.demo`).
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from ..irl import RelativeEntropyIRL, make_estimator, reward_cosine
from .simulation_cache import cached_simulation

SCENARIO = "paper"
"""The built-in scenario the demo plays (package data; ``simulator/paper.toml`` is the same file)."""
HORIZONS = (1, 2, 3)
METHODS = ("re", "mms", "mmg")


@dataclass
class DemoStudies:
    """What the demo found: the simulation, its truth, and each study's result as plain data."""

    scenario: str
    strokes: pd.DataFrame = field(repr=False)
    truth: dict[str, Any] = field(repr=False)
    simulation: dict[str, Any]
    experts: list[str]
    novices: list[str]
    rewards: dict[str, Any]
    horizons: dict[str, Any]
    classify: dict[str, Any] | None
    cluster: dict[str, Any] | None
    timings: dict[str, float] = field(default_factory=dict)

    def summary(self) -> dict[str, Any]:
        """Give the studies' results (everything but the strokes) as JSON-ready data."""
        return {"scenario": self.scenario, "simulation": self.simulation, "experts": self.experts,
                "novices": self.novices, "rewards": self.rewards, "horizons": self.horizons,
                "classify": self.classify, "cluster": self.cluster,
                "timings_s": {k: round(v, 1) for k, v in self.timings.items()}}


def run_demo_studies(*, scenario: str | Path = SCENARIO, seed: int | None = None, n_jobs: int | None = 2,
                     progress: Callable | None = None, quick: bool = False) -> DemoStudies:
    """Simulate ``scenario`` (cached) and run every study on it; ``progress(iterable, desc)`` wraps each step.

    ``quick`` runs the smaller version the tests use (H = 1–2, fewer methods and resamples).
    """
    import time

    step = progress or (lambda items, desc=None: items)
    timings: dict[str, float] = {}
    start = time.perf_counter()
    result, label = cached_simulation(scenario, seed=seed, n_jobs=n_jobs or 1)
    strokes, truth = result.strokes, result.truth
    players = truth["players"]
    experts = sorted(p for p in players if p.startswith("expert"))
    novices = sorted(p for p in players if p.startswith("naive"))
    if not experts or not novices:
        from ..errors import FitError

        raise FitError(f"{label}: the demo needs players named expert_* and naive_*; found "
                       f"{', '.join(sorted(players))}.")
    timings["simulation"] = time.perf_counter() - start
    horizons = HORIZONS[:2] if quick else HORIZONS
    methods = METHODS[:1] if quick else METHODS

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # each fit keeps its warnings in its diagnostics
        start = time.perf_counter()
        rewards = _rewards(strokes, experts, novices, players, horizons, methods, step)
        timings["rewards"] = time.perf_counter() - start
        start = time.perf_counter()
        horizon_study = _horizon_study(strokes, experts, novices, players, max(horizons), n_jobs, step)
        timings["horizons"] = time.perf_counter() - start
        start = time.perf_counter()
        classify = _classify(strokes, experts, novices, n_jobs, quick)
        timings["classify"] = time.perf_counter() - start
        start = time.perf_counter()
        cluster = _cluster(strokes, experts + novices, players, seed)
        timings["cluster"] = time.perf_counter() - start
    return DemoStudies(label, strokes, truth, result.summary(), experts, novices, rewards, horizon_study, classify,
                       cluster, timings)


def _rewards(strokes, experts, novices, players, horizons, methods, step) -> dict:
    """Fit every method and horizon on the experts against the novices, and RE on each expert alone."""
    truth = pd.DataFrame([players[p]["weights"] for p in experts]).fillna(0.0).mean().to_dict()
    table: dict[str, dict[str, float]] = {}
    for method, horizon in step([(m, h) for m in methods for h in horizons], "rewards"):
        est = make_estimator(method, horizon=horizon, random_state=0).fit(strokes, experts, novices)
        table.setdefault(method, {})[f"H{horizon}"] = round(
            reward_cosine(truth, est.raw_weights_, est.feature_scale_["std"]), 3)
    own = {}
    for expert in experts:
        horizon = int(players[expert]["horizon"])
        est = RelativeEntropyIRL(horizon=horizon, random_state=0).fit(strokes, [expert])
        top = est.weights_.abs().sort_values(ascending=False).index[:5]
        own[expert] = {"horizon": horizon,
                       "cosine_to_truth": round(reward_cosine(players[expert]["weights"], est.raw_weights_,
                                                              est.feature_scale_["std"]), 3),
                       "strongest_per_std": {name: round(float(est.weights_[name]), 3) for name in top}}
    return {"experts_against_novices": table, "experts_alone": own,
            "truth": "cosine of standardised, cell-centred weights to the true reward (1 is perfect)"}


def _horizon_study(strokes, experts, novices, players, max_horizon, n_jobs, step) -> dict:
    """Run the horizon study on each subject alone; give per player its verdict beside the truth."""
    from .horizons import compare_horizons

    out = {}
    for player in step(experts + novices, "horizons"):
        study = compare_horizons(strokes, [player], None, method="re", max_horizon=max_horizon, random_state=0,
                                 feature_sets=("horizon_test",), n_jobs=n_jobs)
        found = study.to_dict()
        out[player] = {"true_horizon": int(players[player]["horizon"]), "best_horizon": found["best_horizon"],
                       "reason": found["reason"], "study": found}
    return out


def _classify(strokes, experts, novices, n_jobs, quick) -> dict:
    """Classify the subjects as expert or novice, leaving each out in turn (the skill study)."""
    from .skill import classify_skill

    return classify_skill(strokes, experts=experts, novices=novices, n_jobs=n_jobs).to_dict()


def _cluster(strokes, subjects, players, seed) -> dict:
    """Group the subjects by style with the Dirichlet-process mixture; give the clusters beside the true groups."""
    from ..cluster import cluster_styles

    result = cluster_styles(strokes, "dpgmm", subjects, None, 1, random_state=0 if seed is None else seed)
    found = result.to_dict()
    found["true_groups"] = {p: ("expert" if p.startswith("expert") else "naive") for p in subjects}
    found["true_horizons"] = {p: int(players[p]["horizon"]) for p in subjects}
    return found

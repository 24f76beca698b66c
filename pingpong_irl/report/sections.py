"""The report's sections: each turns one kind of result into text, tables and figures for the page.

Every function gives a section mapping for :func:`~pingpong_irl.report.page.render_page`
(``id``, ``title``, ``paragraphs``, ``bullets``, ``tables``, ``figures``). Sections of
studies that were not run are not made; the numbers shown are the results' own.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import pandas as pd

from .availability import availability, availability_figure
from .cells import cell_map_figure
from .clusters import coassignment_figure, style_map_figure
from .horizons import horizon_figure
from .page import PageFigure, Table
from .rallies import example_rallies, rally_figure
from .shapes import CLEAR, cluster_parts, horizon_blocks, skill_frame, weight_frame
from .skill import skill_figure
from .weights import weights_figure
from .words import describe_player

PLAYERS_PER_WEIGHT_FIGURE = 4
"""Players drawn together in one weights figure (more would crowd each feature's row)."""


def players_section(table: pd.DataFrame, roles: Mapping[str, str]) -> dict:
    """Give the players table: strokes, rallies, matches, handedness (unknown said), role."""
    rows = [[r["player"], roles.get(r["player"], "–"), int(r["strokes"]), int(r["rallies"]), int(r["matches"]),
             r["handedness"], int(r["rallies_won"])] for r in table.to_dict(orient="records")]
    unknown = int((table["handedness"] == "unknown").sum())
    text = [f"{len(table)} players. Handedness is as recorded in the table; unknown for {unknown} of them."]
    return {"id": "players", "title": "Players", "paragraphs": text,
            "tables": [Table(["player", "role", "strokes hit", "rallies", "matches", "handedness", "rallies won"],
                             rows)]}


def preferences_section(player_fits: Mapping[str, dict], group_fits: Mapping[str, dict],
                        hands: Mapping[str, str | None], settings: Mapping) -> dict:
    """Give what each player prefers in words, the weights figures, the table-cell maps and the weights table."""
    bullets = [describe_player(player, fit)["sentence"] for player, fit in player_fits.items()]
    against = "experts against novices" if settings.get("novices") else "experts against every other player"
    bullets += [describe_player(against, fit)["sentence"] for fit in group_fits.values()]
    how_sure = (f"with {settings['bootstrap']} rally-bootstrap resamples for the 95 % intervals. A preference is "
                f"called clear when its interval excludes 0; otherwise the data cannot tell its sign."
                if settings["bootstrap"] else "without bootstrap: no intervals, so how sure each weight is is unknown.")
    paragraphs = [f"Each player's reward is fitted alone with relative-entropy IRL (sampled alternatives, horizon "
                  f"{settings['horizon']}), {how_sure}"]
    figures = []
    label = f"RE, H = {settings['horizon']}"
    players = list(player_fits)
    for start in range(0, len(players), PLAYERS_PER_WEIGHT_FIGURE):
        chunk = players[start:start + PLAYERS_PER_WEIGHT_FIGURE]
        fits = {p: {label: player_fits[p]} for p in chunk}
        part = start // PLAYERS_PER_WEIGHT_FIGURE + 1
        name = "weights" if len(players) <= PLAYERS_PER_WEIGHT_FIGURE else f"weights_{part}"
        figures.append(PageFigure.of(name, f"Reward weights per feature std with 95 % intervals: {', '.join(chunk)}. "
                                           f"Hollow grey: the interval covers 0 (cannot tell).", weights_figure(fits)))
    if group_fits:
        figures.append(PageFigure.of("weights_experts", f"The {against}, per method "
                                     "(weights per feature std, 95 % intervals).",
                                     weights_figure({"experts": dict(group_fits)})))
    cell_fits = {p: f for p, f in player_fits.items() if _has_cells(f)}
    if "RE" in group_fits and _has_cells(group_fits["RE"]):
        cell_fits["experts (RE)"] = group_fits["RE"]
    if cell_fits:
        figures.append(PageFigure.of("cells", "Where each player likes to land the ball: the nine cell weights "
                                     "(centred) over the receiver's half, seen from the hitter's end. Hatched: "
                                     "cannot tell.", cell_map_figure(cell_fits, handedness=hands)))
    table = _weights_table({**player_fits, **{f"experts ({k})": v for k, v in group_fits.items()}})
    return {"id": "preferences", "title": "What each player prefers", "paragraphs": paragraphs,
            "bullets": bullets, "figures": figures, "tables": [table]}


def availability_section(reports: Mapping[str, Mapping], notes: Sequence[str]) -> dict:
    """Give what each dataset can and cannot supply, and the records its loader dropped."""
    rows, dropped_rows = [], []
    for name, report in reports.items():
        part = availability(report, name)
        rows.append([name, len(part["available"]), ", ".join(part["unavailable"]) or "none"])
        dropped_rows += [[name, reason, int(count)] for reason, count in part["dropped"].items()]
    tables = [Table(["dataset", "features available", "unavailable"], rows)]
    if dropped_rows:
        tables.append(Table(["dataset", "dropped because", "records"], dropped_rows))
    reasons = [f"{name} cannot supply {feature}: {why}." for name, report in reports.items()
               for feature, why in availability(report, name)["unavailable"].items()]
    return {"id": "data", "title": "What the data can and cannot supply", "paragraphs": list(notes),
            "bullets": reasons, "tables": tables,
            "figures": [PageFigure.of("availability", "Features each dataset supplies, and the source records "
                                      "dropped by reason.", availability_figure(reports))]}


def horizons_section(result: Mapping) -> dict:
    """Give the horizon study: its curves, a table per feature set and the pick in words."""
    blocks = horizon_blocks(result)
    from ..studies.horizons import ONE_SHOT_MEANING

    bullets, tables = [], []
    for name, block in blocks.items():
        best = block["best_horizon"]
        bullets.append(f"{name}: " + (
            "the horizons are not distinguishable (no pick the data supports)." if best is None else
            f"the held-out likelihood picks H = {best}." if best > 1 else
            f"the held-out likelihood picks H = 1: {ONE_SHOT_MEANING}."))
        frame = block["frame"]
        tables.append(Table(["H", "held-out log-likelihood [nats/shot]", "95 % interval", "reward difference",
                             "AUC"],
                            [[int(r.horizon), r.loglik, f"{r.loglik_low:.3f} to {r.loglik_high:.3f}",
                              r.reward_difference, r.auc] for r in frame.itertuples()], caption=name))
    return {"id": "horizons", "title": "How far ahead players plan", "bullets": bullets, "tables": tables,
            "figures": [PageFigure.of("horizons", "Held-out log-likelihood (95 % interval), reward difference and "
                                      "AUC against the planning horizon; the star marks the pick.",
                                      horizon_figure(result))]}


def skill_section(result: Mapping) -> dict:
    """Give the skill study: accuracy, AUC, each player's score and class, and the baselines."""
    frame = skill_frame(result)
    wrong = [p for p, r in frame.iterrows() if r["predicted"] is not None and r["predicted"] != r["label"]]
    bullets = [f"Accuracy {_num(result.get('accuracy'))}, AUC {_num(result.get('auc'))} (leave-one-player-out)."]
    if result.get("few_labels") and result.get("labels_note"):
        bullets[0] = bullets[0][:-1] + f"; {result['labels_note']}."
    bullets.append("Misclassified: " + ", ".join(wrong) + "." if wrong else "Every player is classified as labelled.")
    rows = [[p, r["label"], r["score"], f"{r['low']:.3f} to {r['high']:.3f}", r["predicted"] or "–"]
            for p, r in frame.sort_values("score", ascending=False).iterrows()]
    tables = [Table(["player", "label", "score", "95 % interval", "predicted"], rows)]
    baselines = result.get("baselines") or {}
    if baselines:
        tables.append(Table(["classifier", "accuracy", "AUC"],
                            [[name, _float(b.get("accuracy")), _float(b.get("auc"))] for name, b in baselines.items()],
                            caption="Baselines"))
    return {"id": "skill", "title": "Expert or novice", "bullets": bullets, "tables": tables,
            "figures": [PageFigure.of("skill", "Each player's score with its interval; colour: label, marker: "
                                      "predicted class; dashed: the decision threshold.", skill_figure(result))]}


def clusters_section(result: Mapping, player_fits: Mapping[str, dict]) -> dict:
    """Give the style clustering: the co-assignment matrix, players by style and each cluster's preferences."""
    parts = cluster_parts(result)
    groups: dict[str, list[str]] = {}
    for player in parts["order"]:
        groups.setdefault(parts["assignments"][player], []).append(player)
    bullets = [f"cluster {label}: {', '.join(members)}" for label, members in groups.items()]
    bullets += [describe_player(f"cluster {label}", {"weights": weights, "method": "cluster", "horizon": "–"}
                                )["sentence"] for label, weights in parts["clusters"].items() if weights]
    figures = []
    if parts["matrix"] is not None:
        figures.append(PageFigure.of("coassignment", "Posterior probability that two players share a cluster, "
                                     "players ordered by their MAP cluster.", coassignment_figure(result)))
    shared = {p: player_fits[p] for p in parts["order"] if p in player_fits}
    if len(shared) >= 3:
        figures.append(PageFigure.of("styles", "Players placed by the first two principal components of their "
                                     "own weights, coloured by MAP cluster.",
                                     style_map_figure(shared, parts["assignments"],
                                                      k_posterior=parts["k_posterior"] or None)))
    posterior = ", ".join(f"k = {k}: {p:.2f}" for k, p in sorted(parts["k_posterior"].items()))
    paragraphs = [f"{result.get('n_clusters', len(groups))} clusters (MAP)."
                  + (f" Posterior over the number of clusters: {posterior}." if posterior else "")]
    return {"id": "clusters", "title": "Which players share a style", "paragraphs": paragraphs,
            "bullets": bullets, "figures": figures}


def rallies_section(strokes: pd.DataFrame, tracks: pd.DataFrame | None, n: int = 3) -> dict:
    """Give example rallies drawn from above and from the side (from the ball track when given)."""
    figures = []
    for i, (match, rally) in enumerate(example_rallies(strokes, n)):
        figures.append(PageFigure.of(f"rally_{i + 1}", f"Rally {rally} of {match}, from above and from the side.",
                                     rally_figure(strokes, match, rally, tracks)))
    how = ("measured ball tracks" if tracks is not None else
           "the stroke rows: straight segments from each hit to its bounce, since the flight is not recorded")
    return {"id": "rallies", "title": "Example rallies",
            "paragraphs": [f"A typical rally, a long one and one won outright, drawn from {how}."],
            "figures": figures}


# --- helpers -------------------------------------------------------------------------

def _has_cells(fit: Mapping) -> bool:
    return any(name.startswith("cell_") for name in fit.get("weights", {}))


def _weights_table(fits: Mapping[str, dict]) -> Table:
    """Give one row per feature, one column per fit: the weight per std, starred when clear."""
    frames = {label: weight_frame(fit, label) for label, fit in fits.items()}
    names = list(dict.fromkeys(n for f in frames.values() for n in f.index))
    rows = []
    for name in names:
        row = [name]
        for frame in frames.values():
            if name not in frame.index or pd.isna(frame.at[name, "per_std"]):
                row.append("–")
                continue
            value = frame.at[name, "per_std"]
            row.append(f"{value:+.3f}" + (" *" if frame.at[name, "status"] == CLEAR else ""))
        rows.append(row)
    return Table(["feature", *frames], rows, caption="Weights per feature std; * marks a 95 % interval that "
                                                     "excludes 0; – not fitted.")


def _num(value) -> str:
    return "–" if value is None else f"{float(value):.2f}"


def _float(value) -> float | str:
    return "–" if value is None else float(value)

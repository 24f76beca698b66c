"""Inputs shared by the report tests: a small simulation with tracks, fits on it, and study results.

The study results follow the shapes the horizon, classify and cluster commands write
(their JSON); their numbers are made up for the tests, which check how they are drawn
and told, not what the studies find.
"""

from __future__ import annotations

import io
from functools import lru_cache
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
SAMPLE = REPO / "data" / "sample_strokes.csv"

SCENARIO = {
    "simulation": {"seed": 11},
    "players": [
        {"id": "server", "horizon": 1, "rationality": 6.0, "execution_noise": 0.05,
         "weights": {"cell_long_bh": 1.0, "won": 3.0, "lost": -3.0}},
        {"id": "returner", "handedness": "left", "horizon": 1, "rationality": 4.0, "execution_noise": 0.06,
         "weights": {"edge_side": 0.8, "won": 2.0, "lost": -2.0}},
    ],
    "matches": [{"players": ["server", "returner"], "rallies": 40}],
}


@lru_cache(maxsize=1)
def simulated():
    """Give (strokes, tracks) of a short simulated match between a right- and a left-handed player."""
    from pingpong_irl.sim import parse_scenario, simulate

    result = simulate(parse_scenario(SCENARIO), tracks=True)
    return result.strokes, result.tracks


@lru_cache(maxsize=1)
def sample_fits() -> dict:
    """Give RE fits (with a small bootstrap) of the sample table's expert and novice, as result dicts."""
    import warnings

    import pingpong_irl as pp

    strokes = pp.read_strokes(SAMPLE)
    out = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for player in ("expert", "novice"):
            est = pp.RelativeEntropyIRL(horizon=1, bootstrap=8, random_state=0).fit(strokes, [player])
            out[player] = est.result_.to_dict()
    return out


def fit_dict(weights: dict[str, tuple], method: str = "re", horizon: int = 1, n_windows: int = 400) -> dict:
    """Give an IRL result dict with ``weights[name] = (per_std, low, high)`` (None bounds: no interval)."""
    out = {}
    for name, (value, low, high) in weights.items():
        out[name] = {"per_std": value, "raw": value * 2.0, "ci": None if low is None else [low, high]}
    return {"method": method, "horizon": horizon, "experts": ["p"], "baseline": [], "weights": out,
            "feature_scale": {}, "diagnostics": {"n_windows": n_windows, "warnings": []}, "settings": {}}


def horizons_result() -> dict:
    """Give a horizon study result with two feature sets; one has a null reward difference at H = 3."""
    def block(best, loglik, reward, auc):
        return {"best_horizon": best, "by_horizon": [
            {"horizon": h, "heldout_loglik": ll, "heldout_loglik_ci": [ll - 0.05, ll + 0.05],
             "reward_difference": rd, "auc": a} for h, ll, rd, a in zip((1, 2, 3), loglik, reward, auc, strict=True)],
            "feature_sets": {}, "diagnostics": {}}
    return {"all features": block(2, [-3.30, -3.22, -3.28], [0.10, 0.16, None], [0.62, 0.70, 0.66]),
            "without proxies": block(None, [-3.31, -3.30, -3.31], [0.05, 0.05, 0.04], [0.55, 0.56, 0.55])}


def classify_result() -> dict:
    """Give a skill result: four experts and four novices, one expert predicted novice."""
    scores = {"e1": 0.40, "e2": 0.31, "e3": 0.22, "e4": 0.02, "n1": 0.08, "n2": -0.05, "n3": -0.12, "n4": -0.20}
    players = {p: {"label": "expert" if p[0] == "e" else "novice", "score": s, "score_ci": [s - 0.06, s + 0.06],
                   "predicted": "expert" if s > 0.1 else "novice"} for p, s in scores.items()}
    return {"accuracy": 0.875, "auc": 0.9375, "threshold": 0.1, "players": players,
            "baselines": {"ball speed only": {"accuracy": 0.625, "auc": 0.69, "threshold": 11.0, "players": {}}}}


def cluster_result(players=("a1", "b1", "a2", "b2", "a3")) -> dict:
    """Give a cluster result in which players named a* share cluster '0' and b* cluster '1'."""
    groups = np.array([p[0] for p in players])
    matrix = np.where(groups[:, None] == groups[None, :], 0.9, 0.15)
    np.fill_diagonal(matrix, 1.0)
    return {"n_clusters": 2, "assignments": {p: "0" if p[0] == "a" else "1" for p in players},
            "coassignment": {"players": list(players), "matrix": matrix.tolist()},
            "clusters": {"0": {"ball_speed": {"per_std": 0.5, "raw": 0.1, "ci": [0.2, 0.8]}},
                         "1": {"ball_speed": {"per_std": -0.1, "raw": -0.02, "ci": [-0.4, 0.2]}}},
            "k_posterior": {"1": 0.1, "2": 0.75, "3": 0.15}, "diagnostics": {}}


def decode_png(data: bytes) -> np.ndarray:
    """Give a PNG's pixels (fails on anything that is not a whole PNG)."""
    from PIL import Image

    image = Image.open(io.BytesIO(data))
    assert image.format == "PNG"
    image.load()
    return np.asarray(image)

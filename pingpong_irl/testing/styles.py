"""Style scenarios with known groups: several players per playing style, for clustering checks.

:func:`style_scenario` gives scenario data (what :func:`pingpong_irl.sim.parse_scenario`
reads) in which every player of a style shares that style's reward, each weight scaled
by its own factor 1 + ``spread`` · z (z standard normal, drawn with ``seed``) so that
styles overlap, with equal skill otherwise; each plays ``rallies`` against one opponent,
and a random player (rationality 0) plays the opponent too. ``meta.style_groups`` holds
the truth, as in ``simulator/styles.toml``.
"""

from __future__ import annotations

import numpy as np

STYLE_WEIGHTS: dict[str, dict[str, float]] = {
    "attacker": {"ball_speed": 0.12, "smash": 0.8, "angle_elevation": -1.0, "won": 3.0, "lost": -3.0},
    "placer": {"edge_side": -1.5, "edge_end": -1.0, "opp_distance": 0.8, "won": 3.0, "lost": -3.0},
    "jammer": {"elbow_distance": -1.5, "opp_motion": -0.6, "cell_mid_mid": 0.6, "won": 3.0, "lost": -3.0},
}
"""The three styles of ``simulator/styles.toml`` (its first player of each), raw units."""


def style_scenario(players_per_style: int, rallies: int, *, styles: dict[str, dict[str, float]] | None = None,
                   spread: float = 0.25, horizon: int = 1, seed: int = 0) -> dict:
    """Give scenario data with ``players_per_style`` players of each style, ``rallies`` each against one opponent."""
    styles = STYLE_WEIGHTS if styles is None else styles
    rng = np.random.default_rng(seed)
    body = {"rationality": 6.0, "execution_noise": 0.05, "max_speed": 28.0, "horizon": int(horizon)}
    players = [{"id": "opponent", "horizon": 1, "rationality": 5.0, "execution_noise": 0.05,
                "weights": {"cell_long_mid": 0.3, "opp_distance": 0.5, "won": 3.0, "lost": -3.0}},
               {"id": "random", "horizon": 1, "rationality": 0.0, "execution_noise": 0.08}]
    groups = {}
    for style, weights in styles.items():
        for k in range(1, players_per_style + 1):
            pid = f"{style}_{k}"
            factors = 1.0 + spread * rng.standard_normal(len(weights))
            scaled = {name: float(w if name in ("won", "lost") else w * f)
                      for (name, w), f in zip(weights.items(), factors, strict=True)}
            players.append({"id": pid, **body, "weights": scaled})
            groups[pid] = style
    matches = [{"players": [pid, "opponent"], "rallies": int(rallies)} for pid in [*groups, "random"]]
    return {"meta": {"style_groups": groups}, "simulation": {"seed": int(seed), "dt": 0.0005},
            "players": players, "matches": matches}

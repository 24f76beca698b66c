"""Skill populations with known labels: experts and novices with varied rewards, horizons, noise and footwork.

:func:`skill_scenario` gives scenario data (what :func:`pingpong_irl.sim.parse_scenario`
reads) with ``n_experts`` experts and ``n_novices`` novices. Each player's reward is one
of its group's reward families (:data:`EXPERT_REWARDS`, :data:`NOVICE_REWARDS`, after the
built-in ``paper`` scenario) with every weight scaled by its own factor 1 + ``spread`` · z;
horizon, rationality, execution noise, reaction time, running speed and top ball speed
are drawn per player from the group's ranges (:data:`EXPERT_BODY`, :data:`NOVICE_BODY`),
so the groups overlap in no single number by construction but differ on average.

``opponents="same"``: everyone plays one opponent. ``opponents="crossed"``: a strong and a
weak opponent, most experts playing the strong one and most novices the weak one (a
quarter of each group the other way round), so the situation a player faced is confounded
with its label. ``meta.skill`` holds the labels and ``meta.opponent_of`` whom each faced.
"""

from __future__ import annotations

import numpy as np

EXPERT_REWARDS: tuple[dict[str, float], ...] = (
    {"cell_long_bh": 1.0, "cell_mid_bh": 0.6, "cell_long_fh": -0.6, "cell_mid_fh": -0.5, "angle_elevation": -1.5,
     "angle_lateral": 0.8, "opp_distance": 1.2, "elbow_distance": -0.5},
    {"cell_long_bh": 0.8, "cell_mid_bh": 0.8, "cell_long_fh": -0.5, "angle_elevation": -1.2, "angle_lateral": 1.0,
     "opp_distance": 1.0},
    {"cell_long_fh": 0.7, "edge_side": -1.2, "opp_distance": 1.0, "ball_speed": 0.06, "angle_elevation": -1.0},
)
"""Expert reward families (raw units; ``won`` +3 and ``lost`` −3 are added to each)."""
NOVICE_REWARDS: tuple[dict[str, float], ...] = (
    {"cell_mid_mid": 0.6, "edge_side": 0.8, "ball_speed": 0.05},
    {"cell_long_mid": 0.5, "edge_end": 0.4, "ball_speed": 0.08},
    {"cell_mid_fh": 0.5, "cell_long_fh": 0.4, "edge_side": 0.5},
    {"cell_mid_mid": 0.4, "angle_elevation": 0.5, "ball_speed": 0.06},
)
"""Novice reward families (raw units; ``won`` +2 and ``lost`` −2 are added to each)."""
EXPERT_BODY = {"horizon": (2, 3), "rationality": (5.0, 8.0), "execution_noise": (0.04, 0.07),
               "reaction_time": (0.14, 0.19), "max_lateral_speed": (2.8, 3.4), "max_speed": (24.0, 30.0)}
"""Ranges of an expert's horizon (whole numbers, inclusive) and body (uniform)."""
NOVICE_BODY = {"horizon": (1, 2), "rationality": (2.0, 5.0), "execution_noise": (0.06, 0.12),
               "reaction_time": (0.17, 0.26), "max_lateral_speed": (2.2, 3.0), "max_speed": (15.0, 25.0)}
"""Ranges of a novice's horizon and body: they overlap the experts' at the edges."""
OPPONENTS = {
    "strong": {"horizon": 2, "rationality": 7.0, "execution_noise": 0.04, "reaction_time": 0.14,
               "max_lateral_speed": 3.4, "max_speed": 30.0,
               "weights": {"cell_long_bh": 0.5, "edge_side": -0.6, "opp_distance": 1.0, "ball_speed": 0.08,
                           "won": 3.0, "lost": -3.0}},
    "weak": {"horizon": 1, "rationality": 2.5, "execution_noise": 0.1, "reaction_time": 0.24,
             "max_lateral_speed": 2.4, "max_speed": 17.0,
             "weights": {"cell_mid_mid": 0.5, "ball_speed": 0.04, "won": 2.0, "lost": -2.0}},
}
"""The opponents: ``same`` uses the strong one only; ``crossed`` both."""
CROSSED_SHARE = 0.25
"""Share of each group that faces the other group's usual opponent in the ``crossed`` setting."""


def skill_scenario(n_experts: int, n_novices: int, rallies: int, *, spread: float = 0.3, opponents: str = "same",
                   seed: int = 0) -> dict:
    """Give scenario data of ``n_experts`` experts and ``n_novices`` novices, ``rallies`` each (see the module)."""
    if opponents not in ("same", "crossed"):
        raise ValueError(f"opponents: expected 'same' or 'crossed', got {opponents!r}.")
    rng = np.random.default_rng(seed)
    players = [{"id": f"opponent_{name}", **profile} for name, profile in OPPONENTS.items()
               if opponents == "crossed" or name == "strong"]
    labels, faced = {}, {}
    for group, count, families, body, outcome in (("expert", n_experts, EXPERT_REWARDS, EXPERT_BODY, 3.0),
                                                  ("novice", n_novices, NOVICE_REWARDS, NOVICE_BODY, 2.0)):
        crossed = set(rng.choice(count, size=int(round(CROSSED_SHARE * count)), replace=False).tolist())
        for k in range(count):
            pid = f"{group}_{k + 1:02d}"
            family = families[k % len(families)]
            factors = 1.0 + spread * rng.standard_normal(len(family))
            weights = {name: float(w * f) for (name, w), f in zip(family.items(), factors, strict=True)}
            low, high = body["horizon"]
            profile = {"horizon": int(rng.integers(low, high + 1)),
                       "handedness": "left" if rng.random() < 0.2 else "right",
                       **{name: round(float(rng.uniform(*body[name])), 4) for name in body if name != "horizon"}}
            players.append({"id": pid, **profile, "weights": {**weights, "won": outcome, "lost": -outcome}})
            labels[pid] = group
            usual = "strong" if group == "expert" else "weak"
            other = "weak" if group == "expert" else "strong"
            faced[pid] = "strong" if opponents == "same" else (other if k in crossed else usual)
    matches = [{"players": [pid, f"opponent_{faced[pid]}"], "rallies": int(rallies)} for pid in labels]
    return {"meta": {"skill": labels, "opponent_of": faced}, "simulation": {"seed": int(seed), "dt": 0.0005},
            "players": players, "matches": matches}

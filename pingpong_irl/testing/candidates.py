"""Synthetic candidate sets whose players choose by known rewards, for testing style clustering.

Each player belongs to a group with a known reward θ_g (per std). Every shot offers
``n_candidates`` candidates with i.i.d. standard-normal features, and the player picks
one by softmax(θ_g·F): the chosen candidate is put first, as
:func:`pingpong_irl.irl.candidate_sets` orders them. The features are already on the
standard scale (mean 0, std 1), so recovered rewards compare with θ_g directly.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..irl import CandidateSets


def synthetic_candidate_sets(rewards, players_per_group: int, shots_per_player: int, *, n_candidates: int = 16,
                             random_state=None) -> tuple[CandidateSets, pd.Series]:
    """Give candidate sets of ``players_per_group`` players per reward (rows of ``rewards`` (G, d)) and their groups.

    Players are named ``g{group}_p{index}``; the Series maps each to its group number.
    """
    rewards = np.atleast_2d(np.asarray(rewards, dtype=float))
    rng = np.random.default_rng(random_state)
    groups, d = rewards.shape
    names = tuple(f"f{j}" for j in range(d))
    players = [f"g{g}_p{i}" for g in range(groups) for i in range(players_per_group)]
    truth = pd.Series(np.repeat(np.arange(groups), players_per_group), index=players, name="group")
    n = len(players) * shots_per_player
    x = rng.standard_normal((n, n_candidates, d))
    theta = rewards[np.repeat(truth.to_numpy(), shots_per_player)]
    scores = np.einsum("ncd,nd->nc", x, theta)
    p = np.exp(scores - scores.max(axis=1, keepdims=True))
    p /= p.sum(axis=1, keepdims=True)
    chosen = (p.cumsum(axis=1) > rng.random((n, 1))).argmax(axis=1)
    first = x[np.arange(n), chosen].copy()
    x[np.arange(n), chosen] = x[:, 0]
    x[:, 0] = first
    scale = pd.DataFrame({"mean": np.zeros(d), "std": np.ones(d)}, index=pd.Index(names, name="feature"))
    player = np.repeat(np.array(players, dtype=object), shots_per_player)
    rally = np.arange(n) // 4
    sets = CandidateSets(x, np.ones((n, n_candidates), dtype=bool), player, rally, names, scale,
                         {"synthetic": True, "groups": groups})
    return sets, truth

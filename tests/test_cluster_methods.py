"""The three clustering methods on synthetic candidate sets with known rewards, and their results."""

import numpy as np
import pandas as pd
import pytest

from pingpong_irl.cluster import DPMIRL, EMIRL, DPGMMClustering, adjusted_rand_index, anid, split_rhat
from pingpong_irl.testing.candidates import synthetic_candidate_sets

SEPARATED = np.array([[1.5, -1.0, 0.0, 0.5], [-1.0, 1.0, 1.2, -0.5]])
"""Two rewards far apart (per std)."""


def dpm(**params):
    return DPMIRL(n_sweeps=200, n_chains=2, n_jobs=1, progress=False, random_state=0, **params)


def test_dpm_irl_splits_two_well_separated_rewards():
    sets, truth = synthetic_candidate_sets(SEPARATED, 3, 60, n_candidates=8, random_state=1)
    result = dpm().fit(sets).result_
    assert result.n_clusters == 2
    assert adjusted_rand_index(truth[result.labels.index], result.labels) == 1.0
    assert result.k_posterior[2] > 0.9


def test_dpm_irl_merges_players_who_share_one_reward():
    sets, _ = synthetic_candidate_sets(SEPARATED[:1], 6, 60, n_candidates=8, random_state=2)
    result = dpm().fit(sets).result_
    assert result.n_clusters == 1
    assert result.coassignment.to_numpy().min() > 0.9


def test_dpm_irl_cluster_rewards_cover_the_true_rewards():
    sets, truth = synthetic_candidate_sets(SEPARATED, 3, 150, n_candidates=8, random_state=3)
    result = dpm(coarsening=None).fit(sets).result_
    for label, members in result.clusters().items():
        table = result.weights.xs(label, level="cluster")
        true = SEPARATED[truth[members[0]]]
        inside = (table["per_std_low"] <= true + 0.05) & (true - 0.05 <= table["per_std_high"])
        assert inside.all(), table


def test_dpm_irl_result_is_plain_data_and_transfers_new_players():
    sets, truth = synthetic_candidate_sets(SEPARATED, 3, 60, n_candidates=8, random_state=4)
    model = dpm().fit(sets.of_players([p for p in truth.index if not p.endswith("p2")]))
    payload = model.result_.to_dict()
    assert set(payload) >= {"n_clusters", "assignments", "coassignment", "clusters", "k_posterior", "diagnostics"}
    assert len(payload["coassignment"]["matrix"]) == len(payload["assignments"])
    assert sum(payload["k_posterior"].values()) == pytest.approx(1.0)
    new = model.transfer(sets.of_players(["g0_p2", "g1_p2"]))
    assert np.allclose(new.sum(axis=1), 1.0)
    group_of = {label: truth[members[0]] for label, members in model.result_.clusters().items()}
    for player, row in new.drop(columns="new").iterrows():
        assert group_of[int(row.idxmax())] == truth[player] and row.max() > 0.9


def test_em_picks_two_clusters_by_bic_and_keeps_a_fixed_k():
    sets, truth = synthetic_candidate_sets(SEPARATED, 3, 60, n_candidates=8, random_state=5)
    result = EMIRL(max_clusters=4, random_state=0).fit(sets).result_
    assert result.n_clusters == 2 and adjusted_rand_index(truth[result.labels.index], result.labels) == 1.0
    assert result.k_posterior.idxmax() == 2
    assert EMIRL(n_clusters=3, random_state=0).fit(sets).result_.diagnostics["scores"].keys() == {"3"}


def test_dpgmm_groups_players_by_their_weight_vectors():
    rewards = np.array([[1.5, -1.0, 0.0, 0.5], [-1.0, 1.0, 1.2, -0.5], [0.0, 0.0, -1.5, 1.5]])
    sets, truth = synthetic_candidate_sets(rewards, 5, 100, n_candidates=8, random_state=6)
    result = DPGMMClustering(random_state=0).fit(sets).result_
    assert result.n_clusters == 3 and adjusted_rand_index(truth[result.labels.index], result.labels) == 1.0


def test_cluster_weights_are_reported_with_the_cells_centred():
    from pingpong_irl.features import CELL_FEATURES

    rng = np.random.default_rng(7)
    names = [*CELL_FEATURES, "lost"]
    sets, _ = synthetic_candidate_sets(rng.normal(size=(2, len(names))), 2, 40, n_candidates=6, random_state=8)
    scale = pd.DataFrame({"mean": np.zeros(len(names)), "std": np.linspace(0.5, 1.5, len(names))},
                         index=pd.Index(names, name="feature"))
    from pingpong_irl.irl import CandidateSets

    sets = CandidateSets(sets.candidates, sets.valid, sets.player, sets.rally, tuple(names), scale)
    table = EMIRL(n_clusters=2, random_state=0).fit(sets).result_.weights
    for label in (0, 1):
        raw = table.xs(label, level="cluster")["raw"]
        assert raw[list(CELL_FEATURES)].mean() == pytest.approx(0.0, abs=1e-9)
        assert np.allclose(table.xs(label, level="cluster")["per_std"], raw * scale["std"])


def test_anid_is_zero_for_the_same_partition_and_near_one_at_chance():
    a = np.repeat([0, 1, 2], 10)
    assert anid(a, a) == pytest.approx(0.0) and anid(a, (a + 1) % 3) == pytest.approx(0.0)
    rng = np.random.default_rng(0)
    chance = [anid(a, rng.integers(0, 3, len(a))) for _ in range(200)]
    assert np.mean(chance) == pytest.approx(1.0, abs=0.05)


def test_split_rhat_is_one_for_agreeing_chains_and_large_for_shifted_ones():
    rng = np.random.default_rng(1)
    same = rng.normal(size=(2, 2000))
    assert split_rhat(same) == pytest.approx(1.0, abs=0.01)
    assert split_rhat(same + np.array([[0.0], [2.0]])) > 1.5
    assert split_rhat(np.full((2, 10), 3.0)) == 1.0

"""The skill study: fold hygiene, the threshold rule, the rally bootstrap, the JSON shape and the command."""

import json
import warnings

import numpy as np
import pytest

from pingpong_irl.cli import main
from pingpong_irl.errors import FitError
from pingpong_irl.sim import parse_scenario, simulate
from pingpong_irl.strokes import write_strokes
from pingpong_irl.studies.skill import classify_skill
from pingpong_irl.studies.skill_folds import IRLFolds, rallies_of, without_players
from pingpong_irl.studies.skill_scores import (
    RewardScorer,
    choose_threshold,
    group_means,
    midpoint_threshold,
    rally_bootstrap,
)
from pingpong_irl.testing.skill import skill_scenario

FEATURES = ["cell_long_bh", "cell_mid_mid", "edge_side", "opp_distance", "ball_speed", "angle_elevation", "won",
            "lost"]


@pytest.fixture(scope="module")
def population():
    data = skill_scenario(4, 4, 12, seed=3)
    strokes = simulate(parse_scenario(data)).strokes
    labels = data["meta"]["skill"]
    return strokes, sorted(p for p, g in labels.items() if g == "expert"), \
        sorted(p for p, g in labels.items() if g == "novice")


def test_the_threshold_is_the_best_cut_of_labelled_scores():
    assert choose_threshold([0.1, 0.2, 0.8, 0.9], [False, False, True, True]) == pytest.approx(0.5)
    # One novice above one expert: the cut with the best balanced accuracy (5/6 at 0.25, not 0.75 at 0.8).
    cut = choose_threshold([0.0, 0.1, 0.6, 0.5, 1.0], [False, False, False, True, True])
    assert cut == pytest.approx(0.3)
    # 0.25 and 0.8 each misclassify one player; balanced accuracy weighs the groups alike: 0.8 (5/6) beats 0.25 (3/4).
    assert choose_threshold([0.0, 0.6, 0.5, 1.0, 1.0], [False, False, True, True, True]) == pytest.approx(0.8)
    # Expert above the cut: a group wholly below the other is still cut between them.
    assert choose_threshold([3.0, 2.0, -1.0], [True, True, False]) == pytest.approx(0.5)
    with pytest.raises(FitError, match="both experts and novices"):
        choose_threshold([1.0, 2.0], [True, True])
    with pytest.raises(FitError, match="finite"):
        choose_threshold([1.0, np.nan], [True, False])


def test_the_bootstrap_resamples_rallies_whole():
    # Two rallies: one of ten strokes at 1, one of one stroke at 0. Rally resamples give only 0, 10/11 and 1.
    values = np.r_[np.ones(10), 0.0]
    rallies = np.r_[np.zeros(10), 1]
    means = rally_bootstrap(values, rallies, 500, np.random.default_rng(0))
    assert set(np.round(means, 6)) <= {0.0, round(10 / 11, 6), 1.0}
    assert len(set(np.round(means, 6))) == 3


def test_removing_a_player_removes_its_rallies(population):
    strokes, experts, novices = population
    rest = without_players(strokes, [experts[0]])
    assert experts[0] not in set(rest["hitter"])
    own = rallies_of(strokes, [experts[0]])
    assert len(rest) + len(own) == len(strokes)


def test_the_held_out_player_never_enters_its_own_fit(population):
    strokes, experts, novices = population
    scorer = RewardScorer("re", 1, "value", "players", tuple(FEATURES), 0)
    seen = []

    def fit(train, e, n):
        seen.append((set(train["hitter"].astype(str)), set(e), set(n)))
        return scorer.fit(train, e, n)

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        study = classify_skill(strokes, experts, novices[:3], [novices[3]], alternatives="players",
                               features=FEATURES, baselines=False, reason_bootstrap=0, fit=fit, resamples=50)
    labelled = experts + novices[:3]
    assert set(study.irl.players) == set(labelled) and set(study.irl.unknown) == {novices[3]}
    # Every fit lacks the unknown player; each held-out player is absent from the fits of its fold (the
    # outer fit and the inner ones that chose its threshold) and from no fit of the groups' own.
    for hitters, e, n in seen:
        assert novices[3] not in hitters
        assert not (hitters & set(labelled)) - e - n
    for player in labelled:
        assert any(player not in hitters for hitters, _, _ in seen)
    # Held-out expert: its fold's fit and three inner folds (three experts and three novices left, each inner
    # fit keeping two of each); held-out novice: two novices left, too few for inner fits (the in-sample
    # midpoint); and the model of every labelled player.
    assert len(seen) == 4 * (1 + 3) + 3 * 1 + 1
    rules = set(study.irl.rules)
    assert any(r.startswith("midpoint of the group means of") for r in rules)
    assert any(r.startswith("in-sample midpoint") for r in rules)


def test_inner_folds_need_two_training_players_of_each_group_per_inner_fit(population):
    strokes, experts, novices = population
    folds = IRLFolds(RewardScorer("re", 1, "value", "players", tuple(FEATURES), 0), resamples=10)
    calls = []
    folds.fit = lambda train, e, n: calls.append((e, n)) or folds.scorer.fit(train, e, n)
    fitted = folds.scorer.fit(strokes, experts[:2], novices)
    # Two experts: an inner fit would keep one, so no inner fit runs and the rule says why.
    _, rule = folds.threshold(strokes, experts[:2], novices, fitted, np.random.default_rng(0))
    assert rule.startswith("in-sample midpoint") and calls == []
    _, rule = folds.threshold(strokes, experts[:3], novices[:3], fitted, np.random.default_rng(0))
    assert rule == "midpoint of the group means of 6 inner held-out scores (3 player folds)"
    assert all(len(e) == 2 and len(n) == 2 for e, n in calls) and len(calls) == 3


def test_the_threshold_rules_are_drawn_from_the_same_inner_scores(population):
    strokes, experts, novices = population
    scorer = RewardScorer("re", 1, "value", "players", tuple(FEATURES), 0)
    fitted = scorer.fit(strokes, experts[:3], novices[:3])
    inner = IRLFolds(scorer, resamples=10).inner_scores(strokes, experts[:3], novices[:3], np.random.default_rng(0))
    scores, labels, k = inner
    assert k == 3 and labels.sum() == 3 and (~labels).sum() == 3
    for rule, expected in (("midpoint", midpoint_threshold(scores, labels)), ("cut", choose_threshold(scores, labels))):
        threshold, words = IRLFolds(scorer, resamples=10, rule=rule).threshold(
            strokes, experts[:3], novices[:3], fitted, np.random.default_rng(0))
        assert threshold == pytest.approx(expected)
    with pytest.raises(FitError, match="threshold: expected one of midpoint, cut"):
        IRLFolds(scorer, resamples=10, rule="median")


def test_the_midpoint_rule_is_the_middle_of_the_group_means():
    assert midpoint_threshold([0.0, 0.2, 0.9, 1.3], [False, False, True, True]) == pytest.approx(0.6)
    # One high novice moves the midpoint (the best cut would not move): the rule follows the means.
    assert midpoint_threshold([0.0, 0.2, 1.0, 0.9, 1.3], [False, False, False, True, True]) == pytest.approx(
        0.5 * (0.4 + 1.1))
    with pytest.raises(FitError, match="both experts and novices"):
        midpoint_threshold([1.0, 2.0], [False, False])


def test_a_combined_reward_is_the_mean_of_its_parts_each_on_its_training_groups_scale(population):
    strokes, experts, novices = population
    combined = RewardScorer("mms+mmg", 1, "value", "players", tuple(FEATURES), 0).fit(strokes, experts, novices)
    assert [part.scorer.method for part, _, _ in combined.parts] == ["mms", "mmg"]
    # On its own training players each part is anchored: novices' mean 0, experts' 1; so is their mean.
    assert group_means(combined, strokes, experts, novices) == pytest.approx((1.0, 0.0))
    for part, offset, scale in combined.parts:
        e, n = group_means(part, strokes, experts, novices)
        assert (n, e - n) == pytest.approx((offset, scale))
    value = combined.per_stroke(strokes, experts)
    parts = [(part.per_stroke(strokes, experts) - offset) / scale for part, offset, scale in combined.parts]
    assert value.to_numpy() == pytest.approx(((parts[0] + parts[1]) / 2).loc[value.index].to_numpy())
    weights = combined.weights()
    expected = sum(part.weights()["won"] / scale for part, _, scale in combined.parts) / 2
    assert weights["won"] == pytest.approx(expected)
    with pytest.raises(FitError, match="method: expected one of re, mms, mmg"):
        RewardScorer("mms+svm")


def test_the_json_has_the_documented_shape(population):
    strokes, experts, novices = population
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        study = classify_skill(strokes, experts, novices, method="mms", alternatives="players", features=FEATURES,
                               reason_bootstrap=5,
                               resamples=100)
    result = json.loads(json.dumps(study.to_dict()))
    assert set(result) >= {"accuracy", "auc", "players", "baselines", "threshold", "few_labels", "labels_note",
                           "weights"}
    assert result["few_labels"] is True and "few labels" in result["labels_note"]
    # margins are over each fold's threshold, so the JSON's threshold is 0; the rule is named beside it
    assert result["threshold"] == 0.0 and result["threshold_rule"] == "midpoint" and result["method"] == "mms"
    assert set(result["baselines"]) == {"statistics", "reward difference"}
    for block in [result, *result["baselines"].values()]:
        assert 0.0 <= block["accuracy"] <= 1.0 and 0.0 <= block["auc"] <= 1.0
        assert block["accuracy_ci"][0] <= block["accuracy"] <= block["accuracy_ci"][1]
        assert set(block["players"]) == set(experts + novices)
        right = 0
        for player, row in block["players"].items():
            assert set(row) >= {"label", "score", "score_ci", "predicted", "confidence"}
            assert row["label"] == ("expert" if player in experts else "novice")
            assert row["predicted"] == ("expert" if row["score"] > 0 else "novice")
            assert 0.5 <= row["confidence"] <= 1.0 or row["score_ci"][0] <= 0 <= row["score_ci"][1]
            right += row["predicted"] == row["label"]
        assert block["accuracy"] == pytest.approx(right / len(block["players"]))
    assert "won" in result["weights"] and result["weights"]["won"]["ci"] is not None


def test_bad_groups_are_refused(population):
    strokes, experts, novices = population
    with pytest.raises(FitError, match="novices: player 'nobody'"):
        classify_skill(strokes, experts, ["nobody", novices[0]])
    with pytest.raises(FitError, match="also in experts"):
        classify_skill(strokes, experts, [experts[0], novices[0]])
    with pytest.raises(FitError, match="expected at least two"):
        classify_skill(strokes, experts, novices[:1])


@pytest.mark.slow
def test_the_command_writes_the_study(tmp_path, population):
    strokes, experts, novices = population
    path = tmp_path / "strokes.parquet"
    write_strokes(strokes, path)
    out = tmp_path / "skill.json"
    assert main(["classify", str(path), "--experts", ",".join(experts), "--novices", ",".join(novices[:3]),
                 "--unknown", novices[3], "--features", ",".join(FEATURES), "--bootstrap", "5", "--quiet",
                 "--json", str(out)]) == 0
    result = json.loads(out.read_text())
    assert set(result["players"]) == set(experts + novices[:3])
    assert set(result["unknown"]) == {novices[3]}
    assert result["unknown"][novices[3]]["predicted"] in ("expert", "novice")
    assert main(["classify", str(path), "--experts", ",".join(experts), "--novices", ",".join(novices),
                 "--quiet", "--json", str(out)]) == 2  # exists, no --force: a usage error
    assert main(["classify", str(path), "--experts", "nobody,x", "--novices", ",".join(novices), "--force",
                 "--quiet", "--json", str(tmp_path / "other.json")]) == 1
    assert not (tmp_path / "other.json").exists()

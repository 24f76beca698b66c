"""The horizon study: its selection rule, fold hygiene, and the JSON it writes."""

import json
import warnings

import numpy as np
import pandas as pd
import pytest
from sklearn.base import BaseEstimator

from pingpong_irl import FitWarning, RelativeEntropyIRL
from pingpong_irl.cli import main
from pingpong_irl.irl import ShotSampler
from pingpong_irl.strokes import validate_strokes, write_strokes
from pingpong_irl.studies import horizons
from pingpong_irl.studies.horizons import (
    FUTURE_PROXIES,
    HorizonStudy,
    _decide,
    compare_horizons,
    held_out_log_likelihood,
)
from pingpong_irl.testing.toy import TOY_FEATURES, boltzmann_toy


def _cells(lls: dict[int, np.ndarray], rallies: np.ndarray) -> dict:
    index = pd.RangeIndex(len(rallies))
    return {h: {"log_likelihood": pd.Series(v, index=index), "rallies": pd.Series(rallies, index=index),
                "reward_difference": None, "reward_difference_by_player": {}, "auc": None} for h, v in lls.items()}


def test_a_clear_lead_picks_its_horizon():
    rng = np.random.default_rng(0)
    rallies = np.repeat(np.arange(200), 3)
    base = rng.normal(-3.0, 1.0, len(rallies))
    comparison = _decide(_cells({1: base, 2: base + 0.3, 3: base + 0.1}, rallies), None, 0)
    assert comparison.best_horizon == 2 and "clear" in comparison.reason


def test_a_lead_within_chance_is_not_distinguishable():
    rng = np.random.default_rng(1)
    rallies = np.repeat(np.arange(100), 3)
    base = rng.normal(-3.0, 1.0, len(rallies))
    noise = rng.normal(0.0, 1.0, len(rallies))
    # H = 3 is H = 2 plus stroke-level noise of mean 0: their difference's interval covers 0.
    comparison = _decide(_cells({1: base, 2: base + 0.3, 3: base + 0.3 + noise}, rallies), None, 0)
    assert comparison.best_horizon is None
    assert "cannot be told from H = 3" in comparison.reason or "cannot be told from H = 2" in comparison.reason


def test_the_bootstrap_resamples_rallies_not_strokes():
    # A lead carried by one rally's strokes only is no lead, however many strokes it has.
    rallies = np.concatenate([np.zeros(300, dtype=int), np.arange(1, 41)])
    base = np.zeros(len(rallies))
    lead = np.where(rallies == 0, 1.0, -0.5)
    comparison = _decide(_cells({1: base, 2: base + lead}, rallies), None, 0)
    assert comparison.best_horizon is None


@pytest.fixture(scope="module")
def toy():
    return validate_strokes(boltzmann_toy(240, random_state=2, rally_length=6).strokes)


def test_held_out_rallies_never_enter_their_own_fit(toy):
    seen = []

    def fit(train):
        seen.append(set(rally_codes_of(train)))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", FitWarning)
            return RelativeEntropyIRL(horizon=2, features=TOY_FEATURES, random_state=0, alternatives=ShotSampler(
                n_alternatives=4, n_aims=2)).fit(train, ["expert"])

    def rally_codes_of(table):
        return (table["match_id"].astype(str) + "/" + table["rally_id"].astype(str)).tolist()

    scores = held_out_log_likelihood(toy, ["expert"], 2, TOY_FEATURES, folds=3, fit=fit)
    scored = scores.dropna()
    keys = (toy["match_id"].astype(str) + "/" + toy["rally_id"].astype(str))
    assert len(seen) == 3
    # Every scored stroke's rally is absent from exactly one training table: the one that scored it.
    for rally in keys[scored.index].unique():
        assert sum(rally not in fold for fold in seen) == 1
    assert len(scored) > 0 and (toy.loc[scored.index, "hitter"] == "expert").all()


@pytest.mark.slow
def test_the_study_writes_the_documented_json(tmp_path, toy):
    path = tmp_path / "strokes.parquet"
    write_strokes(toy, path)
    out = tmp_path / "horizons.json"
    assert main(["horizons", str(path), "--experts", "expert", "--max-horizon", "2", "--features",
                 ",".join(TOY_FEATURES), "--quiet", "--json", str(out)]) == 0
    result = json.loads(out.read_text())
    assert set(result) >= {"best_horizon", "by_horizon", "feature_sets", "diagnostics"}
    assert [row["horizon"] for row in result["by_horizon"]] == [1, 2]
    for row in result["by_horizon"]:
        assert set(row) >= {"horizon", "heldout_loglik", "heldout_loglik_ci", "reward_difference", "auc"}
        low, high = row["heldout_loglik_ci"]
        assert low <= row["heldout_loglik"] <= high
    assert set(result["feature_sets"]) == {"full", "horizon_test"}
    assert not set(result["feature_sets"]["horizon_test"]["features"]) & set(FUTURE_PROXIES)
    assert result["best_horizon"] in (None, 1, 2)


def test_bad_arguments_are_refused(toy):
    with pytest.raises(Exception, match="max_horizon"):
        compare_horizons(toy, ["expert"], max_horizon=1)
    with pytest.raises(Exception, match="method"):
        compare_horizons(toy, ["expert"], method="svm")
    with pytest.raises(Exception, match="feature_sets"):  # the pick is the horizon-test set's: it always runs
        compare_horizons(toy, ["expert"], feature_sets=("full",))


def test_only_the_feature_sets_asked_for_are_compared(monkeypatch, toy):
    asked = []

    def cell(strokes, experts, baseline, method, horizon, features, random_state):
        asked.append((horizon, features))
        ll = pd.Series(-1.0 - 0.1 * horizon, index=strokes.index[:40])
        return {"log_likelihood": ll, "rallies": pd.Series(np.arange(40) // 4, index=ll.index),
                "reward_difference": None, "reward_difference_by_player": {}, "auc": None, "fit_warnings": []}

    monkeypatch.setattr(horizons, "_one_horizon", cell)
    study = compare_horizons(toy, ["expert"], max_horizon=2, feature_sets=("horizon_test",))
    assert set(study.feature_sets) == {"horizon_test"} and len(asked) == 2
    assert all(features is not None and "opp_distance" not in features for _, features in asked)
    assert study.to_dict()["best_horizon"] == study.best_horizon


def test_the_study_dictionary_has_the_documented_shape():
    rng = np.random.default_rng(3)
    rallies = np.repeat(np.arange(150), 4)
    base = rng.normal(-3.0, 1.0, len(rallies))
    cells = _cells({1: base + 0.4, 2: base, 3: base - 0.1}, rallies)
    sets = {"full": _decide(cells, None, 0), "horizon_test": _decide(cells, ("ball_speed",), 0)}
    result = json.loads(json.dumps(HorizonStudy(("expert",), ("other",), "re", sets).to_dict()))
    assert result["best_horizon"] == 1
    assert [row["horizon"] for row in result["by_horizon"]] == [1, 2, 3]
    for row in result["by_horizon"]:
        assert set(row) >= {"horizon", "heldout_loglik", "heldout_loglik_ci", "reward_difference", "auc"}
        low, high = row["heldout_loglik_ci"]
        assert low <= row["heldout_loglik"] <= high
    assert set(result["feature_sets"]) == {"full", "horizon_test"}
    assert result["feature_sets"]["horizon_test"]["features"] == ["ball_speed"]
    assert "rule" in result["diagnostics"] and "fit_warnings" in result["diagnostics"]


def test_a_fit_warning_in_a_horizon_cell_is_recorded_not_printed(monkeypatch):
    def cell(*args):
        for _ in range(2):
            warnings.warn("RE: every weight is 0.", FitWarning, stacklevel=1)
        return {"log_likelihood": pd.Series([-1.0])}

    monkeypatch.setattr(horizons, "_horizon_cell", cell)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # any warning that escaped would fail the test
        out = horizons._one_horizon(None, ["expert"], [], "re", 2, None, 0)
    assert out["fit_warnings"] == [{"message": "RE: every weight is 0.", "count": 2}]


def test_a_held_out_player_never_enters_its_own_auc_fit():
    seen = []

    class Recorder(BaseEstimator):
        """Records who the fit saw; scores every stroke by its speed (experts hit harder)."""

        def __init__(self, horizon=1):
            self.horizon = horizon

        def fit(self, strokes, experts, baseline=None):
            seen.append((set(strokes["hitter"].astype(str)), set(experts), set(baseline or ())))
            return self

        def reward(self, strokes):
            return pd.Series(strokes["vx"].abs().to_numpy(), index=strokes.index)

    players = ["e1", "e2", "n1", "n2"]
    strokes = pd.DataFrame({"hitter": np.repeat(players, 5), "vx": np.repeat([20.0, 19.0, 8.0, 9.0], 5)})
    auc = horizons._held_out_auc(strokes, ["e1", "e2"], ["n1", "n2"], Recorder())
    assert auc == 1.0 and len(seen) == len(players)
    for player, (hitters, experts, baseline) in zip(players, seen, strict=True):
        assert player not in hitters | experts | baseline

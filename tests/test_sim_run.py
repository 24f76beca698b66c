"""The simulator end to end: valid, reproducible output; plausible play; the horizon matters."""

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from pingpong_irl import compute_features, read_metadata, read_strokes, validate_strokes, window_table
from pingpong_irl.cli import main
from pingpong_irl.sim import load_scenario, parse_scenario, simulate

SIMULATOR = Path(__file__).resolve().parents[1] / "simulator"


def _tiny(seed=5, rallies=6, **player):
    return parse_scenario({
        "simulation": {"seed": seed},
        "players": [{"id": "a", "horizon": 2, "weights": {"won": 3.0, "lost": -3.0}, **player},
                    {"id": "b", "horizon": 1, "weights": {"won": 3.0, "lost": -3.0, "opp_distance": 0.5}}],
        "matches": [{"players": ["a", "b"], "rallies": rallies}]})


@pytest.fixture(scope="module")
def tiny_run():
    return simulate(_tiny(rallies=30), tracks=True)


def test_the_output_is_a_valid_stroke_table_with_every_optional_column(tiny_run):
    strokes = tiny_run.strokes
    assert validate_strokes(strokes).shape == strokes.shape
    for column in ("spin_y", "receiver_y", "receiver_vy", "receiver_elbow_y", "hitter_handedness",
                   "receiver_handedness", "technique", "source"):
        assert strokes[column].notna().any(), column
    features = compute_features(strokes)
    assert features.unavailable == {}


def test_rallies_end_with_a_winner_or_an_error(tiny_run):
    strokes = tiny_run.strokes
    for _, rally in strokes.groupby(["match_id", "rally_id"]):
        rally = rally.sort_values("stroke_index")
        last = rally.iloc[-1]
        assert last["outcome"] in ("winner", "net", "out")
        if last["outcome"] != "winner" and len(rally) > 1:  # a failed return: the ball before it won
            assert rally["outcome"].iloc[-2] == "winner"
            assert (rally["outcome"].iloc[:-2] == "in").all()
        else:
            assert (rally["outcome"].iloc[:-1] == "in").all()
        winner = last["hitter"] if last["outcome"] == "winner" else last["receiver"]
        assert (rally["rally_winner"] == winner).all()
        assert (rally["hitter"].iloc[::2] == rally["hitter"].iloc[0]).all()  # hitters alternate


def test_landed_balls_bounce_on_the_receivers_half(tiny_run):
    strokes = tiny_run.strokes
    landed = strokes[strokes["outcome"].isin(["in", "winner"])]
    side = np.sign(landed["hit_x"])
    assert (np.sign(landed["bounce_x"]) == -side).all()
    assert (landed["bounce_x"].abs() <= 1.37 + 1e-9).all() and (landed["bounce_y"].abs() <= 0.7625 + 1e-9).all()
    assert (landed["t_bounce"] > landed["t_hit"]).all()
    assert set(np.sign(strokes["hit_x"])) == {-1.0, 1.0}  # played from both ends


def test_tracks_follow_the_tt3d_layout_and_the_strokes(tiny_run):
    tracks, strokes = tiny_run.tracks, tiny_run.strokes
    assert list(tracks.columns) == ["match_id", "rally_id", "Timestamp", "X", "Y", "Z"]
    first = strokes.iloc[0]
    rally = tracks[(tracks.match_id == first.match_id) & (tracks.rally_id == first.rally_id)]
    assert np.all(np.diff(rally["Timestamp"].to_numpy()) > 0)
    start = rally.iloc[0]
    assert start["Y"] == pytest.approx(first["hit_x"]) and start["X"] == pytest.approx(-first["hit_y"])


def test_the_same_seed_gives_the_same_strokes_serial_or_parallel():
    serial = simulate(_tiny(rallies=24)).strokes
    parallel = simulate(_tiny(rallies=24), n_jobs=2).strokes
    pd.testing.assert_frame_equal(serial, parallel)
    assert not simulate(_tiny(rallies=24), seed=99).strokes.equals(serial)


def test_the_command_writes_strokes_truth_and_tracks_byte_identically(tmp_path):
    scenario = tmp_path / "tiny.toml"
    scenario.write_text('[simulation]\nseed = 3\n[[players]]\nid = "a"\nweights = { won = 3.0, lost = -3.0 }\n'
                        '[[players]]\nid = "b"\n[[matches]]\nplayers = ["a", "b"]\nrallies = 8\n')
    outputs = []
    for name, jobs in (("one", "1"), ("two", "2")):
        out = tmp_path / f"{name}.parquet"
        assert main(["simulate", str(scenario), "--out", str(out), "--tracks", str(tmp_path / f"{name}_t.parquet"),
                     "--jobs", jobs, "--quiet"]) == 0
        outputs.append(out.read_bytes())
    assert outputs[0] == outputs[1]
    truth = json.loads((tmp_path / "one.truth.json").read_text())
    assert truth["players"]["a"]["weights"] == {"won": 3.0, "lost": -3.0} and truth["players"]["a"]["horizon"] == 1
    assert read_metadata(tmp_path / "one.parquet")["truth"]["players"]["b"]["weights"] == {}
    assert len(read_strokes(tmp_path / "one.parquet")) > 8
    assert main(["simulate", str(scenario), "--out", str(tmp_path / "one.parquet"), "--quiet"]) == 2  # it exists


def test_a_bad_scenario_exits_1_and_writes_nothing(tmp_path, capsys):
    scenario = tmp_path / "bad.toml"
    scenario.write_text('[[players]]\nid = "a"\nweights = { topspin = 1.0 }\n[[players]]\nid = "b"\n'
                        '[[matches]]\nplayers = ["a", "b"]\nrallies = 2\n')
    out = tmp_path / "s.parquet"
    assert main(["simulate", str(scenario), "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert "bad.toml" in err and "topspin" in err and "Traceback" not in err
    assert not out.exists()


def test_the_command_names_the_built_in_scenarios_and_refuses_an_unknown_one(tmp_path, capsys, monkeypatch):
    with pytest.raises(SystemExit):
        main(["simulate", "--help"])
    help_text = " ".join(capsys.readouterr().out.split())
    assert "built-in scenario (installed with the package: attacker, paper, sample, styles, twins)" in help_text
    monkeypatch.chdir(tmp_path)
    assert main(["simulate", "papr", "--out", "s.parquet"]) == 1
    err = capsys.readouterr().err
    assert "papr: no such file and no built-in scenario" in err and "paper" in err
    assert not (tmp_path / "s.parquet").exists()


@pytest.fixture(scope="module")
def paper_run():
    return simulate(load_scenario(SIMULATOR / "paper.toml"), n_jobs=2)


@pytest.mark.slow
def test_paper_scenario_plays_like_table_tennis(paper_run):
    strokes = paper_run.strokes
    summary = paper_run.summary()
    assert 3 <= summary["mean_rally_length"] <= 12
    speed = np.sqrt(strokes.vx**2 + strokes.vy**2 + strokes.vz**2)
    naive = strokes.hitter.str.startswith("naive")
    experts = strokes.hitter.str.startswith("expert")
    assert speed[naive].between(5, 15).mean() > 0.8
    assert (speed[experts] > 20).mean() > 0.03 and (speed[naive] > 20).mean() < 0.01
    errors = strokes.outcome.isin(["net", "out"])
    assert errors[naive].mean() > errors[experts].mean()


@pytest.mark.slow
def test_experts_win_most_rallies_against_naive_players():
    scenario = load_scenario(SIMULATOR / "paper.toml")
    data = scenario.to_dict()
    data["matches"] = [{"players": ["expert_1", f"naive_{k}"], "rallies": 40} for k in (1, 2, 3)]
    data.pop("name")
    summary = simulate(parse_scenario(data), n_jobs=2).summary()
    assert summary["players"]["expert_1"]["rallies_won"] > 0.6


@pytest.mark.slow
def test_the_horizon_matters():
    """Same weights, horizons 1 and 3: different first shots, and more reward over 3-windows for H = 3.

    The planner sets the receiver up at its elbow (a jammed receiver returns weakly or
    errs) instead of going for the direct winner; measured over 500 rallies each.
    """
    weights = {"won": 3.0, "lost": -3.0}
    base = {"rationality": 8.0, "execution_noise": 0.05, "max_speed": 28.0, "weights": weights}
    scenario = parse_scenario({
        "simulation": {"seed": 3},
        "players": [{"id": "greedy", "horizon": 1, **base}, {"id": "planner", "horizon": 3, **base},
                    {"id": "opponent", "rationality": 5.0,
                     "weights": {"won": 3.0, "lost": -3.0, "opp_distance": 0.5}}],
        "matches": [{"players": ["greedy", "opponent"], "rallies": 500},
                    {"players": ["planner", "opponent"], "rallies": 500}]})
    result = simulate(scenario, n_jobs=2)
    strokes = result.strokes
    features = compute_features(strokes).values
    w = pd.Series(weights).reindex(features.columns).fillna(0.0).to_numpy()
    value = window_table(strokes, features, 3)[features.columns].to_numpy() @ w
    greedy, planner = (strokes.hitter == "greedy").to_numpy(), (strokes.hitter == "planner").to_numpy()

    def gap(a, b):
        return (a.mean() - b.mean()) / np.sqrt(a.var() / len(a) + b.var() / len(b))

    elbow = features["elbow_distance"].to_numpy()
    assert gap(elbow[greedy], elbow[planner]) > 3.0  # the planner's first shots go at the elbow
    assert value[planner].mean() > value[greedy].mean()  # and collect more over its 3-windows
    players = result.summary()["players"]
    assert players["planner"]["rallies_won"] > players["greedy"]["rallies_won"]

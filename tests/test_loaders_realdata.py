"""Every loader on its real dataset: bounces on the table, on the receiver's half, in the project frame."""

import numpy as np
import pytest

from pingpong_irl import compute_features
from pingpong_irl.loaders import load
from pingpong_irl.table import HALF_LENGTH, HALF_WIDTH

DATASETS = [("sony-ace", "sony_ace"), ("lyon", "lyon"), ("tt3d", "tt3d"), ("palsim", "palsim"),
            ("openttgames", "openttgames/events")]


@pytest.mark.realdata
@pytest.mark.parametrize(("fmt", "folder"), DATASETS, ids=[d[0] for d in DATASETS])
def test_every_loaded_bounce_is_on_the_receivers_half_of_the_table(shared_data, fmt, folder):
    strokes, report = load(fmt, shared_data / folder)
    landed = strokes.dropna(subset=["bounce_x", "bounce_y"])
    assert (landed["bounce_x"].abs() <= HALF_LENGTH + 0.02).all()
    assert (landed["bounce_y"].abs() <= HALF_WIDTH + 0.02).all()
    known = landed.dropna(subset=["hit_x"])
    assert (np.sign(known["bounce_x"]) == -np.sign(known["hit_x"])).all()
    assert (landed["outcome"].isin(["in", "winner", "unknown"])).all()  # a failed stroke has no receiver-half bounce
    assert report.strokes == len(strokes) and report.rallies > 0
    assert strokes.groupby(["match_id", "rally_id"])["rally_winner"].nunique(dropna=False).eq(1).all()
    last = strokes.groupby(["match_id", "rally_id"]).tail(1)
    assert last["outcome"].isin(["winner", "net", "out", "unknown"]).all()  # the last stroke carries the end
    let = last["let"].to_numpy(dtype=bool) if "let" in last.columns else np.zeros(len(last), dtype=bool)
    no_winner = last["rally_winner"].isna().to_numpy()
    assert (no_winner == ((last["outcome"] == "unknown").to_numpy() | let)).all()  # no winner only where not shown
    assert report.unknown_outcomes == int((last["outcome"] == "unknown").sum()) and report.lets == int(let.sum())
    assert any(note.startswith("outcomes only where the source shows them") for note in report.notes)


@pytest.mark.realdata
def test_tt3d_tracks_stop_before_the_rally_ends_so_no_outcome_is_invented(shared_data):
    strokes, report = load("tt3d", shared_data / "tt3d")
    last = strokes.groupby(["match_id", "rally_id"]).tail(1)
    assert (last["outcome"] == "unknown").all() and last["rally_winner"].isna().all()
    assert report.unknown_outcomes == report.rallies
    features = compute_features(strokes)
    assert features.values.loc[last.index, ["won", "lost"]].isna().all().all()
    assert features.values.loc[strokes.index.difference(last.index), ["won", "lost"]].notna().all().all()


@pytest.mark.realdata
def test_sony_game_scores_are_rebuilt_and_lets_are_no_points(shared_data):
    strokes, report = load("sony-ace", shared_data / "sony_ace")
    assert len(report.games) == 22 and sum(g["status"] == "final" for g in report.games) == 11
    lets = strokes[strokes["let"]]
    assert lets.groupby(["match_id", "rally_id"]).ngroups == report.lets == 4
    assert lets["rally_winner"].isna().all() and (lets["match_id"] == "Pro 2").all()
    serves = lets[lets["stroke_index"] == 0]
    assert serves["net_cord"].all() and serves["bounce_x"].notna().all()  # touched the net, landed in
    pro2 = next(g for g in report.games if g["match_id"] == "Pro 2" and g["game"] == 2)
    assert pro2["lets"] == 4 and pro2["score"] == {"Pro 2": 10, "robot": 10} and pro2["status"] == "impossible"
    assert {(g["match_id"], g["game"]) for g in report.impossible_games} >= {("Elite C", 0), ("Pro 1", 4)}
    assert set(compute_features(strokes).unavailable) == set(report.unavailable_features)

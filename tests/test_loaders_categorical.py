"""PaLSim and OpenTTGames loaders: players, techniques, zones, outcomes; no geometry."""

import json

import numpy as np
import pandas as pd
import pytest

from pingpong_irl import LoaderError
from pingpong_irl.features import CELL_FEATURES
from pingpong_irl.loaders import load_openttgames, load_palsim
from pingpong_irl.loaders.palsim import placement_cell

GEOMETRIC = {"edge_side", "edge_end", "opp_distance", "opp_motion", "ball_speed", "angle_lateral",
             "angle_elevation", "elbow_distance", "smash"}


def palsim_rally(tmp_path, strokes, win="player1", name="r.json"):
    data = {"meta_info": {"matchName": "M", "gameNo": 1, "rallyNo": 3,
                          "player0": {"name": "W", "video_position": "up"},
                          "player1": {"name": "X", "video_position": "down"},
                          "startPlayer": "player0", "winSide": win, "startTime": 1.0, "endTime": 5.0},
            "rally_info": {f"stroke{i + 1}": {"player": p, "strokeTech": t, "ballPlacement": z, "context": ""}
                           for i, (p, t, z) in enumerate(strokes)}}
    path = tmp_path / name
    path.write_text(json.dumps(data))
    return path


def test_palsim_rally_gives_hitters_techniques_cells_and_the_end(tmp_path):
    path = palsim_rally(tmp_path, [("player0", "Pendulum", "BS"), ("player1", "Topspin", "FL"),
                                   ("player0", "Block", "")])
    strokes, report = load_palsim(path)
    assert strokes["hitter"].tolist() == ["W", "X", "W"] and strokes["receiver"].tolist() == ["X", "W", "X"]
    assert strokes["technique"].tolist() == ["Pendulum", "Topspin", "Block"]
    assert strokes["bounce_cell"].astype(str).tolist()[:2] == ["short_bh", "long_fh"]
    assert strokes["outcome"].tolist() == ["in", "in", "out"] and set(strokes["rally_winner"]) == {"X"}
    assert strokes["rally_id"].iloc[0] == "G1_R3" and report.rows_read == 3


def test_palsim_last_stroke_of_the_winning_side_is_a_winner(tmp_path):
    path = palsim_rally(tmp_path, [("player0", "Pendulum", "MH"), ("player1", "Smash", "BL")])
    assert load_palsim(path).strokes["outcome"].tolist() == ["in", "winner"]


def test_palsim_placement_codes_map_to_cells():
    cells = placement_cell(pd.Series(["FS", "MH", "BL", "SP", "", None, "XX"]))
    assert cells.tolist()[:3] == ["short_fh", "mid_mid", "long_bh"] and cells.iloc[3:].isna().all()


def test_palsim_a_rally_naming_an_unknown_player_is_refused(tmp_path):
    path = palsim_rally(tmp_path, [("player7", "Push", "MS")])
    with pytest.raises(LoaderError, match=r"r\.json: field 'rally_info\.\*\.player'"):
        load_palsim(path)


@pytest.mark.realdata
def test_palsim_examples_load_with_cells_and_no_geometry(shared_data):
    strokes, report = load_palsim(shared_data / "palsim")
    assert (report.strokes, report.rallies, len(report.files)) == (20, 3, 3)
    assert GEOMETRIC <= set(report.unavailable_features)
    assert not set(CELL_FEATURES) & set(report.unavailable_features)
    winners = strokes.groupby("rally_id")["rally_winner"].first().to_dict()
    assert winners == {"G2_R12": "W", "G1_R18": "M", "G1_R1": "M"}  # winSide of each file
    assert strokes.groupby("rally_id")["outcome"].last().eq("out").all()


# --- OpenTTGames -----------------------------------------------------------------------

def ottg_file(tmp_path, events: dict, name="events_markup9.json"):
    path = tmp_path / name
    path.write_text(json.dumps({str(k): v for k, v in events.items()}))
    return path


EVENTS = {
    10: "bounce", 20: "empty_event",                      # before the first serve
    100: "right_forehand_serve neutral both_feet_planted", 105: "bounce", 110: "net", 118: "bounce",
    130: "left_backhand_push neutral both_feet_planted", 140: "net", 150: "bounce",
    170: "right_forehand_loop left_leaning unknown", 180: "net", 190: "bounce", 200: "left_winner",
    300: "left_backhand_serve neutral unknown", 310: "bounce", 320: "net", 330: "bounce",
    350: "left_net",                                      # the server (left) served into the net
    500: "right_backhand_serve neutral unknown", 505: "bounce", 510: "net", 515: "bounce",
    540: "left_out",                                      # left returned it out
}


def test_openttgames_segments_rallies_and_derives_outcomes(tmp_path):
    strokes, report = load_openttgames(ottg_file(tmp_path, EVENTS))
    rallies = strokes.groupby("rally_id", sort=False)
    assert rallies["outcome"].apply(list).to_dict() == {
        "100": ["in", "in", "winner"], "300": ["net"], "500": ["in", "out"]}
    assert rallies["rally_winner"].first().str.split("/").str[1].to_dict() == {
        "100": "right", "300": "right", "500": "right"}
    assert strokes["technique"].iloc[:3].tolist() == ["forehand serve", "backhand push", "forehand loop"]
    assert strokes["t_hit"].iloc[0] == pytest.approx(100 / 120)
    assert strokes["t_bounce"].iloc[:3].tolist() == pytest.approx([118 / 120, 150 / 120, 190 / 120])
    assert report.dropped == {"event before the file's first serve": 2}
    failed_return = strokes.iloc[-1]
    assert failed_return.hitter.endswith("/left") and failed_return.t_hit == pytest.approx(540 / 120)
    assert pd.isna(failed_return.technique)


def test_openttgames_bounces_map_through_a_given_homography(tmp_path):
    events = ottg_file(tmp_path, EVENTS)
    markup = tmp_path / "ball.json"
    markup.write_text(json.dumps({"118": {"x": 700, "y": 300}, "150": {"x": -1, "y": -1},
                                  "190": {"x": 500, "y": 200}}))
    h = np.array([[0.002, 0.0, -1.0], [0.0, 0.002, -0.5], [0.0, 0.0, 1.0]])  # pixels → metres
    strokes, report = load_openttgames(events, ball_markup=markup, homography=h)
    assert (strokes["bounce_x"].iloc[0], strokes["bounce_y"].iloc[0]) == pytest.approx((0.4, 0.1))
    assert np.isnan(strokes["bounce_x"].iloc[1])  # the ball was not visible at that bounce
    assert strokes["bounce_x"].iloc[2] == pytest.approx(0.0)
    with pytest.raises(LoaderError, match="expected both"):
        load_openttgames(events, homography=h)


def test_openttgames_a_file_without_outcomes_is_refused(tmp_path):
    path = ottg_file(tmp_path, {1: "play", 2: "left_forehand_serve neutral unknown", 3: "pause"})
    with pytest.raises(LoaderError, match="holds no outcome events"):
        load_openttgames(path)


@pytest.mark.realdata
def test_openttgames_markup_loads_with_winners_and_no_geometry(shared_data):
    strokes, report = load_openttgames(shared_data / "openttgames" / "events")
    assert len(report.files) == 8 and report.rallies > 150 and report.strokes > 900
    assert GEOMETRIC | set(CELL_FEATURES) <= set(report.unavailable_features)
    assert {"won", "lost"}.isdisjoint(report.unavailable_features)
    assert strokes.groupby(["match_id", "rally_id"])["stroke_index"].min().eq(0).all()
    serves = strokes[strokes["stroke_index"] == 0]
    assert serves["technique"].str.endswith("serve").all()
    files = (shared_data / "openttgames" / "events").glob("*.json")
    assert report.rows_read == sum(len(json.loads(p.read_text())) for p in files)
    assert sum(report.dropped.values()) > 0

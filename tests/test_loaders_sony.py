"""Sony Ace loader: strokes from ball events, the rally-end rule, and the real file's counts."""

import numpy as np
import pandas as pd
import pytest

from pingpong_irl import LoaderError
from pingpong_irl.loaders import load_sony_ace
from pingpong_irl.table import HALF_LENGTH, HALF_WIDTH

HEADER = "player_id,rally_id,type,timestamp,ball_pos,ball_vel_out,ball_spin_out\n"


def event(rally: str, n: int, kind: str, t: float, pos=(0.0, 0.0, 0.02), vel=(1.0, 0.0, 0.0),
          spin=(0.0, 0.0, 0.0), player: str = "Human") -> str:
    vec = lambda v: "[" + " ".join(f"{x:.4f}" for x in v) + "]"  # noqa: E731
    return f"{player},/game_0/{rally}/event{n},{kind},{t},{vec(pos)},{vec(vel)},{vec(spin)}\n"


@pytest.fixture
def small_csv(tmp_path):
    """Three rallies: a serve and a winning return, a shot into the net, a shot that never lands."""
    text = HEADER + "".join([
        # rally_0: the human serves (own bounce, then the robot's half); the robot's return wins.
        event("rally_0", 1, "shot_p2", 1.0, (1.6, 0.1, 0.2), (-4, 0.5, 0.5), (10, 20, 30)),
        event("rally_0", 2, "bounce_p2", 1.2, (0.8, 0.2, 0.02)),
        event("rally_0", 3, "bounce_p1", 1.5, (-0.7, 0.3, 0.02)),
        event("rally_0", 4, "shot_p1", 1.8, (-1.5, 0.3, 0.3), (6, -1, 1)),
        event("rally_0", 5, "bounce_p2", 2.0, (0.9, -0.2, 0.02)),
        # rally_1: the robot serves; the human's return touches the net and stops there.
        event("rally_1", 1, "shot_p1", 5.0, (-1.6, 0.0, 0.2), (4, 0, 0.5)),
        event("rally_1", 2, "bounce_p1", 5.2, (-0.8, 0.0, 0.02)),
        event("rally_1", 3, "bounce_p2", 5.5, (0.6, 0.1, 0.02)),
        event("rally_1", 4, "shot_p2", 5.8, (1.7, 0.1, 0.2), (-7, 0, 0.2)),
        event("rally_1", 5, "net", 6.0, (0.0, 0.1, 0.12)),
        # rally_2: the human serves and the ball never lands anywhere.
        event("rally_2", 1, "shot_p2", 9.0, (1.6, 0.0, 0.2), (-9, 0, 2)),
    ])
    path = tmp_path / "match_data.csv"
    path.write_text(text)
    return path


def test_one_stroke_per_shot_with_the_receivers_bounce(small_csv):
    strokes, report = load_sony_ace(small_csv)
    assert len(strokes) == 5 and report.strokes == 5 and report.rows_read == 11
    serve = strokes.iloc[0]
    assert (serve.hitter, serve.receiver, serve.stroke_index) == ("Human", "robot", 0)
    # A serve's bounce is its second one, on the receiver's half.
    assert (serve.bounce_x, serve.bounce_y, serve.t_bounce) == pytest.approx((-0.7, 0.3, 1.5))
    assert (serve.vx, serve.vy, serve.vz) == pytest.approx((-4, 0.5, 0.5))
    assert (serve.spin_x, serve.spin_y, serve.spin_z) == pytest.approx((10, 20, 30))


def test_rally_ends_follow_the_documented_rule(small_csv):
    strokes, _ = load_sony_ace(small_csv)
    by_rally = strokes.groupby("rally_id")
    assert by_rally["outcome"].apply(list).to_dict() == {
        "game_0/rally_0": ["in", "winner"], "game_0/rally_1": ["winner", "net"], "game_0/rally_2": ["out"]}
    assert by_rally["rally_winner"].first().to_dict() == {
        "game_0/rally_0": "robot", "game_0/rally_1": "robot", "game_0/rally_2": "robot"}
    assert strokes["net_cord"].tolist() == [False, False, False, True, False]


def test_the_robot_id_can_be_chosen(small_csv):
    strokes, report = load_sony_ace(small_csv, robot_id="ACE")
    assert "ACE" in set(strokes["hitter"]) and report.settings == {"robot_id": "ACE"}


def test_a_rally_without_its_serve_keeps_its_strokes_from_index_1(tmp_path):
    path = tmp_path / "late.csv"
    path.write_text(HEADER + event("rally_0", 1, "bounce_p2", 1.0, (0.8, 0, 0.02))
                    + event("rally_0", 2, "bounce_p1", 1.2, (-0.8, 0, 0.02))
                    + event("rally_0", 3, "shot_p1", 1.5, (-1.5, 0, 0.2), (5, 0, 1))
                    + event("rally_0", 4, "bounce_p2", 1.8, (0.7, 0, 0.02)))
    strokes, report = load_sony_ace(path)
    assert strokes["stroke_index"].tolist() == [1]
    assert report.dropped == {"event before the rally's first recorded shot": 2}


def test_a_missing_vector_value_stays_nan(tmp_path):
    path = tmp_path / "nan.csv"
    path.write_text(HEADER + "Human,/game_0/rally_0/event1,shot_p2,1.0,[1.6 0 0.2],[nan nan nan],[0 0 0]\n")
    strokes, _ = load_sony_ace(path)
    assert np.isnan(strokes[["vx", "vy", "vz"]].to_numpy()).all()


def test_a_vector_with_two_numbers_names_file_line_and_column(tmp_path):
    path = tmp_path / "bad.csv"
    path.write_text(HEADER + "Human,/game_0/rally_0/event1,shot_p2,1.0,[1.6 0],[0 0 0],[0 0 0]\n")
    with pytest.raises(LoaderError, match=r"bad\.csv: column 'ball_pos', line 2: expected a vector"):
        load_sony_ace(path)


# --- the real file ---------------------------------------------------------------------

@pytest.fixture
def sony(shared_data):
    return load_sony_ace(shared_data / "sony_ace" / "match_data.csv")


def _raw(shared_data) -> pd.DataFrame:
    raw = pd.read_csv(shared_data / "sony_ace" / "match_data.csv")
    parts = raw["rally_id"].str.split("/", expand=True)
    return raw.assign(game=parts[1], rally=parts[2], n=parts[3].str[5:].astype(int))


@pytest.mark.realdata
def test_sony_has_389_rallies_of_7_humans_against_the_robot(sony, shared_data):
    strokes, report = sony
    assert report.rallies == 389 == strokes.groupby(["match_id", "rally_id"]).ngroups
    humans = {"Elite A", "Elite B", "Elite C", "Elite D", "Elite E", "Pro 1", "Pro 2"}
    assert set(strokes["hitter"]) | set(strokes["receiver"]) == humans | {"robot"}
    assert ((strokes["hitter"] == "robot") != (strokes["receiver"] == "robot")).all()
    raw = _raw(shared_data)
    assert report.rows_read == len(raw) == 4024
    assert report.strokes == raw["type"].str.startswith("shot").sum()
    assert report.dropped == {"event before the rally's first recorded shot": 4}


@pytest.mark.realdata
def test_sony_bounces_lie_on_the_receivers_half_of_the_table(sony):
    strokes, _ = sony
    landed = strokes.dropna(subset=["bounce_x"])
    assert len(landed) > 0.8 * len(strokes)
    assert (landed["bounce_x"].abs() <= HALF_LENGTH + 0.02).all()
    assert (landed["bounce_y"].abs() <= HALF_WIDTH + 0.02).all()
    robot_receives = landed["receiver"] == "robot"
    assert (landed.loc[robot_receives, "bounce_x"] < 0).all() and (landed.loc[~robot_receives, "bounce_x"] > 0).all()
    assert (landed["t_bounce"] > landed["t_hit"]).all()


@pytest.mark.realdata
def test_sony_winners_match_an_independent_reading_of_the_last_events(sony, shared_data):
    strokes, _ = sony
    raw = _raw(shared_data).sort_values(["player_id", "game", "rally", "n"])
    expected = {}
    for (player, game, rally), events in raw.groupby(["player_id", "game", "rally"]):
        kinds = list(events["type"])
        shots = [i for i, k in enumerate(kinds) if k.startswith("shot")]
        last = shots[-1]
        hitter = "robot" if kinds[last] == "shot_p1" else player
        receiver_half = "bounce_p2" if hitter == "robot" else "bounce_p1"
        receiver = player if hitter == "robot" else "robot"
        expected[(player, f"{game}/{rally}")] = hitter if receiver_half in kinds[last + 1:] else receiver
        serve = kinds[shots[0]:shots[1] if len(shots) > 1 else None]
        served_to = "bounce_p2" if serve[0] == "shot_p1" else "bounce_p1"
        if shots[0] == 0 and "net" in serve and served_to in serve[serve.index("net"):]:
            expected[(player, f"{game}/{rally}")] = None  # a let: the serve touched the net and landed in
    got = strokes.groupby(["match_id", "rally_id"])["rally_winner"].first(skipna=False).to_dict()
    assert got == expected


@pytest.mark.realdata
def test_sony_keeps_spin_and_reports_what_it_cannot_supply(sony):
    strokes, report = sony
    assert strokes[["spin_x", "spin_y", "spin_z"]].notna().all().all()
    assert set(report.unavailable_features) == {"opp_distance", "opp_motion", "elbow_distance"}
    first = strokes.iloc[0]
    assert (first.spin_x, first.spin_y, first.spin_z) == pytest.approx((-76.13009986, 84.66006598, -213.75973523))
    assert strokes.groupby(["match_id", "rally_id"])["rally_winner"].nunique(dropna=False).eq(1).all()

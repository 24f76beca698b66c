"""Lyon loader: the three schema families, frame and units, points and winners, outliers."""

import json

import numpy as np
import pandas as pd
import pytest

from pingpong_irl import compute_features, to_hitter_frame
from pingpong_irl.features import CELL_FEATURES
from pingpong_irl.loaders import load_lyon
from pingpong_irl.loaders.lyon import DEFAULT_FRAME_RATE
from pingpong_irl.table import HALF_LENGTH, HALF_WIDTH

PLAIN = ("nom,debut,fin,set,type_service,faute,zone_jeu,lateralite,effet_coup,joueur_frappe,joueur_sur,"
         "coor_balle_x,coor_balle_y\n")


def plain_csv(tmp_path, rows: list[str], name="A_vs_B_annotation.csv", encoding="utf-8"):
    path = tmp_path / name
    path.write_bytes((PLAIN + "".join(r + "\n" for r in rows)).encode(encoding))
    return path


TWO_POINTS = [
    # point 0: A serves (bounce on B's half at y = +60 cm), B pushes back, A's topspin wins.
    "A,100,120,1,lat_droit,,d2,coup_droit,,A,B,30.0,60.0",
    "B,121,130,1,,,g3,revers,poussette,B,A,-40.0,-110.0",
    "A,131,140,1,,pt_gagne,m3,coup_droit,topspin,A,B,5.0,120.0",
    # a row after the point's end, before the next serve: dropped with its reason
    "B,141,150,1,,,,revers,bloc,B,A,,",
    # point 1: B serves into the net.
    "B,300,320,1,lat_gauche,filet,,coup_droit,,B,A,,",
]


def test_points_strokes_outcomes_and_winners(tmp_path):
    strokes, report = load_lyon(plain_csv(tmp_path, TWO_POINTS))
    assert report.rows_read == 5 and report.strokes == 4 and report.rallies == 2
    assert report.dropped == {"stroke after its point's end (faute) and before the next serve": 1}
    assert strokes["stroke_index"].tolist() == [0, 1, 2, 0]
    assert strokes["outcome"].tolist() == ["in", "in", "winner", "net"]
    assert strokes["rally_winner"].tolist() == ["A", "A", "A", "A"]
    assert strokes["technique"].tolist() == ["forehand serve", "backhand push", "forehand topspin", "forehand serve"]


def test_source_centimetres_become_project_metres_with_swapped_axes(tmp_path):
    strokes, _ = load_lyon(plain_csv(tmp_path, TWO_POINTS))
    # source x = 30 cm across, y = 60 cm along → project x = 0.60 m along, y = 0.30 m across
    assert (strokes["bounce_x"].iloc[0], strokes["bounce_y"].iloc[0]) == pytest.approx((0.60, 0.30))


def test_frames_become_seconds_at_the_stated_frame_rate(tmp_path):
    path = plain_csv(tmp_path, TWO_POINTS)
    assert DEFAULT_FRAME_RATE == 25.0
    assert load_lyon(path).strokes["t_hit"].iloc[0] == pytest.approx(100 / 25)
    slow, report = load_lyon(path, frame_rate=50)
    assert slow["t_hit"].iloc[0] == pytest.approx(2.0) and report.settings["frame_rate"] == 50.0


def test_zones_become_cells_from_the_receivers_side_and_handedness(tmp_path):
    path = plain_csv(tmp_path, TWO_POINTS)
    strokes, _ = load_lyon(path)
    # d = the receiver's right: the forehand of a right-handed receiver (assumed when unknown)
    assert strokes["bounce_cell"].astype(str).tolist()[:3] == ["mid_fh", "long_bh", "long_mid"]
    (tmp_path / "A_vs_B_game.json").write_text(json.dumps(
        {"playerA": "A", "playerB": "B", "droitier_gaucher_joueurA": "droitier",
         "droitier_gaucher_joueurB": "gaucher"}))
    strokes, _ = load_lyon(path)
    assert strokes["receiver_handedness"].astype(str).tolist()[:2] == ["left", "right"]
    assert strokes["bounce_cell"].astype(str).tolist()[:2] == ["mid_bh", "long_bh"]


def test_latin1_files_are_read(tmp_path):
    rows = [r.replace("A,", "Étoile,").replace(",A", ",Étoile") for r in TWO_POINTS]
    strokes, report = load_lyon(plain_csv(tmp_path, rows, encoding="latin-1"))
    assert "Étoile" in set(strokes["hitter"])
    assert any("Latin-1" in note for note in report.notes)


def test_outlying_positions_are_flagged_and_excluded(tmp_path):
    header = ("nom,debut,fin,set,type_service,faute,zone_jeu,distance_x_jA,distance_y_jA,distance_x_jB,"
              "distance_y_jB,coor_frappe_x,coor_frappe_y\n")
    path = tmp_path / "T_annotation.csv"
    path.write_text(header + "A,1,10,1,lat_droit,,m2,10,-250,-2596,220,0,-150\n"
                    "B,11,20,1,,out,,20,-260,-30,230,0,160\n")
    strokes, report = load_lyon(path)
    assert report.flagged == {"player position outside the ITTF playing area (set to NaN)": 1}
    # stroke 0: A hits from y = -150 cm (project x < 0), so the slot at -250 cm is A's; B's slot was the outlier
    assert strokes["hitter_x"].iloc[0] == pytest.approx(-2.5) and np.isnan(strokes["receiver_x"].iloc[0])
    assert strokes["receiver_x"].iloc[1] == pytest.approx(-2.6) and strokes["hitter_x"].iloc[1] == pytest.approx(2.3)


# --- the real files --------------------------------------------------------------------

ENRICHED = "ALEXIS-LEBRUN_vs_MA-LONG_annotation_enrichi2.csv"


@pytest.fixture
def enriched(shared_data):
    return load_lyon(shared_data / "lyon" / ENRICHED)


@pytest.mark.realdata
def test_lebrun_ma_long_has_363_strokes_in_75_points_with_the_sources_winners(enriched, shared_data):
    strokes, report = enriched
    assert (report.strokes, report.rallies, report.dropped) == (363, 75, {})
    raw = pd.read_csv(shared_data / "lyon" / ENRICHED)
    expected = raw.groupby("num_point")["winner"].first()
    got = strokes.groupby("rally_id")["rally_winner"].first()
    got.index = got.index.astype(int)
    assert got.sort_index().to_dict() == expected.to_dict()
    assert strokes["hitter_handedness"].eq("right").all()  # both droitier in the match JSON


@pytest.mark.realdata
def test_lebrun_ma_long_bounces_lie_on_the_receivers_half(enriched):
    strokes, _ = enriched
    landed = strokes.dropna(subset=["bounce_x", "hit_x"])
    assert len(landed) == 297
    assert (landed["bounce_x"].abs() <= HALF_LENGTH + 0.01).all() and (landed["bounce_y"].abs() <= HALF_WIDTH).all()
    assert (np.sign(landed["bounce_x"]) == -np.sign(landed["hit_x"])).all()


@pytest.mark.realdata
def test_the_frame_puts_right_handed_forehands_on_the_hitters_right(enriched):
    strokes, _ = enriched
    turned = to_hitter_frame(strokes)  # hitter at x < 0 facing +x: its right is -y
    contact = turned["hit_y"] - turned["hitter_y"]
    forehand = strokes["technique"].str.startswith("forehand")
    assert contact[forehand].median() < contact[~forehand].median() - 0.3


@pytest.mark.realdata
def test_zone_cells_agree_with_the_cells_of_the_bounce_positions(enriched):
    strokes, _ = enriched
    cells = compute_features(strokes.drop(columns="bounce_cell")).values[list(CELL_FEATURES)]
    both = strokes["bounce_x"].notna() & strokes["bounce_cell"].notna()
    from_coordinates = cells[both].idxmax(axis=1).str.removeprefix("cell_")
    assert (from_coordinates == strokes.loc[both, "bounce_cell"].astype(str)).mean() > 0.95


@pytest.mark.realdata
def test_serve_velocities_come_from_the_hit_and_the_first_bounce(enriched):
    strokes, _ = enriched
    serve = strokes.iloc[0]  # hit (5.20, -154.06) cm at frame 45, first bounce (55.73, -85.21) at frame 48
    dt = 3 / 25
    assert serve.vx == pytest.approx((-85.21255340576172 + 154.060449608167) / 100 / dt)
    assert serve.vy == pytest.approx((55.72814865112305 - 5.203843307495117) / 100 / dt)
    assert strokes["vx"].notna().sum() == 75 and strokes["vz"].isna().all()
    assert strokes.loc[strokes["vx"].notna(), "stroke_index"].eq(0).all()


@pytest.mark.realdata
def test_all_three_schema_families_load_with_their_counts(shared_data):
    folder = shared_data / "lyon"
    tracking, report_t = load_lyon(folder / "2022_macao_china_annotation_all.csv")
    plain, report_p = load_lyon(folder / "ALEXIS-LEBRUN_vs_DARKO-JORGIC_annotation.csv")
    assert (report_t.strokes, report_t.rallies) == (101, 20) and (report_p.strokes, report_p.rallies) == (69, 19)
    raw = pd.read_csv(folder / "2022_macao_china_annotation_all.csv")
    far = sum(int(((raw[f"distance_y_j{p}"].abs() > 700) | (raw[f"distance_x_j{p}"].abs() > 350)).sum()) for p in "AB")
    assert far > 0 and report_t.flagged == {"player position outside the ITTF playing area (set to NaN)": far}
    assert tracking[["tracked_a_x", "tracked_b_x"]].notna().any().all()
    assert plain["hit_x"].isna().all() and plain["bounce_x"].notna().sum() == 53
    everything, report = load_lyon(folder)
    # the plain and enriched files of Lebrun–Ma Long are one match: its 363 strokes are kept once
    assert report.strokes == 101 + 69 + 363 and len(report.files) == 4 and len(report.duplicates) == 1
    assert set(report.unavailable_features) == {"ball_speed", "angle_elevation", "smash"}


def test_without_hit_positions_the_bounce_tells_the_hitters_end(tmp_path):
    from pingpong_irl.table import hitter_side_sign

    assert hitter_side_sign(np.array([np.nan, np.nan, -1.0]), np.array([np.nan, np.nan, np.nan]),
                            np.array([0.6, -0.6, -0.6])).tolist() == [1.0, -1.0, 1.0]
    strokes, _ = load_lyon(plain_csv(tmp_path, TWO_POINTS))
    features = compute_features(strokes).values
    # stroke 1: B (at x > 0) plays to -1.10 m; in B's frame that is 1.10 m deep, 0.27 m from the end line
    assert features["edge_end"].iloc[1] == pytest.approx(HALF_LENGTH - 1.10)


@pytest.mark.realdata
def test_the_plain_family_gets_placement_features_from_bounces_alone(shared_data):
    strokes, _ = load_lyon(shared_data / "lyon" / "ALEXIS-LEBRUN_vs_DARKO-JORGIC_annotation.csv")
    landed = strokes["bounce_x"].notna().to_numpy()
    features = compute_features(strokes.drop(columns="bounce_cell")).values
    assert features.loc[landed, ["edge_side", "edge_end"]].notna().all().all()
    cells = features.loc[landed, list(CELL_FEATURES)].idxmax(axis=1).str.removeprefix("cell_")
    zone = strokes.loc[landed, "bounce_cell"].astype(str)
    assert (cells == zone)[strokes.loc[landed, "bounce_cell"].notna()].mean() > 0.9

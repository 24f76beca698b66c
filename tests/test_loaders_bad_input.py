"""Bad input to every loader: one sentence naming the file and the problem, exit 1, no output.

Also Hypothesis fuzzing of the Sony Ace and Lyon parsers: any byte string either loads or
raises :class:`LoaderError`, never anything else.
"""

import json
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pingpong_irl import LoaderError
from pingpong_irl.cli import main
from pingpong_irl.loaders import FORMATS, LOADERS, load_lyon, load_sony_ace

SONY = ("player_id,rally_id,type,timestamp,ball_pos,ball_vel_out,ball_spin_out\n"
        "H,/game_0/rally_0/event1,shot_p2,1.0,[1.6 0.1 0.2],[-4 0.5 0.5],[10 20 30]\n"
        "H,/game_0/rally_0/event2,bounce_p2,1.2,[0.8 0.2 0.02],[-4 0.5 2],[10 20 30]\n"
        "H,/game_0/rally_0/event3,bounce_p1,1.5,[-0.7 0.3 0.02],[-4 0.5 2],[10 20 30]\n")
LYON = ("nom,debut,fin,set,type_service,faute,zone_jeu,lateralite,effet_coup,joueur_frappe,joueur_sur,"
        "coor_balle_x,coor_balle_y\n"
        "A,100,120,1,lat_droit,,d2,coup_droit,,A,B,30.0,60.0\n"
        "B,121,130,1,,out,,revers,poussette,B,A,,\n")


def _tt3d_csv() -> str:
    t = np.arange(0, 0.4, 1 / 180)
    z = np.abs(0.3 - 1.5 * t - 2 * t**2) + 0.02
    return pd.DataFrame({"Timestamp": t, "X": 0.1, "Y": -1.4 + 6 * t, "Z": z}).to_csv(index=False)


PALSIM = json.dumps({"meta_info": {"matchName": "M", "gameNo": 1, "rallyNo": 1,
                                   "player0": {"name": "W"}, "player1": {"name": "X"},
                                   "startPlayer": "player0", "winSide": "player0"},
                     "rally_info": {"stroke1": {"player": "player0", "strokeTech": "Pendulum", "ballPlacement": "MS"}}})
OTTG = json.dumps({"10": "left_forehand_serve neutral unknown", "15": "bounce", "20": "net", "25": "bounce",
                   "40": "right_not_hitting_ball"})
VALID = {"sony-ace": ("match.csv", SONY), "lyon": ("A_vs_B_annotation.csv", LYON),
         "tt3d": ("001.csv", _tt3d_csv()), "palsim": ("rally.json", PALSIM), "openttgames": ("events.json", OTTG)}
OTHER = {"sony-ace": "lyon", "lyon": "sony-ace", "tt3d": "sony-ace", "palsim": "openttgames", "openttgames": "palsim"}


def test_every_format_has_a_valid_sample_that_loads(tmp_path):
    assert set(VALID) == set(FORMATS)
    for fmt, (name, text) in VALID.items():
        path = tmp_path / fmt / name
        path.parent.mkdir()
        path.write_text(text)
        strokes, report = LOADERS[fmt](path)
        assert report.strokes == len(strokes) >= 1


def _bad_files(fmt: str) -> dict[str, tuple[str, bytes]]:
    name, text = VALID[fmt]
    other_name, other_text = VALID[OTHER[fmt]]
    cases = {
        "empty file": (name, b""),
        "a file of another format": (other_name if Path(other_name).suffix == Path(name).suffix else name,
                                     other_text.encode()),
        "binary file": (name, bytes(range(256)) * 4),
    }
    if name.endswith(".csv"):
        lines = text.splitlines()
        header = lines[0].split(",")
        cut = lines[0] + "\n" + lines[1] + "\n" + ",".join(lines[2].split(",")[:3])
        cases["truncated file"] = (name, cut.encode())
        cases["wrong delimiter"] = (name, text.replace(",", ";").encode())
        cases["missing columns"] = (name, "\n".join(",".join(row.split(",")[1:]) for row in lines).encode())
        number = {"sony-ace": "timestamp", "lyon": "debut", "tt3d": "X"}[fmt]
        column = header.index(number)
        rows = [line.split(",") for line in lines]
        rows[1][column] = "abc"
        cases["non-numeric field"] = (name, "\n".join(",".join(r) for r in rows).encode() + b"\n")
    else:
        cases["truncated file"] = (name, text[: len(text) // 2].encode())
        cases["wrong structure"] = (name, b"[1, 2, 3]")
    return cases


CASES = [(fmt, problem) for fmt in FORMATS for problem in _bad_files(fmt)]


@pytest.mark.parametrize(("fmt", "problem"), CASES, ids=[f"{f}-{p.replace(' ', '_')}" for f, p in CASES])
def test_bad_input_exits_1_with_one_sentence_and_writes_nothing(tmp_path, capsys, fmt, problem):
    name, content = _bad_files(fmt)[problem]
    folder = tmp_path / "in"
    folder.mkdir()
    path = folder / name
    path.write_bytes(content)
    (tmp_path / "out").mkdir()
    out, report = tmp_path / "out" / "strokes.parquet", tmp_path / "out" / "report.json"
    assert main(["load", fmt, str(path), "--out", str(out), "--report", str(report)]) == 1
    err = capsys.readouterr().err
    assert err.startswith("pingpong-irl: error: ") and err.count("\n") == 1, err
    assert name in err and "Traceback" not in err
    assert not any((tmp_path / "out").iterdir())
    with pytest.raises(LoaderError):
        LOADERS[fmt](path)


def test_a_missing_path_is_one_sentence_too(tmp_path, capsys):
    assert main(["load", "lyon", str(tmp_path / "absent.csv"), "--out", str(tmp_path / "s.parquet")]) == 1
    assert "absent.csv: no such file or folder" in capsys.readouterr().err


def test_an_existing_output_is_kept_without_force(tmp_path, capsys):
    path = tmp_path / "match.csv"
    path.write_text(SONY)
    out = tmp_path / "strokes.parquet"
    out.write_text("keep me")
    assert main(["load", "sony-ace", str(path), "--out", str(out)]) == 2  # a usage error: the output exists
    assert "--force" in capsys.readouterr().err and out.read_text() == "keep me"
    assert main(["load", "sony-ace", str(path), "--out", str(path), "--force"]) == 1
    assert "also an input" in capsys.readouterr().err and path.read_text() == SONY


# --- fuzzing ---------------------------------------------------------------------------

FUZZ = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def _loads_or_refuses(loader, content: bytes, name: str) -> None:
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / name
        path.write_bytes(content)
        try:
            strokes, report = loader(path)
        except LoaderError as exc:
            assert str(exc).count("\n") == 0 and str(exc).strip()
        else:
            assert report.strokes == len(strokes) > 0


@FUZZ
@given(st.binary(max_size=3000))
def test_any_bytes_load_or_raise_the_sony_loaders_error(content):
    _loads_or_refuses(load_sony_ace, content, "match.csv")


@FUZZ
@given(st.binary(max_size=3000))
def test_any_bytes_load_or_raise_the_lyon_loaders_error(content):
    _loads_or_refuses(load_lyon, content, "X_annotation.csv")


JUNK = ["", "x", "nan", "-1e400", '"a,b"', "é"]
SONY_FIELDS = {
    "player_id": ["H", "G"],
    "rally_id": [f"/game_{g}/rally_{r}/event{e}" for g in (0, 1) for r in (0, 1) for e in range(1, 7)],
    "type": ["shot_p1", "shot_p2", "bounce_p1", "bounce_p2", "net"],
    "timestamp": ["0.5", "1.0", "1.7", "2.25", "9"],
    "ball_pos": ["[1.6 0.1 0.2]", "[-0.7 0.3 0.02]", "[0.8 -0.2 0.02]", "[-1.5 0.2 0.3]", "[5 9 0.02]", "[1 2]"],
    "ball_vel_out": ["[-4 0.5 0.5]", "[6 -1 1]", "[nan nan nan]", "[inf 0 0]"],
    "ball_spin_out": ["[10 20 30]", "[0 0 0]"],
}


@st.composite
def csv_rows(draw, fields: dict, max_rows: int) -> str:
    """Draw rows whose fields are mostly plausible for their column, sometimes junk."""
    rows = []
    for _ in range(draw(st.integers(0, max_rows))):
        rows.append(",".join(draw(st.sampled_from(pool if draw(st.integers(0, 59)) else JUNK))
                             for pool in fields.values()))
    return ",".join(fields) + "\n" + "".join(r + "\n" for r in rows)


@FUZZ
@given(csv_rows(SONY_FIELDS, 14))
def test_sony_rows_of_plausible_fields_load_or_raise_the_loaders_error(text):
    _loads_or_refuses(load_sony_ace, text.encode(), "match.csv")


LYON_FIELDS = {
    "nom": ["A", "B"], "debut": ["100", "130", "160", "200"], "fin": ["120", "150", "190", "230"], "set": ["1", "2"],
    "type_service": ["", "", "", "lat_droit"], "faute": ["", "", "", "pt_gagne", "filet", "out"],
    "zone_jeu": ["d2", "g3", "m1", "", "z9"], "lateralite": ["coup_droit", "revers"],
    "effet_coup": ["topspin", "poussette", "", "lob"], "joueur_frappe": ["A", "B"], "joueur_sur": ["B", "A"],
    "coor_balle_x": ["30", "-60", "", "500"], "coor_balle_y": ["60", "-110", "", "200"],
    "coor_frappe_x": ["10", "-20", ""], "coor_frappe_y": ["-150", "160", "0"],
    "time_frappe": ["105", "135", "170"], "premier_rebond_x": ["", "40"], "premier_rebond_y": ["", "-80"],
    "time_premier_rebond": ["", "108", "100"], "num_point": ["0", "1", "2"], "winner": ["A", "B", "C"],
    "pos_joueur_0_frappe_x": ["50", "-2596", ""], "pos_joueur_0_frappe_y": ["-250", "230", ""],
    "pos_joueur_1_frappe_x": ["-40", "70"], "pos_joueur_1_frappe_y": ["240", "-260"],
}


@FUZZ
@given(csv_rows(LYON_FIELDS, 12), st.booleans())
def test_lyon_rows_of_plausible_fields_load_or_raise_the_loaders_error(text, latin1):
    _loads_or_refuses(load_lyon, text.encode("latin-1" if latin1 else "utf-8"), "X_annotation.csv")

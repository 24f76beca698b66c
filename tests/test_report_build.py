"""The report end to end: from a stroke table (and study results) to a self-contained page and its folder."""

from __future__ import annotations

import base64
import json
import re

import pandas as pd
import pytest
from markupsafe import escape
from report_inputs import SAMPLE, classify_result, cluster_result, decode_png, horizons_result, simulated

import pingpong_irl as pp
from pingpong_irl.cli import main
from pingpong_irl.errors import ReportError
from pingpong_irl.report import build_report, write_report
from pingpong_irl.report.fits import MIN_STROKES

IMG = re.compile(r'<img src="data:image/png;base64,([A-Za-z0-9+/=]+)"')


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    """A report written from simulated strokes and tracks, with every study's result passed in."""
    folder = tmp_path_factory.mktemp("report")
    strokes, tracks = simulated()
    pp.write_strokes(strokes, folder / "strokes.parquet")
    tracks.to_parquet(folder / "tracks.parquet")
    (folder / "horizons.json").write_text(json.dumps(horizons_result()))
    report = write_report(folder / "strokes.parquet", folder / "out", tracks_path=folder / "tracks.parquet",
                          horizons=folder / "horizons.json", classify=classify_result(), cluster=cluster_result(),
                          experts=["server"], bootstrap=4)
    return folder / "out", report


def test_the_page_embeds_every_figure_and_each_decodes(written):
    out, report = written
    html = (out / "index.html").read_text(encoding="utf-8")
    images = IMG.findall(html)
    assert len(images) == len(report.figures) == len(list((out / "figures").glob("*.png")))
    for encoded, figure in zip(images, report.figures, strict=True):
        data = base64.b64decode(encoded)
        assert data == (out / figure.file_name).read_bytes()
        assert decode_png(data).size > 0


def test_the_page_needs_no_network_and_no_javascript(written):
    html = (written[0] / "index.html").read_text(encoding="utf-8")
    assert "<script" not in html.lower()
    assert not re.search(r'(src|href)="(?!data:|#)', html)  # only embedded images and in-page links
    assert "<style>" in html


def test_the_page_has_a_section_per_result_given(written):
    _, report = written
    assert report.data["sections"] == ["players", "preferences", "data", "horizons", "skill", "clusters", "rallies"]
    names = {f.name for f in report.figures}
    assert {"weights", "weights_experts", "cells", "availability", "horizons", "skill", "coassignment",
            "rally_1"} <= names


def test_the_page_says_in_words_what_each_player_prefers(written):
    out, report = written
    html = (out / "index.html").read_text(encoding="utf-8")
    assert set(report.data["statements"]) == {"server", "returner"}
    for sentence in report.data["statements"].values():
        assert str(escape(sentence)) in html
        assert "clear (interval excludes 0)" in sentence or "cannot tell" in sentence


def test_the_data_file_holds_the_fits_and_roles(written):
    out, report = written
    data = json.loads((out / "report.json").read_text())
    assert data["roles"] == {"server": "expert", "returner": "baseline"}
    assert set(data["fits"]) == {"server", "returner"} and set(data["group_fits"]) == {"RE", "MMS", "MMG"}
    assert data["fits"]["server"]["diagnostics"]["bootstrap"] == 4
    assert all(w["ci"] is not None for w in data["fits"]["server"]["weights"].values())


def test_study_sections_are_left_out_when_not_given():
    strokes, _ = simulated()
    report = build_report(strokes, players=["server"], bootstrap=0)
    assert report.data["sections"] == ["players", "preferences", "data", "rallies"]
    assert "Rally" in report.html and "How far ahead" not in report.html


def test_a_player_with_few_strokes_is_said_not_to_be_fitted():
    strokes = pp.read_strokes(SAMPLE)
    novice_rallies = strokes.loc[strokes["hitter"] == "novice", "rally_id"].unique()[:3]
    keep = (strokes["match_id"] != "m01_novice_vs_opponent") | strokes["rally_id"].isin(novice_rallies)
    few = strokes[keep].reset_index(drop=True)
    count = int((few["hitter"] == "novice").sum())
    assert count < MIN_STROKES
    report = build_report(few, players=["novice"], bootstrap=0)
    assert report.data["not_fitted"] == {"novice": f"{count} strokes, fewer than {MIN_STROKES}"}
    assert f"novice: not fitted ({count} strokes, fewer than {MIN_STROKES})." in report.data["limits"]


def test_unknown_players_are_named_with_their_flag():
    strokes, _ = simulated()
    with pytest.raises(ReportError, match="--players: player 'ghost'"):
        build_report(strokes, players=["ghost"])
    with pytest.raises(ReportError, match="--novices: player 'server' is also in --experts"):
        build_report(strokes, experts=["server"], novices=["server"])


# --- the commands ------------------------------------------------------------------------

@pytest.mark.slow
def test_report_command_writes_the_folder_and_reruns_into_it(tmp_path, capsys):
    strokes, _ = simulated()
    pp.write_strokes(strokes, tmp_path / "strokes.parquet")
    out = tmp_path / "report"
    args = ["report", str(tmp_path / "strokes.parquet"), "--out", str(out), "--players", "server", "--bootstrap",
            "2", "--quiet"]
    assert main(args) == 0
    first = (out / "index.html").read_bytes()
    assert main(args) == 0  # the folder is the command's own: no --force needed
    assert (out / "index.html").read_bytes() == first  # same inputs and seed, same page
    assert capsys.readouterr().out == ""


def test_report_command_refuses_a_file_as_its_folder(tmp_path, capsys):
    taken = tmp_path / "taken"
    taken.write_text("x")
    assert main(["report", str(SAMPLE), "--out", str(taken), "--quiet"]) == 1
    err = capsys.readouterr().err
    assert "--out" in err and "Traceback" not in err and err.count("\n") == 1
    assert taken.read_text() == "x"


def test_report_command_names_a_bad_study_file(tmp_path, capsys):
    bad = tmp_path / "h.json"
    bad.write_text("{not json")
    assert main(["report", str(SAMPLE), "--out", str(tmp_path / "o"), "--horizons", str(bad), "--quiet",
                 "--bootstrap", "0", "--players", "expert"]) == 1
    assert "--horizons" in capsys.readouterr().err
    assert not (tmp_path / "o" / "index.html").exists()


def test_report_command_usage_errors_exit_2():
    with pytest.raises(SystemExit) as exit_info:
        main(["report", str(SAMPLE)])
    assert exit_info.value.code == 2


def test_players_command_counts_strokes_rallies_and_handedness(tmp_path, capsys):
    out = tmp_path / "players.json"
    assert main(["players", str(SAMPLE), "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    raw = pd.read_csv(SAMPLE)
    assert data["strokes"] == len(raw)
    assert data["players"]["expert"]["strokes"] == int((raw["hitter"] == "expert").sum())
    assert data["players"]["opponent"]["matches"] == raw["match_id"].nunique()
    assert data["handedness_unknown"] == 0
    assert "opponent" in capsys.readouterr().out

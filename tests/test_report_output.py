"""The report's folder: created, replaced file by file as its manifest says, never half-written."""

from __future__ import annotations

import json

import pytest

from pingpong_irl.errors import OutputError
from pingpong_irl.report.output import MANIFEST, check_folder, owned_files, write_folder


def test_a_new_folder_is_created_with_a_manifest_of_its_files(tmp_path):
    out = tmp_path / "nested" / "report"
    write_folder(out, {"index.html": b"<p>1</p>", "figures/a.png": b"A"})
    assert (out / "index.html").read_bytes() == b"<p>1</p>" and (out / "figures" / "a.png").read_bytes() == b"A"
    assert json.loads((out / MANIFEST).read_text())["files"] == ["figures/a.png", "index.html"]


def test_a_rerun_replaces_its_own_files_and_removes_those_it_no_longer_writes(tmp_path):
    write_folder(tmp_path, {"index.html": b"old", "figures/a.png": b"A", "figures/b.png": b"B"})
    write_folder(tmp_path, {"index.html": b"new", "figures/a.png": b"A2"})
    assert (tmp_path / "index.html").read_bytes() == b"new"
    assert not (tmp_path / "figures" / "b.png").exists()
    assert owned_files(tmp_path) == ["figures/a.png", "index.html"]


def test_an_emptied_figures_folder_is_removed(tmp_path):
    write_folder(tmp_path, {"index.html": b"1", "figures/a.png": b"A"})
    write_folder(tmp_path, {"index.html": b"2"})
    assert not (tmp_path / "figures").exists()


def test_files_the_report_did_not_write_are_left_alone(tmp_path):
    (tmp_path / "notes.txt").write_text("mine")
    write_folder(tmp_path, {"index.html": b"1"})
    write_folder(tmp_path, {"index.html": b"2"})
    assert (tmp_path / "notes.txt").read_text() == "mine"


def test_a_file_in_the_way_needs_force(tmp_path):
    (tmp_path / "index.html").write_text("someone else's page")
    with pytest.raises(OutputError, match="pass force=True to replace it") as caught:
        write_folder(tmp_path, {"index.html": b"1"})
    assert "use --force, or choose another --out folder," in caught.value.cli_message  # the command line's words
    assert (tmp_path / "index.html").read_text() == "someone else's page"
    write_folder(tmp_path, {"index.html": b"1"}, force=True)
    assert (tmp_path / "index.html").read_bytes() == b"1"


def test_an_out_path_that_is_a_file_is_refused(tmp_path):
    taken = tmp_path / "report"
    taken.write_text("a file")
    with pytest.raises(OutputError, match="the output folder is a file") as caught:
        write_folder(taken, {"index.html": b"1"})
    assert "the --out path is a file" in caught.value.cli_message
    with pytest.raises(OutputError, match="the output folder is a file"):
        check_folder(taken)
    assert taken.read_text() == "a file"


def test_an_input_is_never_replaced(tmp_path):
    strokes = tmp_path / "report.json"
    strokes.write_text("{}")
    with pytest.raises(OutputError, match="replace an input"):
        write_folder(tmp_path, {"report.json": b"[]"}, force=True, inputs=[strokes])
    with pytest.raises(OutputError, match="also an input"):
        check_folder(tmp_path, inputs=[tmp_path])


def test_a_failed_write_leaves_the_previous_report_as_it_was(tmp_path):
    write_folder(tmp_path, {"index.html": b"good", "figures/a.png": b"A"})
    before = sorted(p.relative_to(tmp_path).as_posix() for p in tmp_path.rglob("*"))
    with pytest.raises(TypeError):
        write_folder(tmp_path, {"figures/a.png": b"A2", "index.html": "not bytes"})  # fails while staging
    after = sorted(p.relative_to(tmp_path).as_posix() for p in tmp_path.rglob("*"))
    assert after == before
    assert (tmp_path / "index.html").read_bytes() == b"good" and (tmp_path / "figures" / "a.png").read_bytes() == b"A"


def test_names_outside_the_folder_are_refused(tmp_path):
    with pytest.raises(OutputError, match="inside the report folder"):
        write_folder(tmp_path, {"../escape.html": b"1"})


def test_an_unreadable_manifest_is_an_error_naming_it(tmp_path):
    (tmp_path / MANIFEST).write_text("not json")
    with pytest.raises(OutputError, match="manifest"):
        write_folder(tmp_path, {"index.html": b"1"})

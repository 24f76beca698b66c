"""Outputs on the command line: missing folders refused, owned folders created, flags in messages, exit codes."""

import pytest

from pingpong_irl.cli import main
from pingpong_irl.errors import OutputError, OutputExistsError
from pingpong_irl.fileio import OwnedOutputDir, check_output_path, write_json


@pytest.fixture
def strokes_csv(tmp_path, hand_strokes):
    path = tmp_path / "strokes.csv"
    hand_strokes.to_csv(path, index=False)
    return path


def _listing(root):
    return sorted(str(p.relative_to(root)) for p in root.rglob("*"))


@pytest.mark.parametrize("flag", ["--out", "--json"])
def test_a_file_output_in_a_missing_folder_is_refused_and_nothing_is_created(tmp_path, strokes_csv, capsys, flag):
    before = _listing(tmp_path)
    missing = tmp_path / "no_such_dir" / "out.json"
    args = ["features", str(strokes_csv), "--out", str(tmp_path / "f.parquet"), "--json", str(tmp_path / "r.json")]
    args[args.index(flag) + 1] = str(missing)
    assert main(args) == 1
    err = capsys.readouterr().err
    assert err == (f"pingpong-irl: error: {missing}: the output's folder {missing.parent} does not exist; expected "
                   f"an existing folder (it is not created).\n")
    assert _listing(tmp_path) == before and not missing.parent.exists()


def test_load_refuses_an_output_in_a_missing_folder(tmp_path, capsys):
    track = tmp_path / "001.csv"
    track.write_text("Timestamp,X,Y,Z\n0,0,-1.5,0.3\n0.01,0,-1.4,0.3\n0.02,0,-1.3,0.3\n")
    out = tmp_path / "nowhere" / "s.parquet"
    assert main(["load", "tt3d", str(track), "--out", str(out)]) == 1
    assert "does not exist" in capsys.readouterr().err and not out.parent.exists()


def test_an_existing_output_is_a_usage_error_naming_the_flag(tmp_path, strokes_csv, capsys):
    out = tmp_path / "f.parquet"
    out.write_text("taken")
    assert main(["features", str(strokes_csv), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err == f"pingpong-irl: error: {out}: the output exists; use --force to replace it.\n"
    assert out.read_text() == "taken"


def test_api_messages_name_api_arguments(tmp_path):
    out = tmp_path / "r.json"
    out.write_text("{}")
    with pytest.raises(OutputExistsError, match=r"the output exists; pass force=True to replace it\.$"):
        write_json({}, out)
    with pytest.raises(OutputError, match="does not exist"):
        check_output_path(tmp_path / "absent" / "r.json")


def test_an_owned_folder_is_created_and_only_its_own_files_are_replaced(tmp_path):
    out = tmp_path / "new" / "demo"
    folder = OwnedOutputDir(out, manifest=".manifest.json", what="demo")
    folder.write({"a.txt": b"1", "sub/b.txt": b"2"})
    (out / "mine.txt").write_text("a user's file")
    folder.write({"a.txt": b"3"})  # b.txt is no longer written: removed; the user's file stays
    assert (out / "a.txt").read_bytes() == b"3" and not (out / "sub").exists()
    assert (out / "mine.txt").read_text() == "a user's file"
    with pytest.raises(OutputExistsError, match="exists and was not written by a previous demo; pass force=True"):
        folder.write({"mine.txt": b"x"})
    assert (out / "mine.txt").read_text() == "a user's file" and folder.owned() == ["a.txt"]


def test_checking_an_owned_folder_creates_nothing(tmp_path):
    out = tmp_path / "reports" / "today"
    folder = OwnedOutputDir(out, manifest=".m.json", what="report")
    assert folder.check(["index.html"]) == out and not out.exists()  # checking creates nothing

"""fetch_* helpers (local file URLs only, never the network) and the load subcommand end to end."""

import hashlib
import json
import urllib.request

import pandas as pd
import pytest

import pingpong_irl as pp
from pingpong_irl import LoaderError, read_metadata, read_strokes
from pingpong_irl.cli import build_parser, main
from pingpong_irl.loaders import FORMATS, fetch, load
from pingpong_irl.loaders.sources import SOURCES


@pytest.fixture
def tiny_dataset(tmp_path, monkeypatch):
    """A one-file dataset 'tiny' served from a local folder, registered for the test only."""
    mirror = tmp_path / "mirror"
    (mirror / "sub").mkdir(parents=True)
    content = b"hello, table tennis\n"
    (mirror / "sub" / "a.txt").write_bytes(content)
    digest = hashlib.sha256(content).hexdigest()
    monkeypatch.setitem(SOURCES, "tiny", [("owner/repo", "0" * 40, [("sub/a.txt", "data/a.txt", digest)])])
    return mirror


def test_fetch_downloads_checks_and_caches(tmp_path, tiny_dataset, monkeypatch):
    home = tmp_path / "home"
    folder = fetch.fetch_dataset("tiny", home, base_url=tiny_dataset.as_uri())
    assert (folder / "sub" / "a.txt").read_bytes() == b"hello, table tennis\n"

    def no_network(*args, **kwargs):
        raise AssertionError("a cached, checked file must not be downloaded again")

    monkeypatch.setattr(urllib.request, "urlopen", no_network)
    assert fetch.fetch_dataset("tiny", home, base_url=tiny_dataset.as_uri()) == folder


def test_fetch_refuses_a_file_whose_checksum_differs(tmp_path, tiny_dataset):
    (tiny_dataset / "sub" / "a.txt").write_bytes(b"tampered\n")
    home = tmp_path / "home"
    with pytest.raises(LoaderError, match="SHA-256 .* differs"):
        fetch.fetch_dataset("tiny", home, base_url=tiny_dataset.as_uri())
    assert not any(p.is_file() for p in home.rglob("*"))  # nothing half-written or wrong is kept


@pytest.mark.parametrize("name", ["../escaped.txt", "sub/../../escaped.txt", "/tmp/escaped.txt"])
def test_fetch_refuses_a_file_name_that_leads_outside_its_cache_folder(tmp_path, tiny_dataset, monkeypatch, name):
    digest = hashlib.sha256(b"hello, table tennis\n").hexdigest()
    monkeypatch.setitem(SOURCES, "tiny", [("owner/repo", "0" * 40, [(name, "data/a.txt", digest)])])
    with pytest.raises(LoaderError, match="leads outside the cache folder"):
        fetch.fetch_dataset("tiny", tmp_path / "home", base_url=tiny_dataset.as_uri())
    assert not (tmp_path / "escaped.txt").exists() and not (tmp_path / "home").exists()


def test_fetch_without_download_names_the_missing_file(tmp_path, tiny_dataset):
    with pytest.raises(LoaderError, match="is not in the cache"):
        fetch.fetch_dataset("tiny", tmp_path / "home", download_if_missing=False)
    with pytest.raises(LoaderError, match="cannot be downloaded"):
        fetch.fetch_dataset("tiny", tmp_path / "home", base_url=(tmp_path / "nowhere").as_uri())


def test_the_data_home_comes_from_the_environment(tmp_path, monkeypatch):
    monkeypatch.setenv(fetch.DATA_HOME_ENV, str(tmp_path / "cache"))
    assert fetch.get_data_home() == tmp_path / "cache"
    assert fetch.get_data_home(tmp_path / "given") == tmp_path / "given"


def test_every_dataset_is_registered_with_github_urls_at_fixed_commits():
    assert set(SOURCES) >= set(FORMATS)
    for name in FORMATS:
        files = fetch.dataset_files(name)
        assert files and all(f.url.startswith("https://raw.githubusercontent.com/") for f in files)
        assert all(len(f.sha256) == 64 for f in files)
    assert len(fetch.dataset_files("tt3d")) == 81


@pytest.mark.realdata
@pytest.mark.parametrize("name,folder", [("sony-ace", "sony_ace"), ("lyon", "lyon"), ("tt3d", "tt3d"),
                                         ("palsim", "palsim"), ("openttgames", "openttgames")])
def test_fetching_from_a_local_copy_gives_loadable_checked_files(tmp_path, shared_data, name, folder):
    got = fetch.fetch_dataset(name, tmp_path, base_url=(shared_data / folder).as_uri())
    helper = {"sony-ace": pp.fetch_sony_ace, "lyon": pp.fetch_lyon, "tt3d": pp.fetch_tt3d,
              "palsim": pp.fetch_palsim, "openttgames": pp.fetch_openttgames}[name]
    fetched = helper(tmp_path, download_if_missing=False)
    target = fetched / "events" if name == "openttgames" else fetched
    assert load(name, target).report.strokes > 0
    assert got == tmp_path / name


# --- the load subcommand ---------------------------------------------------------------

def test_the_cli_accepts_every_loader_format_and_refuses_others():
    parser = build_parser()
    assert [parser.parse_args(["load", name, "x", "--out", "s.parquet"]).format for name in FORMATS] == [
        "sony-ace", "lyon", "tt3d", "palsim", "openttgames"]
    with pytest.raises(SystemExit) as exit_info:
        main(["load", "sony", "x", "--out", "s.parquet"])
    assert exit_info.value.code == 2


def test_load_writes_strokes_and_a_report(tmp_path, capsys):
    path = tmp_path / "match.csv"
    path.write_text("player_id,rally_id,type,timestamp,ball_pos,ball_vel_out,ball_spin_out\n"
                    "H,/game_0/rally_0/event1,shot_p2,1.0,[1.6 0.1 0.2],[-4 0.5 0.5],[1 2 3]\n"
                    "H,/game_0/rally_0/event2,bounce_p2,1.2,[0.8 0.2 0.02],[-4 0.5 2],[1 2 3]\n"
                    "H,/game_0/rally_0/event3,bounce_p1,1.5,[-0.7 0.3 0.02],[-4 0.5 2],[1 2 3]\n")
    out, report = tmp_path / "strokes.parquet", tmp_path / "report.json"
    assert main(["load", "sony-ace", str(path), "--out", str(out), "--report", str(report)]) == 0
    strokes = read_strokes(out)
    assert len(strokes) == 1 and strokes["outcome"].tolist() == ["winner"]
    written = json.loads(report.read_text())
    assert {"rows_read", "strokes", "dropped", "unavailable_features"} <= set(written)
    assert (written["rows_read"], written["strokes"], written["dropped"]) == (3, 1, {})
    assert read_metadata(out)["load_report"] == written
    assert "1 strokes in 1 rallies" in capsys.readouterr().out
    assert main(["load", "sony-ace", str(path), "--out", str(tmp_path / "q.csv"), "--quiet"]) == 0
    assert capsys.readouterr().out == "" and len(pd.read_csv(tmp_path / "q.csv")) == 1


def test_load_usage_errors_exit_2(tmp_path):
    for argv in (["load", "excel", "x.csv", "--out", "o.parquet"], ["load", "lyon", "x.csv"],
                 ["load", "sony-ace", "x.csv", "--out", "o.parquet", "--frame-rate", "25"],
                 ["load", "lyon", "x.csv", "--out", "o.parquet", "--frame-rate", "-1"],
                 ["load", "lyon", "x.csv", "--out", "o.parquet", "--gap", "1"],
                 ["load", "lyon", "x.csv", "--out", "o.txt"]):
        with pytest.raises(SystemExit) as exit_info:
            main(argv)
        assert exit_info.value.code == 2


@pytest.mark.realdata
def test_load_lyon_with_a_frame_rate_from_the_command_line(tmp_path, shared_data):
    source = shared_data / "lyon" / "ALEXIS-LEBRUN_vs_MA-LONG_annotation_enrichi2.csv"
    out = tmp_path / "lyon.parquet"
    assert main(["load", "lyon", str(source), "--out", str(out), "--frame-rate", "50", "--quiet"]) == 0
    strokes = read_strokes(out)
    assert len(strokes) == 363 and strokes["t_hit"].iloc[0] == pytest.approx(45 / 50)
    assert read_metadata(out)["load_report"]["settings"] == {"frame_rate": 50.0}


@pytest.mark.realdata
def test_load_tt3d_folder_from_the_command_line(tmp_path, shared_data, capsys):
    out = tmp_path / "tt3d.parquet"
    assert main(["load", "tt3d", str(shared_data / "tt3d"), "--out", str(out), "--gap", "0.6"]) == 0
    assert len(read_strokes(out)) == 80 and "43 rallies" in capsys.readouterr().out


def test_load_debug_shows_the_traceback_and_help_lists_the_options(tmp_path):
    import subprocess
    import sys

    empty = tmp_path / "empty.csv"
    empty.write_text("")
    with pytest.raises(LoaderError, match="empty.csv: is empty"):
        main(["load", "lyon", str(empty), "--out", str(tmp_path / "s.parquet"), "--debug"])
    result = subprocess.run([sys.executable, "-m", "pingpong_irl.cli", "load", "--help"],
                            capture_output=True, text=True)
    assert result.returncode == 0
    assert all(option in result.stdout for option in ("--out", "--report", "--frame-rate", "--force", "--quiet"))

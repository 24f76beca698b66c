"""The command line: features end to end, exit codes, errors and safe outputs."""

import json
import subprocess
import sys

import pandas as pd
import pytest

from pingpong_irl import FEATURE_NAMES, __version__
from pingpong_irl.cli import main

from conftest import make_strokes


@pytest.fixture
def strokes_csv(tmp_path, hand_strokes):
    path = tmp_path / "strokes.csv"
    hand_strokes.to_csv(path, index=False)
    return path


def test_features_writes_ids_and_one_column_per_feature(tmp_path, strokes_csv, capsys):
    out = tmp_path / "features.parquet"
    assert main(["features", str(strokes_csv), "--out", str(out), "--json", str(tmp_path / "r.json")]) == 0
    table = pd.read_parquet(out)
    assert list(table.columns) == ["match_id", "rally_id", "stroke_index", "hitter", "receiver", *FEATURE_NAMES]
    assert len(table) == 4 and table["won"].tolist() == [0, 1, 0, 0]
    report = json.loads((tmp_path / "r.json").read_text())
    assert report["strokes"] == 4 and report["unavailable"] == {}
    assert "4 strokes" in capsys.readouterr().out


def test_a_csv_without_bounce_x_exits_1_naming_it_and_writes_nothing(tmp_path, hand_strokes, capsys):
    path = tmp_path / "nobounce.csv"
    hand_strokes.drop(columns=["bounce_x"]).to_csv(path, index=False)
    out = tmp_path / "features.parquet"
    assert main(["features", str(path), "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert "bounce_x" in err and "nobounce.csv" in err and "Traceback" not in err
    assert err.count("\n") == 1
    assert not out.exists() and sorted(p.name for p in tmp_path.iterdir()) == ["nobounce.csv"]


def test_an_existing_output_needs_force(tmp_path, strokes_csv, capsys):
    out = tmp_path / "features.parquet"
    assert main(["features", str(strokes_csv), "--out", str(out)]) == 0
    assert main(["features", str(strokes_csv), "--out", str(out)]) == 2  # a usage error, not bad data
    err = capsys.readouterr().err
    assert "use --force to replace it" in err and "force=True" not in err
    assert main(["features", str(strokes_csv), "--out", str(out), "--force"]) == 0


def test_the_output_may_not_be_the_input(strokes_csv, capsys):
    assert main(["features", str(strokes_csv), "--out", str(strokes_csv), "--force"]) == 1
    assert "also an input" in capsys.readouterr().err
    assert pd.read_csv(strokes_csv).shape[0] == 4


def test_usage_errors_exit_2(strokes_csv):
    with pytest.raises(SystemExit) as exit_info:
        main(["features", str(strokes_csv)])  # no --out
    assert exit_info.value.code == 2
    with pytest.raises(SystemExit) as exit_info:
        main(["features", str(strokes_csv), "--out", "x.parquet", "--smash-threshold", "-3"])
    assert exit_info.value.code == 2


def test_debug_shows_the_traceback(tmp_path):
    with pytest.raises(Exception, match="no such file"):
        main(["features", str(tmp_path / "absent.csv"), "--out", str(tmp_path / "f.parquet"), "--debug"])


def test_installed_command_reports_version_and_help():
    result = subprocess.run([sys.executable, "-m", "pingpong_irl.cli", "--version"], capture_output=True, text=True)
    assert result.returncode == 0 and __version__ in result.stdout
    result = subprocess.run([sys.executable, "-m", "pingpong_irl.cli", "features", "--help"],
                            capture_output=True, text=True)
    assert result.returncode == 0 and "--out" in result.stdout


def test_bad_data_from_a_subprocess_has_no_traceback(tmp_path):
    path = tmp_path / "bad.csv"
    make_strokes([dict(outcome="maybe")]).to_csv(path, index=False)
    result = subprocess.run([sys.executable, "-m", "pingpong_irl.cli", "features", str(path), "--out",
                             str(tmp_path / "f.parquet")], capture_output=True, text=True)
    assert result.returncode == 1
    assert result.stderr.startswith("pingpong-irl: error: ") and "Traceback" not in result.stderr
    assert "outcome" in result.stderr


def test_every_listed_command_module_adds_its_subcommand_in_order():
    from importlib import import_module

    from pingpong_irl.cli import COMMANDS, build_parser

    actions = [a for a in build_parser()._actions if a.__class__.__name__ == "_SubParsersAction"]
    assert list(actions[0].choices) == list(COMMANDS)
    for name in COMMANDS:
        module = import_module(f"pingpong_irl.cli.{name}")
        assert callable(module.add) and callable(module.run)

"""``pingpong-irl infer``: the JSON it writes, per-player fits, bootstrap, and its errors."""

import json

import pytest

from pingpong_irl.cli import main
from pingpong_irl.strokes import write_strokes
from pingpong_irl.testing.toy import boltzmann_toy


@pytest.fixture(scope="module")
def strokes_file(tmp_path_factory):
    toy = boltzmann_toy(200, rally_length=4, random_state=3)
    strokes = toy.strokes.copy()
    # A second expert, 'coach', takes the expert's place in odd rallies: three players in all.
    odd = strokes["rally_id"].str[1:].astype(int) % 2 == 1
    for column in ("hitter", "receiver", "rally_winner"):
        strokes.loc[odd, column] = strokes.loc[odd, column].astype(str).replace({"expert": "coach"})
    path = tmp_path_factory.mktemp("data") / "strokes.parquet"
    write_strokes(strokes, path)
    return path


def test_infer_writes_the_documented_json(tmp_path, strokes_file, capsys):
    out = tmp_path / "weights.json"
    code = main(["infer", str(strokes_file), "--method", "re", "--horizon", "2", "--experts", "expert",
                 "--json", str(out)])
    assert code == 0
    result = json.loads(out.read_text())
    assert result["method"] == "re" and result["horizon"] == 2
    assert result["experts"] == ["expert"] and result["baseline"] == ["coach", "novice"]
    assert set(result["weights"]["ball_speed"]) == {"per_std", "raw", "ci", "uncertain"}
    assert result["weights"]["ball_speed"]["ci"] is None
    assert set(result["feature_scale"]["ball_speed"]) == {"mean", "std"}
    assert result["diagnostics"]["solver"] == "L-BFGS-B" and "log_likelihood" in result["diagnostics"]
    assert "players" not in result
    printed = capsys.readouterr().out
    assert "RE horizon 2" in printed and "largest weights" in printed
    assert result["diagnostics"]["serves_left_out"] > 0
    assert main(["infer", str(strokes_file), "--method", "re", "--horizon", "1", "--experts", "expert",
                 "--include-serves", "--latent-aims", "0", "--n-alternatives", "8", "--quiet", "--force",
                 "--json", str(out)]) == 0
    diagnostics = json.loads(out.read_text())["diagnostics"]
    assert diagnostics["serves_left_out"] == 0
    assert diagnostics["alternatives"]["latent_aims"] == 0 and diagnostics["alternatives"]["n_alternatives"] == 8


def test_per_player_fits_and_bootstrap_intervals(tmp_path, strokes_file):
    out = tmp_path / "weights.json"
    code = main(["infer", str(strokes_file), "--method", "mms", "--horizon", "1", "--experts", "expert,coach",
                 "--baseline", "novice", "--per-player", "--bootstrap", "3", "--quiet", "--json", str(out)])
    assert code == 0
    result = json.loads(out.read_text())
    assert result["experts"] == ["expert", "coach"] and set(result["players"]) == {"expert", "coach"}
    solo = result["players"]["coach"]
    assert solo["experts"] == ["coach"] and solo["baseline"] == ["novice"]
    low, high = solo["weights"]["opp_distance"]["ci"]
    assert low <= high


def test_re_players_and_mmg_run_from_the_command_line(tmp_path, strokes_file):
    for method, extra in (("re", ["--alternatives", "players"]), ("mmg", [])):
        out = tmp_path / f"{method}.json"
        assert main(["infer", str(strokes_file), "--method", method, "--horizon", "1", "--experts", "expert",
                     "--quiet", "--json", str(out), *extra]) == 0
        assert json.loads(out.read_text())["method"] == method


def test_bad_data_exits_1_with_one_sentence_and_writes_nothing(tmp_path, strokes_file, capsys):
    out = tmp_path / "weights.json"
    code = main(["infer", str(strokes_file), "--method", "mms", "--horizon", "1", "--experts", "ghost",
                 "--json", str(out)])
    assert code == 1 and not out.exists()
    err = capsys.readouterr().err
    assert err.startswith("pingpong-irl: error: --experts: player 'ghost'") and err.count("\n") == 1


def test_an_existing_output_needs_force(tmp_path, strokes_file, capsys):
    out = tmp_path / "weights.json"
    out.write_text("{}")
    args = ["infer", str(strokes_file), "--method", "mms", "--horizon", "1", "--experts", "expert", "--quiet",
            "--json", str(out)]
    assert main(args) == 2 and "--force" in capsys.readouterr().err  # a usage error: the output exists
    assert main(args + ["--force"]) == 0 and json.loads(out.read_text())["method"] == "mms"


@pytest.mark.parametrize("args", [
    ["--method", "svm", "--horizon", "1"],
    ["--method", "re", "--horizon", "0"],
    ["--method", "re", "--horizon", "1", "--alternatives", "random"],
    ["--method", "re", "--horizon", "1", "--bootstrap", "-2"],
])
def test_usage_errors_exit_2(tmp_path, strokes_file, args):
    with pytest.raises(SystemExit) as info:
        main(["infer", str(strokes_file), "--experts", "expert", "--json", str(tmp_path / "w.json"), *args])
    assert info.value.code == 2

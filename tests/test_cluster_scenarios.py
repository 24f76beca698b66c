"""Style clustering end to end: candidate sets from stroke tables, the command, simulated styles, Sony Ace."""

import json
import tomllib
from pathlib import Path

import numpy as np
import pytest

from pingpong_irl.cli import main
from pingpong_irl.cluster import adjusted_rand_index, anid, cluster_styles
from pingpong_irl.irl import candidate_sets
from pingpong_irl.sim import load_scenario, parse_scenario, simulate
from pingpong_irl.strokes import write_strokes
from pingpong_irl.testing.toy import boltzmann_toy

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def toy_file(tmp_path_factory):
    toy = boltzmann_toy(300, rally_length=4, random_state=3)
    path = tmp_path_factory.mktemp("data") / "strokes.parquet"
    write_strokes(toy.strokes, path)
    return toy.strokes, path


def test_candidate_sets_hold_every_non_serve_stroke_under_one_scale(toy_file):
    strokes, _ = toy_file
    sets = candidate_sets(strokes, ["expert", "novice"], 1, n_alternatives=8, random_state=0)
    non_serves = strokes[strokes["stroke_index"] > 0]
    assert sets.candidates.shape == (len(non_serves), 9, len(sets.names))
    assert sorted(sets.players) == ["expert", "novice"]
    assert (sets.player == "expert").sum() == (non_serves["hitter"] == "expert").sum()
    assert sets.valid[:, 0].all()
    observed = sets.candidates[:, 0]
    assert np.allclose(observed.mean(axis=0)[np.abs(sets.scale["std"].to_numpy()) > 0], 0.0, atol=0.25)
    assert sets.diagnostics["serves_left_out"] == int((strokes["stroke_index"] == 0).sum())


def test_cluster_command_writes_the_documented_json(tmp_path, toy_file, capsys):
    _, path = toy_file
    out = tmp_path / "clusters.json"
    code = main(["cluster", str(path), "--method", "dpm-irl", "--sweeps", "60", "--seed", "1", "--json", str(out)])
    assert code == 0
    payload = json.loads(out.read_text())
    assert set(payload) >= {"n_clusters", "assignments", "coassignment", "clusters", "k_posterior", "diagnostics"}
    assert set(payload["assignments"]) == {"expert", "novice"}
    co = payload["coassignment"]
    assert sorted(co["players"]) == ["expert", "novice"] and np.allclose(np.diag(co["matrix"]), 1.0)
    first = next(iter(payload["clusters"].values()))
    assert set(first["ball_speed"]) == {"per_std", "raw", "ci", "ci_raw"}
    assert sorted(p for members in payload["members"].values() for p in members) == ["expert", "novice"]
    assert "cluster 0:" in capsys.readouterr().out
    assert main(["cluster", str(path), "--method", "em", "--n-clusters", "2", "--quiet", "--force",
                 "--json", str(out)]) == 0
    assert json.loads(out.read_text())["n_clusters"] == 2


def test_the_report_reads_the_cluster_json(tmp_path, toy_file):
    from pingpong_irl.report.sections import clusters_section

    _, path = toy_file
    out = tmp_path / "clusters.json"
    assert main(["cluster", str(path), "--method", "em", "--n-clusters", "2", "--quiet", "--json", str(out)]) == 0
    section = clusters_section(json.loads(out.read_text()), {})
    assert section["id"] == "clusters" and "2 clusters" in section["paragraphs"][0]


def test_cluster_command_errors_are_one_sentence_and_leave_no_output(tmp_path, toy_file, capsys):
    _, path = toy_file
    out = tmp_path / "clusters.json"
    assert main(["cluster", str(path), "--method", "dpgmm", "--players", "expert,ghost", "--json", str(out)]) == 1
    err = capsys.readouterr().err
    assert err.startswith("pingpong-irl: error: --players: player 'ghost'") and err.count("\n") == 1
    assert not out.exists()
    with pytest.raises(SystemExit) as info:
        main(["cluster", str(path), "--method", "em", "--sweeps", "10", "--json", str(out)])
    assert info.value.code == 2
    out.write_text("{}")
    assert main(["cluster", str(path), "--method", "em", "--json", str(out)]) == 2  # the output exists
    assert "--force" in capsys.readouterr().err and out.read_text() == "{}"


def style_scenario_text() -> str:
    """Twelve players in three styles, four each, their weights written out here."""
    styles = {
        "attacker": [{"ball_speed": 0.12, "smash": 0.8, "angle_elevation": -1.0},
                     {"ball_speed": 0.10, "smash": 1.0, "angle_elevation": -0.8},
                     {"ball_speed": 0.14, "smash": 0.7, "angle_elevation": -1.2},
                     {"ball_speed": 0.11, "smash": 0.9, "angle_elevation": -1.1}],
        "placer": [{"edge_side": -1.5, "edge_end": -1.0, "opp_distance": 0.8},
                   {"edge_side": -1.2, "edge_end": -1.2, "opp_distance": 1.0},
                   {"edge_side": -1.8, "edge_end": -0.8, "opp_distance": 0.6},
                   {"edge_side": -1.4, "edge_end": -1.1, "opp_distance": 0.9}],
        "jammer": [{"elbow_distance": -1.5, "opp_motion": -0.6, "cell_mid_mid": 0.6},
                   {"elbow_distance": -1.2, "opp_motion": -0.8, "cell_mid_mid": 0.4},
                   {"elbow_distance": -1.8, "opp_motion": -0.5, "cell_mid_mid": 0.8},
                   {"elbow_distance": -1.4, "opp_motion": -0.7, "cell_mid_mid": 0.5}],
    }
    lines = ["[simulation]", "seed = 21", "dt = 0.0005", "",
             "[[players]]", 'id = "opponent"', "rationality = 5.0", "execution_noise = 0.05",
             "weights = { cell_long_mid = 0.3, opp_distance = 0.5, won = 3.0, lost = -3.0 }", ""]
    matches = []
    for style, players in styles.items():
        for k, weights in enumerate(players, start=1):
            body = ", ".join(f"{n} = {w}" for n, w in weights.items())
            lines += ["[[players]]", f'id = "{style}_{k}"', "rationality = 6.0", "execution_noise = 0.05",
                      "max_speed = 28.0", f"weights = {{ {body}, won = 3.0, lost = -3.0 }}", ""]
            matches += ["[[matches]]", f'players = ["{style}_{k}", "opponent"]', "rallies = 45", ""]
    return "\n".join(lines + matches)


def check_recovery(strokes, groups, baseline):
    players = list(groups)
    truth = [groups[p] for p in players]
    found = {}
    for method, params in (("dpm-irl", {"n_sweeps": 300, "progress": False}), ("dpgmm", {})):
        result = cluster_styles(strokes, method, players, baseline, 1, random_state=0, **params)
        labels = result.labels[players]
        found[method] = (result.n_clusters, adjusted_rand_index(truth, labels), anid(truth, labels))
    for k, ari, distance in found.values():
        assert k == 3 and ari >= 0.9, found
        assert distance <= 0.2, found


@pytest.mark.slow
def test_both_dp_methods_recover_the_styles_of_simulator_styles_toml():
    scenario = load_scenario(REPO / "simulator" / "styles.toml")
    strokes = simulate(scenario).strokes
    groups = tomllib.loads((REPO / "simulator" / "styles.toml").read_text())["meta"]["style_groups"]
    check_recovery(strokes, groups, ["opponent", "random"])


@pytest.mark.slow
def test_both_dp_methods_recover_twelve_players_in_three_styles():
    scenario = parse_scenario(tomllib.loads(style_scenario_text()), name="twelve")
    strokes = simulate(scenario).strokes
    groups = {pid: pid.split("_")[0] for pid in scenario.players if pid != "opponent"}
    check_recovery(strokes, groups, ["opponent"])


@pytest.mark.realdata
@pytest.mark.slow
def test_sony_ace_players_are_clustered_with_the_robot_among_them(shared_data):
    from pingpong_irl.loaders import load_sony_ace

    strokes, _ = load_sony_ace(shared_data / "sony_ace" / "match_data.csv")
    players = sorted(set(strokes["hitter"].astype(str)))
    result = cluster_styles(strokes, "dpm-irl", players, None, 1, random_state=0, n_sweeps=200, progress=False)
    assert sorted(result.labels.index) == players
    co = result.coassignment.to_numpy()
    assert np.allclose(co, co.T) and np.allclose(np.diag(co), 1.0)
    assert result.k_posterior.sum() == pytest.approx(1.0)

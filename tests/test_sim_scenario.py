"""Scenario files and player profiles: the shipped scenarios load; bad ones get one clear sentence."""

from pathlib import Path

import pytest

from pingpong_irl.errors import ScenarioError
from pingpong_irl.sim import (
    PlayerProfile,
    builtin_scenario,
    builtin_scenarios,
    find_scenario,
    load_scenario,
    parse_scenario,
)

SIMULATOR = Path(__file__).resolve().parents[1] / "simulator"


def _scenario(**changes):
    data = {"simulation": {"seed": 1}, "players": [{"id": "a", "weights": {"won": 1.0}}, {"id": "b"}],
            "matches": [{"players": ["a", "b"], "rallies": 3}]}
    for key, value in changes.items():
        section, _, field = key.partition("__")
        if section == "player":
            data["players"][0][field] = value
        elif section == "match":
            data["matches"][0][field] = value
        else:
            data["simulation"][field] = value
    return data


def test_the_shipped_paper_scenario_is_the_study_design():
    scenario = load_scenario(SIMULATOR / "paper.toml")
    players = scenario.players
    skilled = [p for p in players.values() if p.id.startswith("expert")]
    naive = [p for p in players.values() if p.id.startswith("naive")]
    assert len(skilled) == 2 and all(p.horizon == 3 for p in skilled)
    assert len(naive) == 5 and all(p.horizon == 1 for p in naive)
    assert min(p.execution_noise for p in naive) > max(p.execution_noise for p in skilled)
    assert max(p.rationality for p in naive) < min(p.rationality for p in skilled)
    assert any(p.rationality == 0 for p in players.values())  # the random baseline
    assert all("opponent" in m.players for m in scenario.matches)
    expert = players["expert_1"].weights
    assert expert["cell_long_bh"] > 0 > expert["cell_long_fh"] and expert["opp_distance"] > 0
    assert expert["angle_elevation"] < 0  # flat balls


def test_the_shipped_styles_scenario_has_three_groups_of_equal_skill():
    scenario = load_scenario(SIMULATOR / "styles.toml")
    groups = scenario.meta["style_groups"]
    assert sorted(set(groups.values())) == ["attacker", "jammer", "placer"]
    members = [scenario.players[pid] for pid in groups]
    assert len({(p.horizon, p.rationality, p.execution_noise) for p in members}) == 1
    assert len({tuple(sorted(p.weights.items())) for p in members}) == len(members)
    assert any(p.rationality == 0 for p in scenario.players.values())


@pytest.mark.parametrize("changes, message", [
    ({"player__weights": {"backspin": 1.0}}, "unknown feature 'backspin'"),
    ({"player__execution_noise": -0.1}, "'execution_noise' expected at least 0"),
    ({"player__horizon": 0}, "'horizon' expected a whole number from 1 to 5"),
    ({"player__handedness": "both"}, "'handedness' expected 'right' or 'left'"),
    ({"player__speed": 3}, "unknown field 'speed'"),
    ({"match__players": ["a", "zed"]}, "unknown player 'zed'"),
    ({"match__rallies": 0}, "'rallies' expected a positive whole number"),
    ({"sim__dt": 0.002}, "'dt' expected a step in"),
])
def test_invalid_scenarios_are_refused_naming_the_field(changes, message):
    with pytest.raises(ScenarioError, match=message):
        parse_scenario(_scenario(**changes), source="my.toml")


def test_errors_name_the_file(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text("[simulation\nseed = 1\n")
    with pytest.raises(ScenarioError, match=r"bad.toml: is not valid TOML"):
        load_scenario(path)
    with pytest.raises(ScenarioError, match=r"no such file"):
        load_scenario(tmp_path / "absent.toml")


def test_duplicate_player_ids_are_refused():
    data = _scenario()
    data["players"].append({"id": "a"})
    with pytest.raises(ScenarioError, match="id 'a' is used twice"):
        parse_scenario(data)


def test_profiles_give_weights_over_the_documented_features():
    profile = PlayerProfile("p", weights={"won": 2.0, "edge_side": -1.0})
    vector = profile.weight_vector(("won", "lost", "edge_side"))
    assert vector.tolist() == [2.0, 0.0, -1.0]
    assert profile.to_dict()["weights"] == {"won": 2.0, "edge_side": -1.0}


# --- built-in scenarios (package data) ---------------------------------------------------

PACKAGED = Path(__file__).resolve().parents[1] / "pingpong_irl" / "scenarios"


def test_the_packaged_scenarios_are_byte_identical_copies_of_the_simulator_folder():
    shipped = {p.name: p.read_bytes() for p in SIMULATOR.glob("*.toml")}
    packaged = {p.name: p.read_bytes() for p in PACKAGED.glob("*.toml")}
    assert set(packaged) == set(shipped) and len(shipped) >= 4
    differing = [name for name in shipped if packaged[name] != shipped[name]]
    assert not differing, f"pingpong_irl/scenarios differs from simulator/ in {differing}: copy simulator/ over"


def test_built_in_scenarios_are_found_by_name():
    assert builtin_scenarios() == tuple(sorted(p.stem for p in SIMULATOR.glob("*.toml")))
    assert builtin_scenario("paper").to_dict() == load_scenario(SIMULATOR / "paper.toml").to_dict()


def test_a_file_wins_over_a_built_in_name_and_an_unknown_name_is_refused(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert find_scenario("sample").name == "sample"  # no file called 'sample' here: the built-in one
    (tmp_path / "sample").write_text('[[players]]\nid = "a"\n[[players]]\nid = "b"\n'
                                     '[[matches]]\nplayers = ["a", "b"]\nrallies = 2\n')
    assert set(find_scenario("sample").players) == {"a", "b"}
    with pytest.raises(ScenarioError, match="nowhere: no such file and no built-in scenario.*paper"):
        find_scenario("nowhere")
    with pytest.raises(ScenarioError, match="built-in scenario 'nowhere': unknown; expected one of"):
        builtin_scenario("nowhere")

"""The main job: ``pingpong-irl demo`` end to end on a small version of the paper-like scenario."""

import json

import pytest

from pingpong_irl.cli import main

SMALL = """
[simulation]
seed = 5
[[players]]
id = "opponent"
rationality = 5.0
weights = { opp_distance = 0.5, won = 3.0, lost = -3.0 }
[[players]]
id = "expert_1"
horizon = 2
rationality = 8.0
execution_noise = 0.04
weights = { cell_long_bh = 1.0, opp_distance = 1.0, won = 3.0, lost = -3.0 }
[[players]]
id = "naive_1"
rationality = 2.0
execution_noise = 0.1
weights = { cell_mid_mid = 0.5, won = 2.0, lost = -2.0 }
[[matches]]
players = ["expert_1", "opponent"]
rallies = 40
[[matches]]
players = ["naive_1", "opponent"]
rallies = 40
"""


@pytest.mark.slow
def test_the_demo_writes_its_outputs_and_a_summary(tmp_path, capsys):
    scenario = tmp_path / "small.toml"
    scenario.write_text(SMALL)
    out = tmp_path / "demo"
    assert main(["demo", "--scenario", str(scenario), "--out", str(out), "--quiet"]) == 0
    assert {p.name for p in out.iterdir()} == {"strokes.parquet", "strokes.truth.json", "summary.json",
                                               "summary.txt"}
    summary = json.loads((out / "summary.json").read_text())
    assert set(summary["methods"]) == {"re", "mms", "mmg"}
    assert set(summary["horizons"]) == {"expert_1", "naive_1"}
    for found in summary["horizons"].values():  # every pick comes with its intervals and a verdict
        assert len(found["difference_interval_95"]) == 2
        assert found["clear"] == (not found["not_distinguishable_from"])
        assert all(low <= high for low, high in found["difference_interval_95"].values())
    assert -1.0 <= summary["expert_rewards"]["expert_1"]["cosine_to_truth"] <= 1.0
    assert summary["scenario"] == "small.toml"
    assert main(["demo", "--scenario", str(scenario), "--out", str(out), "--quiet"]) == 1  # outputs exist
    assert "--force" in capsys.readouterr().err


def test_the_demo_refuses_a_missing_scenario(tmp_path, capsys):
    assert main(["demo", "--scenario", str(tmp_path / "absent.toml"), "--out", str(tmp_path / "d")]) == 1
    err = capsys.readouterr().err
    assert "absent.toml: no such file and no built-in scenario" in err and "paper" in err
    assert not (tmp_path / "d").exists()


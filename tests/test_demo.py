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
id = "expert_2"
horizon = 2
rationality = 8.0
execution_noise = 0.04
handedness = "left"
weights = { cell_long_bh = 0.8, opp_distance = 1.2, won = 3.0, lost = -3.0 }
[[players]]
id = "naive_1"
rationality = 2.0
execution_noise = 0.1
weights = { cell_mid_mid = 0.5, won = 2.0, lost = -2.0 }
[[players]]
id = "naive_2"
rationality = 2.0
execution_noise = 0.1
weights = { edge_side = 0.5, won = 2.0, lost = -2.0 }
[[matches]]
players = ["expert_1", "opponent"]
rallies = 60
[[matches]]
players = ["expert_2", "opponent"]
rallies = 60
[[matches]]
players = ["naive_1", "opponent"]
rallies = 40
[[matches]]
players = ["naive_2", "opponent"]
rallies = 40
"""


@pytest.fixture(scope="module")
def demo_run(tmp_path_factory):
    """Run the quick demo twice into the same folder (the second run replaces the first's output)."""
    root = tmp_path_factory.mktemp("demo")
    scenario = root / "small.toml"
    scenario.write_text(SMALL)
    out = root / "demo"
    out.mkdir()
    (out / "notes.txt").write_text("the analyst's own file")
    codes = [main(["demo", "--scenario", str(scenario), "--out", str(out), "--quick", "--quiet", "--n-jobs", "1"])
             for _ in range(2)]
    return out, codes


@pytest.mark.slow
def test_the_demo_reruns_into_its_own_folder_and_leaves_other_files_alone(demo_run):
    out, codes = demo_run
    assert codes == [0, 0]
    assert (out / "notes.txt").read_text() == "the analyst's own file"
    written = {p.relative_to(out).as_posix() for p in out.rglob("*") if p.is_file()}
    assert {"index.html", "report.json", "strokes.parquet", "strokes.truth.json", "summary.json", "summary.txt",
            "horizons.json", "cluster.json"} <= written
    assert any(name.startswith("figures/") and name.endswith(".png") for name in written)
    assert not any(".report-staging" in name for name in written)


@pytest.mark.slow
def test_the_demo_answers_each_question_against_the_truth(demo_run):
    out, _ = demo_run
    summary = json.loads((out / "summary.json").read_text())
    assert summary["scenario"] == "small.toml"
    assert summary["experts"] == ["expert_1", "expert_2"] and summary["novices"] == ["naive_1", "naive_2"]
    # the experts' shared reward is recovered from the simulated strokes
    assert summary["rewards"]["experts_against_novices"]["re"]["H1"] >= 0.6
    for player, found in summary["horizons"].items():  # each verdict is a horizon the study compared, or none
        assert found["true_horizon"] == (2 if player.startswith("expert") else 1)
        assert found["best_horizon"] in (None, 1, 2)
        assert found["reason"]
    assignments = summary["cluster"]["assignments"]
    assert set(assignments) == {"expert_1", "expert_2", "naive_1", "naive_2"}
    text = (out / "summary.txt").read_text()
    assert "Who plans how far ahead" in text and str(out / "index.html") in text
    page = (out / "index.html").read_text()
    for section in ("How far ahead players plan", "Which players share a style"):
        assert section in page


def test_the_demo_refuses_a_missing_scenario(tmp_path, capsys):
    assert main(["demo", "--scenario", str(tmp_path / "absent.toml"), "--out", str(tmp_path / "d")]) == 1
    err = capsys.readouterr().err
    assert "absent.toml: no such file and no built-in scenario" in err and "paper" in err
    assert not (tmp_path / "d").exists()


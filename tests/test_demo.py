"""The main job: ``pingpong-irl demo`` end to end on a small version of the paper-like scenario."""

import json
import os
import subprocess
import sys
import time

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
    """Kill a demo midway, then run the quick demo twice into the same folder (with a cache of its own)."""
    root = tmp_path_factory.mktemp("demo")
    scenario = root / "small.toml"
    scenario.write_text(SMALL)
    out = root / "demo"
    out.mkdir()
    (out / "notes.txt").write_text("the analyst's own file")
    env = {**os.environ, "PINGPONG_IRL_CACHE": str(root / "cache")}
    argv = ["demo", "--scenario", str(scenario), "--out", str(out), "--quick", "--quiet", "--n-jobs", "2"]
    killed = subprocess.Popen([sys.executable, "-m", "pingpong_irl.cli", *argv], env=env,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    time.sleep(8.0)
    running = killed.poll() is None
    killed.kill()
    killed.wait()
    after_kill = sorted(p.name for p in out.iterdir())
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("PINGPONG_IRL_CACHE", str(root / "cache"))
        codes = [main(argv) for _ in range(2)]
    return out, codes, running, after_kill


@pytest.mark.slow
def test_a_killed_demo_leaves_the_folder_as_it_was_and_reruns_into_it(demo_run):
    out, codes, running, after_kill = demo_run
    assert running and after_kill == ["notes.txt"]  # killed while it worked; nothing half-written
    assert codes == [0, 0]
    assert (out / "notes.txt").read_text() == "the analyst's own file"
    written = {p.relative_to(out).as_posix() for p in out.rglob("*") if p.is_file()}
    assert {"index.html", "report.json", "strokes.parquet", "strokes.truth.json", "summary.json", "summary.txt",
            "horizons.json", "classify.json", "cluster.json"} <= written
    assert any(name.startswith("figures/") and name.endswith(".png") for name in written)
    assert not any("staging" in name for name in written)


@pytest.mark.slow
def test_the_demo_answers_each_question_against_the_truth(demo_run):
    out = demo_run[0]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["experts"] == ["expert_1", "expert_2"] and summary["novices"] == ["naive_1", "naive_2"]
    # what the experts want: their shared reward, recovered from the simulated strokes
    assert summary["rewards"]["experts_against_novices"]["re"]["H1"] >= 0.9
    for alone in summary["rewards"]["experts_alone"].values():
        assert alone["cosine_to_truth"] >= 0.8
    # who is an expert: the leave-one-player-out classifier gets at least three of the four right
    players = summary["classify"]["players"]
    right = sum(p["predicted"] == ("expert" if name.startswith("expert") else "novice") for name, p in players.items())
    assert set(players) == {"expert_1", "expert_2", "naive_1", "naive_2"} and right >= 3
    # which styles exist: the experts share a style that no naive player has
    assignments = summary["cluster"]["assignments"]
    assert assignments["expert_1"] == assignments["expert_2"]
    assert assignments["expert_1"] not in (assignments["naive_1"], assignments["naive_2"])
    # how far ahead: the coach's counts are those of the verdicts in the JSON
    verdicts = [(f["best_horizon"], f["true_horizon"]) for f in summary["horizons"].values()]
    counts = (sum(b == t for b, t in verdicts), sum(b is not None and b != t for b, t in verdicts),
              sum(b is None for b, _ in verdicts))
    text = (out / "summary.txt").read_text()
    assert f"right for {counts[0]} of 4 players, wrong for {counts[1]}, cannot tell for {counts[2]}" in text
    assert str(out / "index.html") in text
    page = (out / "index.html").read_text()
    for section in ("How far ahead players plan", "Which players share a style"):
        assert section in page
    for player in ("expert_1", "expert_2", "naive_1", "naive_2"):
        assert player in page


def test_the_demo_refuses_a_missing_scenario(tmp_path, capsys):
    assert main(["demo", "--scenario", str(tmp_path / "absent.toml"), "--out", str(tmp_path / "d")]) == 1
    err = capsys.readouterr().err
    assert "absent.toml: no such file and no built-in scenario" in err and "paper" in err
    assert not (tmp_path / "d").exists()



def test_a_rerun_reuses_the_cached_result_and_fresh_computes_it_again(tmp_path, monkeypatch):
    from pingpong_irl.report import demo

    monkeypatch.setenv("PINGPONG_IRL_CACHE", str(tmp_path / "cache"))
    calls = []

    def compute(out, seed, scenario, n_jobs, progress, quick):
        calls.append(seed)
        return f"found {len(calls)}\n\nReport: {out / 'index.html'}", {"index.html": b"<html>", "summary.txt": b"x"}

    monkeypatch.setattr(demo, "_compute", compute)
    first = demo.write_demo(tmp_path / "a", scenario="sample", seed=1)
    again = demo.write_demo(tmp_path / "b", scenario="sample", seed=1)
    assert calls == [1] and again == first.replace(str(tmp_path / "a"), str(tmp_path / "b"))
    assert (tmp_path / "b" / "summary.txt").read_text() == again + "\n"  # names its own folder's page
    demo.write_demo(tmp_path / "c", scenario="sample", seed=2)  # another seed: another entry
    demo.write_demo(tmp_path / "b", scenario="sample", seed=1, fresh=True)
    assert calls == [1, 2, 1]
    entry = demo._cache_entry("sample", 1, False)
    (entry / "files" / "index.html").write_bytes(b"damaged")
    demo.write_demo(tmp_path / "b", scenario="sample", seed=1)  # a damaged entry is computed again
    assert calls == [1, 2, 1, 1] and (tmp_path / "b" / "index.html").read_bytes() == b"<html>"

"""Runs on a Dask cluster: a local cluster on the loopback interface gives the local run's outputs."""

import json

import pytest

distributed = pytest.importorskip("distributed", reason="the optional 'dask' extra (dask[distributed]) is not "
                                                        "installed: pip install 'pingpong-irl[dask]'")

from pingpong_irl.cli import main  # noqa: E402
from pingpong_irl.errors import ParameterError  # noqa: E402
from pingpong_irl.parallel import SCHEDULER_ENV, active_cluster, on_cluster, runner, scheduler_address  # noqa: E402

SCENARIO = """
[simulation]
seed = 11

[[players]]
id = "expert"
horizon = 1
rationality = 8.0
weights = { cell_long_bh = 1.0, opp_distance = 1.2, won = 3.0, lost = -3.0 }

[[players]]
id = "novice"
rationality = 2.0
weights = { cell_mid_mid = 0.6, won = 2.0, lost = -2.0 }

[[matches]]
players = ["expert", "novice"]
rallies = 50
"""


@pytest.fixture(scope="module")
def cluster():
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=None, silence_logs=40) as local:
        yield local.scheduler_address


def _square(x):
    return x * x


@pytest.mark.slow
def test_simulate_and_bootstrapped_infer_on_a_cluster_give_the_local_outputs(tmp_path, cluster):
    scenario = tmp_path / "two.toml"
    scenario.write_text(SCENARIO)
    outputs = {}
    for where, extra in (("local", ["--jobs", "2"]), ("cluster", ["--scheduler", cluster])):
        strokes = tmp_path / f"{where}.parquet"
        weights = tmp_path / f"{where}.json"
        assert main(["simulate", str(scenario), "--out", str(strokes), "--quiet", *extra[:2]]) == 0
        infer_extra = ["--n-jobs", "2"] if where == "local" else extra
        assert main(["infer", str(strokes), "--method", "re", "--horizon", "1", "--experts", "expert",
                     "--bootstrap", "4", "--seed", "3", "--json", str(weights), "--quiet", *infer_extra]) == 0
        result = json.loads(weights.read_text())
        result["diagnostics"].pop("time_s")  # the fit's wall time, which depends on the run
        result["settings"].pop("n_jobs")  # the setting as given: the cluster's workers, not local processes
        outputs[where] = strokes.read_bytes(), result
    assert outputs["cluster"][0] == outputs["local"][0]  # the stroke tables, byte for byte
    assert outputs["cluster"][1] == outputs["local"][1]
    assert outputs["local"][1]["weights"]["opp_distance"]["ci"] is not None  # the bootstrap ran
    assert active_cluster() is None  # the command left no cluster behind


def test_runners_inside_on_cluster_run_on_its_workers_in_task_order(cluster):
    from joblib import delayed

    with on_cluster(cluster) as address:
        assert active_cluster() == address == cluster
        assert runner(1)(delayed(_square)(i) for i in range(12)) == [i * i for i in range(12)]
        client = distributed.get_client()
        assert len(client.scheduler_info()["workers"]) == 2
    assert active_cluster() is None


def test_the_scheduler_comes_from_the_flag_or_the_environment(monkeypatch):
    monkeypatch.delenv(SCHEDULER_ENV, raising=False)
    assert scheduler_address(None) is None
    monkeypatch.setenv(SCHEDULER_ENV, "tcp://127.0.0.1:1")
    assert scheduler_address(None) == "tcp://127.0.0.1:1"
    assert scheduler_address("tcp://10.0.0.1:8786") == "tcp://10.0.0.1:8786"


def test_an_unreachable_scheduler_is_one_error_naming_the_flag(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr("pingpong_irl.parallel.CONNECT_TIMEOUT", "1s")
    with pytest.raises(ParameterError, match="--scheduler"), on_cluster("tcp://127.0.0.1:9"):
        pass
    out = tmp_path / "s.parquet"
    assert main(["simulate", "sample", "--out", str(out), "--scheduler", "tcp://127.0.0.1:9", "--quiet"]) == 1
    assert "--scheduler" in capsys.readouterr().err and not out.exists()

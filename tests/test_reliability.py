"""Runs that are killed midway leave no partial output, and the same inputs and seed give the same outputs.

Every command here runs in a separate process, as a user runs it: an interrupted run is
killed with SIGINT (Ctrl-C) or SIGKILL while it works; reproducibility compares the files
two separate processes write, byte for byte (JSON results apart from the fit's measured
wall time, ``diagnostics.time_s``, and the recorded ``n_jobs`` setting, which differ by design).
"""

from __future__ import annotations

import hashlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

SCENARIO = """
[simulation]
seed = 3

[[players]]
id = "expert"
horizon = 1
rationality = 8.0
weights = { cell_long_bh = 1.0, opp_distance = 1.0, won = 3.0, lost = -3.0 }

[[players]]
id = "novice"
rationality = 2.0
weights = { cell_mid_mid = 0.6, won = 2.0, lost = -2.0 }

[[matches]]
players = ["expert", "novice"]
rallies = RALLIES
"""


def _cli(*args: str) -> list[str]:
    return [sys.executable, "-m", "pingpong_irl.cli", *args]


def _run(args: list[str], cwd: Path) -> subprocess.CompletedProcess:
    result = subprocess.run(_cli(*args), cwd=cwd, capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    return result


def _interrupt(args: list[str], cwd: Path, sig: int, after_s: float) -> None:
    """Start the command, let it work for ``after_s`` seconds, then send ``sig``; it must still have been running."""
    process = subprocess.Popen(_cli(*args), cwd=cwd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                               text=True, preexec_fn=_default_ctrl_c)
    deadline = time.monotonic() + after_s
    while time.monotonic() < deadline and process.poll() is None:
        time.sleep(0.05)
    assert process.poll() is None, "the command finished before it could be interrupted; give it more work"
    process.send_signal(sig)
    _, err = process.communicate(timeout=60)
    assert process.returncode != 0
    if sig == signal.SIGINT:  # Ctrl-C: one line, no traceback
        assert "Traceback" not in err and err.count("\n") <= 1, err


def _default_ctrl_c() -> None:
    """Give the command Ctrl-C's default action, as in a terminal (a background job's shell may ignore SIGINT)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _files(folder: Path) -> dict[str, str]:
    """Give every file under ``folder`` (hidden ones included) with its SHA-256."""
    return {p.relative_to(folder).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}


@pytest.fixture(scope="module")
def work(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("reliability")
    (root / "small.toml").write_text(SCENARIO.replace("RALLIES", "40"))
    (root / "long.toml").write_text(SCENARIO.replace("RALLIES", "4000"))
    _run(["simulate", "small.toml", "--out", "strokes.parquet", "--quiet"], root)
    return root


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGKILL], ids=["ctrl-c", "kill"])
def test_a_killed_simulation_leaves_no_output_and_a_rerun_succeeds(work, tmp_path, sig):
    (tmp_path / "long.toml").write_text((work / "long.toml").read_text())
    _interrupt(["simulate", "long.toml", "--out", "s.parquet", "--quiet"], tmp_path, sig, after_s=3.0)
    assert not (tmp_path / "s.parquet").exists() and not (tmp_path / "s.truth.json").exists()
    (tmp_path / "small.toml").write_text((work / "small.toml").read_text())
    _run(["simulate", "small.toml", "--out", "s.parquet", "--quiet"], tmp_path)
    assert set(_files(tmp_path)) == {"long.toml", "small.toml", "s.parquet", "s.truth.json"}  # no leftovers


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGKILL], ids=["ctrl-c", "kill"])
def test_a_killed_fit_leaves_no_output_and_a_rerun_succeeds(work, tmp_path, sig):
    strokes = str(work / "strokes.parquet")
    fit = ["infer", strokes, "--method", "re", "--horizon", "1", "--experts", "expert", "--json", "w.json",
           "--quiet", "--n-jobs", "1"]
    _interrupt([*fit, "--bootstrap", "400"], tmp_path, sig, after_s=4.0)
    assert not any(tmp_path.iterdir())
    _run([*fit, "--bootstrap", "3"], tmp_path)
    assert set(_files(tmp_path)) == {"w.json"}


@pytest.mark.slow
def test_a_killed_report_keeps_the_previous_report_and_a_rerun_succeeds(work, tmp_path):
    strokes = str(work / "strokes.parquet")
    report = ["report", strokes, "--out", "rep", "--quiet", "--n-jobs", "1", "--seed", "1"]
    _run([*report, "--bootstrap", "3"], tmp_path)
    before = _files(tmp_path / "rep")
    report_before = (tmp_path / "rep" / "report.json").read_bytes()
    _interrupt([*report, "--bootstrap", "400"], tmp_path, signal.SIGKILL, after_s=4.0)
    assert _files(tmp_path / "rep") == before  # the page and its files as the previous run left them
    _run([*report, "--bootstrap", "3"], tmp_path)
    after = _files(tmp_path / "rep")
    assert not any(".report-staging" in name for name in after)  # the killed run's staging folder is gone
    assert set(after) == set(before)
    same = {name for name in after if after[name] == before[name]}
    assert same == set(after) - {"report.json"}  # the same inputs and seed: the same page and figures
    rerun, first = (_comparable(tmp_path / "rep" / "report.json"), _comparable_bytes(report_before))
    assert rerun == first  # and the same numbers, apart from the fits' measured wall times


def _comparable(path: Path) -> bytes:
    """Give the file's bytes; a JSON result without the fit's measured wall time and the recorded n_jobs."""
    return path.read_bytes() if path.suffix != ".json" else _comparable_bytes(path.read_bytes())


def _comparable_bytes(content: bytes) -> bytes:
    """Give a JSON result's bytes without the fits' measured wall times and the recorded n_jobs."""
    data = json.loads(content)

    def strip(value):
        if isinstance(value, dict):
            return {k: strip(v) for k, v in value.items() if k not in ("time_s", "n_jobs")}
        if isinstance(value, list):
            return [strip(v) for v in value]
        return value

    return json.dumps(strip(data), sort_keys=True).encode()


COMMANDS = {
    "simulate": ["simulate", "{dir}/small.toml", "--out", "out.parquet", "--json", "out.json", "--jobs", "{jobs}"],
    "features": ["features", "{dir}/strokes.parquet", "--out", "out.parquet", "--json", "out.json"],
    "players": ["players", "{dir}/strokes.parquet", "--json", "out.json"],
    "infer": ["infer", "{dir}/strokes.parquet", "--method", "re", "--horizon", "2", "--experts", "expert",
              "--bootstrap", "4", "--seed", "5", "--n-jobs", "{jobs}", "--json", "out.json"],
    "horizons": ["horizons", "{dir}/strokes.parquet", "--experts", "expert", "--max-horizon", "2", "--seed", "5",
                 "--n-jobs", "{jobs}", "--json", "out.json"],
}


@pytest.mark.slow
@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_the_same_inputs_and_seed_give_the_same_outputs_in_separate_processes(work, tmp_path, command):
    outputs = []
    for jobs in ("1", "2"):
        folder = tmp_path / f"jobs{jobs}"
        folder.mkdir()
        _run([a.format(dir=work, jobs=jobs) for a in COMMANDS[command]] + ["--quiet"], folder)
        outputs.append({p.name: _comparable(p) for p in sorted(folder.iterdir())})
    assert outputs[0] and outputs[0] == outputs[1]


@pytest.mark.skipif(os.name != "posix", reason="process ids and signals as on POSIX")
def test_a_dead_runs_half_written_file_is_cleared_and_a_live_ones_is_kept(tmp_path):
    from pingpong_irl.fileio import write_json

    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    stale = tmp_path / f".out.json.partial-{dead.pid}"
    stale.write_text("half")
    live = tmp_path / f".out.json.partial-{os.getppid()}"  # the test runner's parent is running
    live.write_text("in progress")
    write_json({"a": 1}, tmp_path / "out.json")
    assert not stale.exists() and live.exists()
    assert json.loads((tmp_path / "out.json").read_text()) == {"a": 1}

"""The distribution: its declared dependencies are the ones the package imports, and an installed wheel works."""

from __future__ import annotations

import ast
import json
import os
import re
import shutil
import subprocess
import sys
import sysconfig
import tomllib
from importlib.metadata import packages_distributions
from pathlib import Path

import pytest

from pingpong_irl import read_metadata, read_strokes

REPO = Path(__file__).resolve().parents[1]
PACKAGE = REPO / "pingpong_irl"


def test_every_imported_third_party_module_is_declared_and_every_dependency_is_imported():
    project = tomllib.loads((REPO / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    declared = {_distribution(spec) for spec in project["dependencies"]}
    test_extra = {_distribution(spec) for spec in project["optional-dependencies"]["test"]}
    optional = {_distribution(spec) for extra, specs in project["optional-dependencies"].items() if extra != "test"
                for spec in specs}  # imported only where the extra's feature is asked for (pingpong_irl.parallel)
    owners = {module: {_normalise(d) for d in dists} for module, dists in packages_distributions().items()}
    library, helpers = set(), set()  # what the library imports; what the test helpers (pingpong_irl.testing) add
    for path in PACKAGE.rglob("*.py"):
        found = {owner for module in _third_party_imports(path) for owner in owners.get(module, {module})}
        (helpers if "testing" in path.relative_to(PACKAGE).parts else library).update(found)
    assert library - declared - optional == set(), "imported but not declared in [project] dependencies"
    assert helpers - declared - test_extra == set(), "imported by pingpong_irl.testing but in neither list"
    assert declared - library == set(), "declared but never imported"


@pytest.mark.slow
def test_an_installed_wheel_runs_the_demo_and_simulates_from_an_empty_folder_with_the_source_removed(tmp_path):
    source = tmp_path / "source"  # a copy, so the build leaves nothing in the checkout
    shutil.copytree(REPO, source, ignore=shutil.ignore_patterns(".git", ".venv", "build", "dist", "*.egg-info",
                                                                "__pycache__", ".pytest_cache", ".hypothesis",
                                                                "demo-output", "out"))
    wheels = tmp_path / "wheels"
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(wheels), str(source)],
                   check=True, capture_output=True)
    venv = tmp_path / "venv"
    made = subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], capture_output=True, text=True)
    if made.returncode != 0:
        pytest.skip(f"cannot create a virtual environment here: {made.stderr.strip()[:200]}")
    python = venv / "bin" / "python"
    wheel = next(wheels.glob("pingpong_irl-*.whl"))
    subprocess.run([sys.executable, "-m", "pip", "--python", str(python), "install", "--no-deps", "-q", str(wheel)],
                   check=True, capture_output=True)
    shutil.rmtree(source)  # the wheel alone: nothing of the source tree it was built from is left to read
    # The dependencies come from this environment (installing them again would take minutes): a path entry,
    # after the fresh environment's own site-packages, so that pingpong_irl is the installed wheel's.
    site = Path(subprocess.run([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                               check=True, capture_output=True, text=True).stdout.strip())
    (site / "_dependencies.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")

    empty = tmp_path / "empty"
    empty.mkdir()
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"} | {"PINGPONG_IRL_CACHE": str(tmp_path / "cache")}
    where = subprocess.run([str(python), "-c", "import pingpong_irl; print(pingpong_irl.__file__)"], cwd=empty,
                           env=env, check=True, capture_output=True, text=True).stdout.strip()
    assert Path(where).is_relative_to(site)
    run = subprocess.run([str(venv / "bin" / "pingpong-irl"), "simulate", "sample", "--out", "s.parquet",
                          "--jobs", "2", "--quiet"], cwd=empty, env=env, capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    assert sorted(p.name for p in empty.iterdir()) == ["s.parquet", "s.truth.json"]
    strokes = read_strokes(empty / "s.parquet")
    assert set(strokes["hitter"]) == {"expert", "novice", "opponent"}
    assert strokes.groupby(["match_id", "rally_id"]).ngroups == 50  # two matches of 25 rallies (sample.toml)
    assert read_metadata(empty / "s.parquet")["truth"]["scenario"]["name"] == "sample"

    # The main job, end to end (simulate, infer with every method and horizon, compare horizons, classify,
    # cluster, write the report), in its quick form on a small scenario so that the test stays short; the
    # scenario file lies outside the empty folder the command runs in.
    scenario = tmp_path / "small.toml"
    scenario.write_text(SMALL_DEMO)
    demo = subprocess.run([str(venv / "bin" / "pingpong-irl"), "demo", "--scenario", str(scenario), "--quick",
                           "--out", "demo", "--quiet"], cwd=empty, env=env, capture_output=True, text=True)
    assert demo.returncode == 0, demo.stderr
    written = {p.name for p in (empty / "demo").iterdir()}
    assert {"index.html", "strokes.parquet", "summary.json", "summary.txt", "figures"} <= written, written
    summary = json.loads((empty / "demo" / "summary.json").read_text(encoding="utf-8"))
    assert {"simulation", "rewards", "horizons", "classify", "cluster"} <= set(summary), sorted(summary)
    assert "How far ahead players plan" in (empty / "demo" / "index.html").read_text(encoding="utf-8")


SMALL_DEMO = "[simulation]\nseed = 2\n" + "".join(
    f'[[players]]\nid = "{name}"\nhorizon = {h}\nrationality = {beta}\nweights = {{ {w}, won = 3.0, lost = -3.0 }}\n'
    for name, h, beta, w in [("opponent", 1, 5.0, "opp_distance = 0.5"), ("expert_1", 2, 8.0, "cell_long_bh = 1.0"),
                             ("expert_2", 2, 8.0, "cell_long_bh = 0.8"), ("naive_1", 1, 2.0, "cell_mid_mid = 0.5"),
                             ("naive_2", 1, 2.0, "edge_side = 0.5")]) + "".join(
    f'[[matches]]\nplayers = ["{name}", "opponent"]\nrallies = 30\n'
    for name in ("expert_1", "expert_2", "naive_1", "naive_2"))
"""The smallest study the demo runs: two experts and two naive players against one opponent."""


def _third_party_imports(path: Path) -> set[str]:
    """Give the top-level names of the modules a source file imports from outside the standard library."""
    names = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            names |= {alias.name.split(".")[0] for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0:
            names.add(node.module.split(".")[0])
    return {n for n in names if n not in sys.stdlib_module_names and n != "pingpong_irl"}


def _distribution(spec: str) -> str:
    """Give the normalised distribution name of a requirement such as ``scikit-learn>=1.4``."""
    return _normalise(re.match(r"[A-Za-z0-9._-]+", spec).group(0))


def _normalise(name: str) -> str:
    return re.sub(r"[-_.]+", "-", name).lower()

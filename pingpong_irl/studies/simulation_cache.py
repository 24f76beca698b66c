"""A simulation kept on disk, so that a rerun of the same scenario and seed does not play it again.

The key is a hash of the scenario (as validated), the seed and the simulator's own source (every
module of :mod:`pingpong_irl.sim` and :mod:`pingpong_irl.ballistics`), so any change to
what would be simulated plays it afresh. The entry is a stroke table (Parquet) and its
truth (JSON), written atomically and validated on reading; a damaged entry is played
again and replaced. The cache folder is ``$PINGPONG_IRL_CACHE`` (default
``~/.cache/pingpong-irl``), shared with the launch table.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

from ..errors import PingPongIRLError
from ..sim import find_scenario, simulate
from ..sim.run import SimulationResult
from ..sim.scenario import Scenario
from ..strokes import read_strokes, write_strokes

CACHE_VERSION = 1
"""Layout of a cache entry (part of the key)."""


def cache_folder() -> Path:
    """Give the folder of the package's disk cache."""
    return Path(os.environ.get("PINGPONG_IRL_CACHE") or Path.home() / ".cache" / "pingpong-irl")


def cached_simulation(scenario: str | os.PathLike | Scenario, *, seed: int | None = None,
                      n_jobs: int = 1) -> tuple[SimulationResult, str]:
    """Give the simulation of ``scenario`` (a file, a built-in name or a parsed scenario) and its label, cached."""
    if isinstance(scenario, Scenario):
        played, label = scenario, f"{scenario.name}.toml"
    else:
        played = find_scenario(scenario)
        label = Path(scenario).name if Path(scenario).is_file() else f"{played.name}.toml"
    key = _key(json.dumps(played.to_dict(), sort_keys=True, default=str).encode(), seed)
    entry = cache_folder() / "simulations" / key
    strokes_file, truth_file = entry / "strokes.parquet", entry / "truth.json"
    if strokes_file.is_file() and truth_file.is_file():
        try:
            strokes = read_strokes(strokes_file)
            truth = json.loads(truth_file.read_text(encoding="utf-8"))
            if isinstance(truth, dict) and "players" in truth:
                return SimulationResult(strokes, truth), label
        except (PingPongIRLError, ValueError, OSError):
            pass  # a damaged entry: play it again below
    result = simulate(played, seed=seed, n_jobs=n_jobs)
    try:
        entry.mkdir(parents=True, exist_ok=True)
        write_strokes(result.strokes, strokes_file, force=True)
        tmp = truth_file.with_name(f".{truth_file.name}.{os.getpid()}.tmp")
        tmp.write_text(json.dumps(result.truth), encoding="utf-8")
        os.replace(tmp, truth_file)
    except OSError:
        pass  # no cache where it cannot be written: the run itself does not need it
    return result, label


def _key(scenario: bytes, seed: int | None) -> str:
    """Give the entry's name: a hash of the scenario, the seed and the simulator's source."""
    digest = hashlib.sha256()
    digest.update(f"v{CACHE_VERSION} seed={seed}\n".encode())
    digest.update(scenario)
    root = Path(__file__).resolve().parents[1]
    for part in ("sim", "ballistics"):
        for module in sorted((root / part).glob("*.py")):
            digest.update(module.name.encode())
            digest.update(module.read_bytes())
    for module in ("table.py", "strokes.py", "features.py"):
        digest.update((root / module).read_bytes())
    return digest.hexdigest()[:24]

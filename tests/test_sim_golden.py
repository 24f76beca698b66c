"""Every shipped scenario simulates to its recorded strokes for its seed: a change of the output is a choice.

Each scenario of ``simulator/`` is played with two rallies per match (its seed as written),
serially and on two processes; the stroke table's content hash must equal the one recorded in
``tests/golden_simulations.json``. When the simulator changes on purpose, say so where the
change is documented and record the new hashes with ``python tests/test_sim_golden.py``.
"""

from __future__ import annotations

import json
import sys
import tomllib
from pathlib import Path

import pandas as pd
import pytest

from pingpong_irl.sim import parse_scenario, simulate

REPO = Path(__file__).resolve().parents[1]
GOLDEN = Path(__file__).with_name("golden_simulations.json")
SCENARIOS = sorted(p.stem for p in (REPO / "simulator").glob("*.toml"))
RALLIES = 2


def content_hash(name: str, n_jobs: int = 1) -> str:
    """Give the hash of the strokes of scenario ``name`` played with RALLIES rallies per match."""
    data = tomllib.loads((REPO / "simulator" / f"{name}.toml").read_text(encoding="utf-8"))
    for match in data.get("matches", []):
        match["rallies"] = RALLIES
    strokes = simulate(parse_scenario(data, name=name), n_jobs=n_jobs).strokes
    return f"{int(pd.util.hash_pandas_object(strokes, index=False).sum()) % 2**64:016x}"


@pytest.mark.slow
@pytest.mark.parametrize("name", SCENARIOS)
def test_each_shipped_scenario_gives_its_recorded_strokes_serial_or_parallel(name):
    golden = json.loads(GOLDEN.read_text(encoding="utf-8"))
    assert name in golden, f"no recorded hash for simulator/{name}.toml: run python tests/test_sim_golden.py"
    assert content_hash(name, n_jobs=1) == golden[name]
    assert content_hash(name, n_jobs=2) == golden[name]


if __name__ == "__main__":
    GOLDEN.write_text(json.dumps({name: content_hash(name) for name in SCENARIOS}, indent=1) + "\n",
                      encoding="utf-8")
    print(f"recorded {GOLDEN}", file=sys.stderr)

"""Running a scenario: every match's rallies, reproducibly, in parallel processes.

Each rally draws from its own random stream, seeded by (scenario seed, match, rally), so
the output is the same whether rallies run in one process or several. Servers change
every two rallies and the players change ends every ten, so strokes come from both ends.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from joblib import delayed

from .._version import __version__
from ..features import FEATURE_NAMES
from ..parallel import active_cluster, runner
from ..strokes import validate_strokes
from .deciding import play_together
from .physics import PhysicsSettings
from .rally import rally_game
from .scenario import Scenario

RALLY_GAP = 30.0
"""Seconds between the starts of consecutive rallies on a match clock."""
CHUNK = 50
"""Rallies per parallel task, played side by side (their shots are decided together)."""
SERIAL_CHUNK = 200
"""Rallies a single process plays side by side: larger groups of decisions, less numpy per shot."""


@dataclass(frozen=True)
class SimulationResult:
    """What a simulation produced: the stroke table, the ground truth, and optionally ball tracks."""

    strokes: pd.DataFrame
    truth: dict[str, Any]
    tracks: pd.DataFrame | None = None

    def summary(self) -> dict[str, Any]:
        """Give counts and per-player figures of the simulated play (for people and JSON)."""
        return simulation_summary(self.strokes)


def simulation_summary(strokes: pd.DataFrame) -> dict[str, Any]:
    """Give rally counts, outcome shares and per-player speed, error and win figures of a stroke table."""
    rallies = strokes.groupby(["match_id", "rally_id"], observed=True)
    speed = np.sqrt(strokes["vx"] ** 2 + strokes["vy"] ** 2 + strokes["vz"] ** 2)
    players = {}
    firsts = rallies.head(1)
    for player, own in strokes.assign(speed=speed).groupby("hitter", observed=True):
        played = firsts[(firsts["hitter"] == player) | (firsts["receiver"] == player)]
        players[str(player)] = {
            "strokes": int(len(own)),
            "mean_speed": float(own["speed"].mean()),
            "share_above_20_m_s": float((own["speed"] > 20).mean()),
            "error_rate": float(own["outcome"].isin(["net", "out"]).mean()),
            "winner_rate": float((own["outcome"] == "winner").mean()),
            "rallies_won": float((played["rally_winner"] == player).mean()) if len(played) else None,
        }
    return {
        "strokes": int(len(strokes)),
        "rallies": int(rallies.ngroups),
        "mean_rally_length": float(len(strokes) / max(rallies.ngroups, 1)),
        "outcomes": {k: int(v) for k, v in strokes["outcome"].value_counts().items()},
        "players": players,
    }


def truth_path(strokes_path) -> Path:
    """Give the ground-truth sidecar's path for a stroke table path: ``name.truth.json``."""
    path = Path(strokes_path)
    return path.with_name(f"{path.stem}.truth.json")


def simulate(scenario: Scenario, *, seed: int | None = None, n_jobs: int = 1, tracks: bool = False,
             progress: bool = False) -> SimulationResult:
    """Play every rally of ``scenario`` and give the strokes, the truth and (optionally) tracks.

    ``seed`` overrides the scenario's seed; ``n_jobs`` processes play rallies in parallel
    (the output does not depend on it); ``tracks`` records the ball at every physics step.
    """
    scenario = scenario.with_seed(seed)
    size = SERIAL_CHUNK if n_jobs == 1 and active_cluster() is None else CHUNK  # the output does not depend on it
    tasks = [(m, start, min(start + size, match.rallies))
             for m, match in enumerate(scenario.matches) for start in range(0, match.rallies, size)]
    results = runner(n_jobs, return_as="generator")(delayed(_play_chunk)(scenario, m, first, last, tracks)
                                                    for m, first, last in tasks)
    if progress:
        from tqdm import tqdm

        total = sum(match.rallies for match in scenario.matches)
        bar = tqdm(total=total, unit="rally", desc="simulating")
    rows: list[dict] = []
    track_parts: list[pd.DataFrame] = []
    for (_, first, last), (chunk_rows, chunk_tracks) in zip(tasks, results, strict=True):
        rows.extend(chunk_rows)
        track_parts.extend(chunk_tracks)
        if progress:
            bar.update(last - first)
    if progress:
        bar.close()
    frame = pd.DataFrame(rows)
    frame["source"] = "simulator"
    strokes = validate_strokes(frame, f"simulation of {scenario.name}")
    track_table = pd.concat(track_parts, ignore_index=True) if tracks and track_parts else None
    return SimulationResult(strokes, ground_truth(scenario), track_table)


def ground_truth(scenario: Scenario) -> dict[str, Any]:
    """Give what the simulation knows that the data do not show: profiles, settings, features."""
    return {
        "generator": f"pingpong-irl {__version__}",
        "scenario": scenario.to_dict(),
        "players": {pid: p.to_dict() for pid, p in scenario.players.items()},
        "features": list(FEATURE_NAMES),
        "weights_units": "raw feature units (DESIGN §4); missing features weigh 0",
        "objective": "softmax(rationality · E[J_H]) over candidate shots; J_H the average of w·f over "
                     "the player's own next H shots (DESIGN §4)",
    }


def _play_chunk(scenario: Scenario, match_index: int, first: int, last: int, record: bool
                ) -> tuple[list[dict], list[pd.DataFrame]]:
    """Play rallies first … last−1 of one match (a parallel task), side by side, their shots decided together."""
    match = scenario.matches[match_index]
    settings = scenario.settings
    physics = PhysicsSettings(dt=settings.dt)
    a, b = (scenario.players[pid] for pid in match.players)
    match_id = f"m{match_index:02d}_{a.id}_vs_{b.id}"
    games = []
    for rally in range(first, last):
        rng = np.random.default_rng(np.random.SeedSequence([settings.seed, match_index, rally]))
        a_end = -1.0 if (rally // 10) % 2 == 0 else 1.0
        a_serves = (rally // 2) % 2 == 0
        server, receiver = (a, b) if a_serves else (b, a)
        server_end = a_end if a_serves else -a_end
        games.append(rally_game(server, receiver, server_end, rng, start_time=rally * RALLY_GAP,
                                n_candidates=settings.n_candidates, max_strokes=settings.max_strokes,
                                physics=physics, record=record))
    rows: list[dict] = []
    tracks: list[pd.DataFrame] = []
    for rally, result in zip(range(first, last), play_together(games, settings.n_lookahead), strict=True):
        rally_id = f"r{rally:05d}"
        for row in result.rows:
            rows.append({"match_id": match_id, "rally_id": rally_id, **row})
        if record and result.track is not None:
            t, x, y, z = result.track.T
            tracks.append(pd.DataFrame({"match_id": match_id, "rally_id": rally_id,
                                        "Timestamp": t, "X": -y, "Y": x, "Z": z}))
    return rows, tracks

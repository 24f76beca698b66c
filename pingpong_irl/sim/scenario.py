"""Simulator scenarios: TOML files that say who plays whom, how often, and with what truth.

The shape (docs/design.md §7)::

    [simulation]
    seed = 7
    dt = 0.0005

    [[players]]
    id = "expert_1"
    horizon = 3
    weights = { cell_long_bh = 1.0, won = 3.0, lost = -3.0 }

    [[matches]]
    players = ["expert_1", "opponent"]
    rallies = 200

Every error is one sentence naming the file, the table and the field.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from .. import scenarios
from ..errors import ScenarioError
from ..scenarios import names as builtin_scenarios
from .profiles import PROFILE_FIELDS, PlayerProfile


@dataclass(frozen=True)
class SimulationSettings:
    """Settings of a whole run."""

    seed: int = 0
    dt: float = 0.0005
    """Physics step near the table and net [s] (docs/design.md §7: at most 1/2000 s)."""
    n_candidates: int = 32
    """Candidate shots a player scores for the shot it plays."""
    n_lookahead: tuple[int, ...] = (6, 4, 3, 3)
    """Candidates per later own shot when planning ahead (2nd, 3rd, … shot)."""
    max_strokes: int = 120
    """A rally still going after this many strokes ends with the last ball played out."""

    def __post_init__(self) -> None:
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ScenarioError(f"[simulation]: field 'seed' expected a non-negative whole number, got {self.seed!r}.")
        if not isinstance(self.dt, (int, float)) or not (0 < self.dt <= 0.0005):
            raise ScenarioError(f"[simulation]: field 'dt' expected a step in (0, 0.0005] s, got {self.dt!r}.")
        if not isinstance(self.n_candidates, int) or not 2 <= self.n_candidates <= 1024:
            raise ScenarioError(f"[simulation]: field 'n_candidates' expected 2 to 1024, got {self.n_candidates!r}.")
        lookahead = tuple(self.n_lookahead)
        if not lookahead or any(not isinstance(k, int) or k < 1 for k in lookahead):
            raise ScenarioError(f"[simulation]: field 'n_lookahead' expected a list of positive whole numbers, "
                                f"got {self.n_lookahead!r}.")
        object.__setattr__(self, "n_lookahead", lookahead)
        if not isinstance(self.max_strokes, int) or self.max_strokes < 2:
            raise ScenarioError(f"[simulation]: field 'max_strokes' expected at least 2, got {self.max_strokes!r}.")


@dataclass(frozen=True)
class Match:
    """Two players and how many rallies they play (the first player serves first)."""

    players: tuple[str, str]
    rallies: int


@dataclass(frozen=True)
class Scenario:
    """A validated scenario: settings, player profiles by id, matches."""

    settings: SimulationSettings
    players: dict[str, PlayerProfile]
    matches: tuple[Match, ...]
    name: str = "scenario"
    meta: dict[str, Any] = field(default_factory=dict)

    def with_seed(self, seed: int | None) -> Scenario:
        """Give the same scenario with another seed (unchanged for None)."""
        return self if seed is None else replace(self, settings=replace(self.settings, seed=seed))

    def to_dict(self) -> dict[str, Any]:
        """Give the scenario as plain data (stored beside the simulated strokes)."""
        return {
            "name": self.name,
            "simulation": {"seed": self.settings.seed, "dt": self.settings.dt,
                           "n_candidates": self.settings.n_candidates,
                           "n_lookahead": list(self.settings.n_lookahead),
                           "max_strokes": self.settings.max_strokes},
            "players": [p.to_dict() for p in self.players.values()],
            "matches": [{"players": list(m.players), "rallies": m.rallies} for m in self.matches],
            **({"meta": self.meta} if self.meta else {}),
        }


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario TOML file."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ScenarioError(f"{path}: no such file; expected a scenario TOML file.") from None
    except UnicodeDecodeError:
        raise ScenarioError(f"{path}: is not UTF-8 text; expected a scenario TOML file.") from None
    return _from_toml(text, str(path), path.stem)


def builtin_scenario(name: str) -> Scenario:
    """Read and validate the built-in scenario ``name`` (``paper``, ``styles``, …; see :func:`builtin_scenarios`)."""
    names = builtin_scenarios()
    if name not in names:
        raise ScenarioError(f"built-in scenario {name!r}: unknown; expected one of {', '.join(names)}.")
    return _from_toml(scenarios.read_text(name), f"built-in scenario {name!r}", name)


def find_scenario(spec: str | Path) -> Scenario:
    """Read the scenario file ``spec`` or, when no such file exists, the built-in scenario of that name."""
    path = Path(spec)
    if path.exists():
        return load_scenario(path)
    if str(spec) in builtin_scenarios():
        return builtin_scenario(str(spec))
    raise ScenarioError(f"{path}: no such file and no built-in scenario of that name; expected a scenario "
                        f"TOML file or one of {', '.join(builtin_scenarios())}.")


def parse_scenario(data: dict[str, Any], source: str = "scenario", name: str = "scenario") -> Scenario:
    """Validate scenario data (as TOML gives it) and build the :class:`Scenario`."""
    try:
        return _parse(data, name)
    except ScenarioError as exc:
        raise ScenarioError(f"{source}: {exc}") from None


def _from_toml(text: str, source: str, name: str) -> Scenario:
    """Parse and validate a scenario's TOML text; ``source`` names it in messages."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{source}: is not valid TOML ({exc}).") from None
    return parse_scenario(data, source=source, name=name)


def _parse(data: dict[str, Any], name: str) -> Scenario:
    _only(data, {"simulation", "players", "matches", "meta"}, "the top level")
    simulation = data.get("simulation", {})
    if not isinstance(simulation, dict):
        raise ScenarioError("[simulation] expected a table.")
    _only(simulation, set(SimulationSettings.__dataclass_fields__), "[simulation]")
    settings = SimulationSettings(**simulation)

    players_data = data.get("players")
    if not isinstance(players_data, list) or not players_data:
        raise ScenarioError("[[players]] expected at least one player table.")
    players: dict[str, PlayerProfile] = {}
    for number, entry in enumerate(players_data, start=1):
        if not isinstance(entry, dict):
            raise ScenarioError(f"[[players]] entry {number} expected a table.")
        _only(entry, set(PROFILE_FIELDS), f"[[players]] entry {number}")
        if "id" not in entry:
            raise ScenarioError(f"[[players]] entry {number}: missing field 'id'.")
        profile = PlayerProfile(**entry)
        if profile.id in players:
            raise ScenarioError(f"[[players]] entry {number}: id {profile.id!r} is used twice.")
        players[profile.id] = profile

    matches_data = data.get("matches")
    if not isinstance(matches_data, list) or not matches_data:
        raise ScenarioError("[[matches]] expected at least one match table.")
    matches = []
    for number, entry in enumerate(matches_data, start=1):
        where = f"[[matches]] entry {number}"
        if not isinstance(entry, dict):
            raise ScenarioError(f"{where} expected a table.")
        _only(entry, {"players", "rallies"}, where)
        pair = entry.get("players")
        if not isinstance(pair, list) or len(pair) != 2 or pair[0] == pair[1]:
            raise ScenarioError(f"{where}: field 'players' expected two different player ids, got {pair!r}.")
        for player in pair:
            if player not in players:
                raise ScenarioError(f"{where}: field 'players' names unknown player {player!r}.")
        rallies = entry.get("rallies")
        if isinstance(rallies, bool) or not isinstance(rallies, int) or rallies < 1:
            raise ScenarioError(f"{where}: field 'rallies' expected a positive whole number, got {rallies!r}.")
        matches.append(Match((pair[0], pair[1]), rallies))
    meta = data.get("meta", {})
    if not isinstance(meta, dict):
        raise ScenarioError("[meta] expected a table.")
    return Scenario(settings, players, tuple(matches), name=name, meta=meta)


def _only(table: dict[str, Any], allowed: set[str], where: str) -> None:
    """Raise on the first key of ``table`` that is not ``allowed``."""
    for key in table:
        if key not in allowed:
            raise ScenarioError(f"{where}: unknown field {key!r}; expected one of {', '.join(sorted(allowed))}.")

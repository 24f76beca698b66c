"""The rally simulator: pymunk physics, players who plan 1–3 shots ahead, scenarios.

It is the source of ground truth: every simulated player's reward weights and horizon
are known, so the IRL methods can be checked against them.
"""

from .contacts import build_space
from .physics import BallState, Contact, Flight, PhysicsSettings, fly
from .profiles import PlayerProfile
from .run import SimulationResult, ground_truth, simulate, simulation_summary, truth_path
from .scenario import (
                       Match,
                       Scenario,
                       SimulationSettings,
                       builtin_scenario,
                       builtin_scenarios,
                       find_scenario,
                       load_scenario,
                       parse_scenario,
)

__all__ = [
    "BallState", "Contact", "Flight", "PhysicsSettings", "fly", "build_space",
    "PlayerProfile", "Scenario", "SimulationSettings", "Match", "load_scenario", "parse_scenario",
    "builtin_scenario", "builtin_scenarios", "find_scenario",
    "simulate", "SimulationResult", "simulation_summary", "ground_truth", "truth_path",
]

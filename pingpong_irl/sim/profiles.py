"""Player profiles: what a simulated player wants (its reward) and what it can do.

A profile is the ground truth the IRL methods are checked against: reward weights over
the documented features (raw units), planning horizon, rationality, execution noise and
footwork. Profiles validate themselves; every error names the player and the field.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from ..errors import ScenarioError
from ..features import FEATURE_NAMES


@dataclass(frozen=True)
class PlayerProfile:
    """One simulated player; every number in SI units."""

    id: str
    handedness: str = "right"
    weights: Mapping[str, float] = field(default_factory=dict)
    """Reward weights over documented features, raw units; missing features weigh 0."""
    horizon: int = 1
    """Own shots planned: 1 is greedy, 3 plans two of its own shots ahead."""
    rationality: float = 4.0
    """β of the Boltzmann choice among candidate shots (0: uniformly random)."""
    execution_noise: float = 0.06
    """Std [m] of the bounce-target error of a slow, comfortable shot; grows with speed and difficulty."""
    speed_noise: float = 0.04
    """Relative std of the executed ball speed."""
    reaction_time: float = 0.16
    """Delay [s] between the opponent's hit and the start of the move toward the ball."""
    max_lateral_speed: float = 3.0
    """Top lateral running speed [m/s]."""
    max_lateral_acceleration: float = 12.0
    """Lateral acceleration [m/s²]."""
    reach: float = 0.85
    """Lateral reach of the racket from the body's centre [m]."""
    min_speed: float = 4.0
    """Slowest shot the player considers [m/s]."""
    max_speed: float = 22.0
    """Fastest shot the player considers [m/s]."""
    topspin_per_speed: float = 6.0
    """Topspin [rad/s] per m/s of ball speed in the player's strokes (its style)."""
    depth: float = 0.6
    """How far behind its end line the player stands [m]."""
    home_y: float = 0.0
    """Lateral home position [m] in the player's own frame (its right-hand side is +)."""

    def __post_init__(self) -> None:
        who = f"player {self.id!r}"
        if not isinstance(self.id, str) or not self.id.strip():
            raise ScenarioError(f"players: expected a non-empty string id, got {self.id!r}.")
        if self.handedness not in ("right", "left"):
            raise ScenarioError(f"{who}: field 'handedness' expected 'right' or 'left', got {self.handedness!r}.")
        if not isinstance(self.weights, Mapping):
            raise ScenarioError(f"{who}: field 'weights' expected a table of feature = weight.")
        for name, value in self.weights.items():
            if name not in FEATURE_NAMES:
                raise ScenarioError(f"{who}: field 'weights' names unknown feature {name!r}; expected one of "
                                    f"{', '.join(FEATURE_NAMES)}.")
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ScenarioError(f"{who}: weight of {name!r} expected a finite number, got {value!r}.")
        object.__setattr__(self, "weights", {k: float(v) for k, v in self.weights.items()})
        if isinstance(self.horizon, bool) or not isinstance(self.horizon, int) or not 1 <= self.horizon <= 5:
            raise ScenarioError(f"{who}: field 'horizon' expected a whole number from 1 to 5, got {self.horizon!r}.")
        for name in ("rationality", "execution_noise", "speed_noise", "reaction_time", "topspin_per_speed",
                     "depth"):
            _check_number(who, name, getattr(self, name), minimum=0.0)
        for name in ("max_lateral_speed", "max_lateral_acceleration", "reach", "min_speed", "max_speed"):
            _check_number(who, name, getattr(self, name), minimum=0.0, strict=True)
        _check_number(who, "home_y", self.home_y)
        if self.min_speed >= self.max_speed:
            raise ScenarioError(f"{who}: field 'min_speed' expected less than max_speed ({self.max_speed}), "
                                f"got {self.min_speed}.")
        if self.max_speed > 40.0:
            raise ScenarioError(f"{who}: field 'max_speed' expected at most 40 m/s, got {self.max_speed}.")

    @property
    def forehand(self) -> float:
        """+1 for a right-hander (forehand at +y in the frame of the player receiving), −1 for a left-hander."""
        return 1.0 if self.handedness == "right" else -1.0

    def weight_vector(self, names=FEATURE_NAMES) -> np.ndarray:
        """Give the weights as an array over ``names`` (0 for features the profile does not weigh)."""
        return np.array([self.weights.get(name, 0.0) for name in names])

    def to_dict(self) -> dict[str, Any]:
        """Give the profile as plain data (the ground-truth sidecar)."""
        data = asdict(self)
        data["weights"] = dict(self.weights)
        return data


PROFILE_FIELDS = tuple(PlayerProfile.__dataclass_fields__)


def _check_number(who: str, name: str, value: Any, minimum: float | None = None, strict: bool = False) -> None:
    """Raise unless ``value`` is a finite number above ``minimum`` (or at it unless ``strict``)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ScenarioError(f"{who}: field {name!r} expected a finite number, got {value!r}.")
    if minimum is not None and (value < minimum or (strict and value == minimum)):
        relation = "greater than" if strict else "at least"
        raise ScenarioError(f"{who}: field {name!r} expected {relation} {minimum:g}, got {value!r}.")

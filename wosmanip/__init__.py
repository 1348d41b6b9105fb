"""wosmanip: walk-on-spheres path planning for robot manipulators."""

from .domains import BallDomain, Box, CompiledDistance, Domain, PlanarEnvironment, SlabDomain
from .errors import InvalidInputError, WosmanipError, WosmanipWarning
from .pde import GoalBall, PointSource
from .walk import Estimate, WalkOutcome, WalkSettings, WalkStats, estimate, safe_radius

__version__ = "0.1.0"

__all__ = [
    "BallDomain",
    "Box",
    "CompiledDistance",
    "Domain",
    "Estimate",
    "GoalBall",
    "InvalidInputError",
    "PlanarEnvironment",
    "PointSource",
    "SlabDomain",
    "WalkOutcome",
    "WalkSettings",
    "WalkStats",
    "WosmanipError",
    "WosmanipWarning",
    "estimate",
    "safe_radius",
]

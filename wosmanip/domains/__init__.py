"""Domains: certified lower bounds on the distance to the obstacles.

``LipschitzDomain`` and ``SphereCoverDomain`` are imported lazily: they need Pinocchio and Coal,
and the walk engine must not.
"""

from __future__ import annotations

from typing import Any

from ..box import Box
from .analytic import BallDomain, PlanarEnvironment, SlabDomain
from .base import CompiledDistance, Domain, batched, distance_function
from .ik_points import IKPointsDomain, rr_collision_curve

__all__ = [
    "BallDomain",
    "Box",
    "CompiledDistance",
    "Domain",
    "IKPointsDomain",
    "LipschitzDomain",
    "PlanarEnvironment",
    "SlabDomain",
    "SphereCoverDomain",
    "batched",
    "distance_function",
    "rr_collision_curve",
]


def __getattr__(name: str) -> Any:
    if name == "LipschitzDomain":
        from .lipschitz import LipschitzDomain

        return LipschitzDomain
    if name == "SphereCoverDomain":
        from .spheres import SphereCoverDomain

        return SphereCoverDomain
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

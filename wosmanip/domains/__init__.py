"""Domains: certified lower bounds on the distance to the obstacles."""

from .analytic import BallDomain, PlanarEnvironment, SlabDomain
from .base import CompiledDistance, Domain, batched
from .box import Box

__all__ = ["BallDomain", "Box", "CompiledDistance", "Domain", "PlanarEnvironment", "SlabDomain",
           "batched"]  # fmt: skip

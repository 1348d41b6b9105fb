"""The walk engine: settings, outcomes and mergeable statistics, the prepared ``Walker`` and its
backends, and the one-shot ``estimate``."""

from .backends import BACKENDS, WalkBackend
from .engine import Estimate, estimate, safe_radius
from .settings import MAX_WALKS, WalkSettings
from .stats import WalkBatch, WalkOutcome, WalkStats
from .walker import Walker

__all__ = [
    "BACKENDS",
    "MAX_WALKS",
    "Estimate",
    "WalkBackend",
    "WalkBatch",
    "WalkOutcome",
    "WalkSettings",
    "WalkStats",
    "Walker",
    "estimate",
    "safe_radius",
]

"""The walk engine: settings, outcomes and mergeable statistics, and the estimator."""

from .engine import Estimate, estimate, safe_radius
from .settings import MAX_WALKS, WalkSettings
from .stats import WalkBatch, WalkOutcome, WalkStats

__all__ = [
    "MAX_WALKS",
    "Estimate",
    "WalkBatch",
    "WalkOutcome",
    "WalkSettings",
    "WalkStats",
    "estimate",
    "safe_radius",
]

"""Sampling-based baselines run side by side with the WoS planner on the same collision model.

``rrt_connect`` wraps OMPL's RRT-Connect (OMPL's official Python bindings, the ``ompl`` package
on PyPI, 2.x). OMPL is imported lazily: this package and ``edge_min_clearance`` work without it,
and ``rrt_connect`` raises ``ImportError`` with the install command when it is missing.
"""

from .rrt_connect import (
    BaselineResult,
    BaselineStatus,
    DenseCheck,
    edge_min_clearance,
    ompl_version,
    rrt_connect,
)

__all__ = [
    "BaselineResult",
    "BaselineStatus",
    "DenseCheck",
    "edge_min_clearance",
    "ompl_version",
    "rrt_connect",
]

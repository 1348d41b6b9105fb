"""Trajectories along certified paths: time laws (``timing``), MoveIt YAML and CSV (``export``).

``time_result(result, robot)`` adds a ``Trajectory`` to a plan: the same piecewise-linear path
with a time law within the joint velocity and acceleration limits.
"""

from .core import Trajectory

__all__ = [
    "DEFAULT_ACCELERATION_LIMITS",
    "TIMING_METHODS",
    "TimingSettings",
    "Trajectory",
    "joint_limits",
    "read_moveit_yaml",
    "time_result",
    "time_waypoints",
    "trapezoid_duration",
    "write_csv",
    "write_moveit_yaml",
]

_LAZY = {
    "DEFAULT_ACCELERATION_LIMITS": ".timing",
    "TIMING_METHODS": ".timing",
    "TimingSettings": ".timing",
    "joint_limits": ".timing",
    "time_result": ".timing",
    "time_waypoints": ".timing",
    "trapezoid_duration": ".timing",
    "read_moveit_yaml": ".export",
    "write_csv": ".export",
    "write_moveit_yaml": ".export",
}


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name], __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

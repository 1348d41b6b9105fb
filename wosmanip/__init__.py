"""wosmanip: walk-on-spheres path planning for robot manipulators (arXiv:2406.01713).

A navigation potential u solves the screened Poisson equation -Δu + c·u = f in the free
configuration space (u = 0 on obstacles; a point source or goal balls at the goal); u has no local
minima, so climbing ∇u reaches the goal. Walk-on-Spheres estimates u and ∇u at one configuration
with no grid, in any dimension.

The API, by layer (every name below is importable from ``wosmanip`` directly; the heavy modules
load on first use, so ``import wosmanip`` stays fast):

- **Estimating** u and ∇u: ``Walker`` (prepared once, then ``estimate`` at many points),
  ``estimate`` (one point), ``WalkSettings``, ``Estimate``, ``WalkStats``, ``WalkOutcome``,
  ``safe_radius``; goal models ``PointSource`` and ``GoalBall`` (``GoalModel``, their base);
  domains ``Domain`` (the protocol: certified clearance lower bounds), ``Box`` (joint limits),
  ``BallDomain``, ``SlabDomain``, ``PlanarEnvironment`` (the paper's planar environment),
  ``CompiledDistance``.
- **Planning** in any domain: ``plan`` (gradient ascent, the paper's planner), ``plan_guided``
  (WoS ascent along a certified ball-tree guide, for goals behind obstacles),
  ``PlannerSettings``, ``TreeSettings``, ``PlanResult``, ``PlanStatus``, ``PlanMethod``.
- **Robots and scenes**: ``load_robot`` (URDF, or "rr", "panda", "xarm7"), ``load_scene``
  (our YAML or a MoveIt planning scene), ``load_motion_request`` (a MoveIt request),
  ``ExactDistance`` (exact Coal distances and clearances), ``RobotProblem`` and ``plan_robot``
  (plan for a robot in a scene, recording what ``verify`` and ``replay`` need), ``Planner``
  (prepared once for a robot in a scene: ``Planner(robot, scene).plan(start, goal)`` many
  times, and ``plan_many``), ``verify_path`` (the independent certified re-check).
- **Pose goals and motion**: ``PoseGoal`` (a frame's target pose, solved by IK into a goal
  set: ``plan_robot(..., goal_pose=...)``), ``GoalSetSettings``, ``IKSettings``; ``time_result``
  (a time law along the certified path within the joint limits), ``TimingSettings``,
  ``Trajectory`` (MoveIt YAML and CSV in ``wosmanip.trajectory.export``).
- **Held objects**: ``AttachedObject`` (``robot.attach(...)``: part of the robot for every
  distance and the certificate), ``pick_place`` (approach, carry, retreat) and ``ObjectPose``.
- **Errors**: ``WosmanipError`` (the base class), ``InvalidInputError``,
  ``TimeBudgetExceeded`` (a deadline passed inside an estimate), ``WosmanipWarning``.

A path is ``certified`` only when its distance backend is a proven lower bound
(``wosmanip.planning.DISTANCES``); the paper's IK points are approximate, their conservative
variant ("ik-conservative") is a proof.

The command line ``wosmanip`` (``wosmanip --help``) wraps the same calls.
"""

from __future__ import annotations

import importlib
from typing import Any

from .errors import InvalidInputError, TimeBudgetExceeded, WosmanipError, WosmanipWarning

__version__ = "0.7.9"

#: Public name -> module that defines it (imported on first access).
_LAZY = {
    "BallDomain": ".domains",
    "Box": ".box",
    "CompiledDistance": ".domains",
    "Domain": ".domains",
    "PlanarEnvironment": ".domains",
    "SlabDomain": ".domains",
    "GoalBall": ".goals",
    "GoalModel": ".goals",
    "PointSource": ".goals",
    "Estimate": ".walk",
    "WalkOutcome": ".walk",
    "WalkSettings": ".walk",
    "WalkStats": ".walk",
    "Walker": ".walk",
    "estimate": ".walk",
    "safe_radius": ".walk",
    "PlanMethod": ".planner",
    "PlanResult": ".planner",
    "PlanStatus": ".planner",
    "PlannerSettings": ".planner",
    "TreeSettings": ".planner",
    "plan": ".planner",
    "plan_guided": ".planner",
    "AttachedObject": ".robot",
    "ExactDistance": ".robot",
    "load_robot": ".robot",
    "load_motion_request": ".scene",
    "load_scene": ".scene",
    "RobotProblem": ".planning",
    "plan_robot": ".planning",
    "ObjectPose": ".planning.pick_place",
    "pick_place": ".planning.pick_place",
    "Planner": ".prepared",
    "PoseGoal": ".pose",
    "GoalSetSettings": ".goal_set",
    "IKSettings": ".robot.ik",
    "TimingSettings": ".trajectory.timing",
    "Trajectory": ".trajectory",
    "time_result": ".trajectory.timing",
    "verify_path": ".verify",
}

__all__ = [
    "AttachedObject",
    "BallDomain",
    "Box",
    "CompiledDistance",
    "Domain",
    "Estimate",
    "ExactDistance",
    "GoalBall",
    "GoalModel",
    "GoalSetSettings",
    "IKSettings",
    "InvalidInputError",
    "ObjectPose",
    "PlanMethod",
    "PlanResult",
    "PlanStatus",
    "PlanarEnvironment",
    "Planner",
    "PlannerSettings",
    "PointSource",
    "PoseGoal",
    "RobotProblem",
    "SlabDomain",
    "TimeBudgetExceeded",
    "TimingSettings",
    "Trajectory",
    "TreeSettings",
    "WalkOutcome",
    "WalkSettings",
    "WalkStats",
    "Walker",
    "WosmanipError",
    "WosmanipWarning",
    "estimate",
    "load_motion_request",
    "load_robot",
    "load_scene",
    "pick_place",
    "plan",
    "plan_guided",
    "plan_robot",
    "safe_radius",
    "time_result",
    "verify_path",
]


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'wosmanip' has no attribute {name!r}")
    value = getattr(importlib.import_module(module, __name__), name)
    globals()[name] = value  # later lookups skip this function
    return value


def __dir__() -> list[str]:
    return __all__

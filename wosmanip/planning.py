"""Planning for URDF robots: pick a C-space distance, build the goal model, plan, record context.

This is the layer the CLI calls: it turns names (robot, scene file, distance backend) into the
objects of the engine and planner, and stores what it used in the result's metadata so that
``replay`` and ``verify`` can rebuild the same robot and scene.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from .errors import InvalidInputError
from .pde import GoalBall, GoalModel, PointSource
from .planner import PlannerSettings, PlanResult, plan
from .walk import WalkSettings

if TYPE_CHECKING:
    from .domains.base import Domain
    from .robot.model import Robot
    from .scene.scene import Scene

__all__ = [
    "DISTANCES",
    "GOAL_MODELS",
    "RobotProblem",
    "default_distance",
    "make_domain",
    "plan_robot",
]

#: C-space distance backends: name -> what it is.
DISTANCES: dict[str, str] = {
    "ik": "RR arm and point obstacles only: distance to 200 IK points on the collision curve",
    "lipschitz": "exact Coal task distance divided by the global Lipschitz constant K",
    "spheres": "compiled conservative sphere cover with per-sphere Lipschitz bounds",
}

GOAL_MODELS = ("source", "ball")


def default_distance(robot: Robot) -> str:
    """The backend a robot plans with by default: IK points for the RR arm, spheres otherwise."""
    return "ik" if robot.name == "rr" else "spheres"


def make_domain(robot: Robot, scene: Scene, distance: str) -> Domain:
    """The C-space domain of ``robot`` among the obstacles of ``scene``.

    Args:
        robot: the robot.
        scene: its obstacles.
        distance: one of ``DISTANCES``.

    Raises:
        InvalidInputError: for an unknown backend, or "ik" on a robot other than the RR arm.
    """
    if distance == "ik":
        from .domains.ik_points import IKPointsDomain

        if robot.name != "rr":
            raise InvalidInputError(
                f"distance 'ik' exists for the RR arm only, not {robot.name!r}"
                "; use 'spheres' or 'lipschitz'",
                name="distance",
                value=distance,
            )
        return IKPointsDomain.from_robot(robot, scene)
    if distance == "lipschitz":
        from .domains.lipschitz import LipschitzDomain

        return LipschitzDomain(robot, scene)
    if distance == "spheres":
        from .domains.spheres import SphereCoverDomain

        return SphereCoverDomain(robot, scene)
    raise InvalidInputError(
        f"unknown distance {distance!r}; choose one of {sorted(DISTANCES)}",
        name="distance",
        value=distance,
    )


@dataclass(frozen=True)
class RobotProblem:
    """A planning problem for a robot: where it is, where it goes, and among what.

    Attributes:
        robot: the robot (planning joints define the configuration space).
        scene: the obstacles.
        scene_path: the scene file, recorded for replay and verification (None if built in code).
        start: start configuration, shape (n,), [rad].
        goals: goal configuration(s), shape (k, n), [rad].
    """

    robot: Robot
    scene: Scene
    scene_path: Path | None
    start: np.ndarray
    goals: np.ndarray

    def __post_init__(self) -> None:
        n = self.robot.dim
        start = np.asarray(self.start, dtype=float)
        goals = np.atleast_2d(np.asarray(self.goals, dtype=float))
        if start.shape != (n,):
            raise InvalidInputError(
                f"start has {start.size} joint values, robot {self.robot.name!r} plans {n} "
                f"(joints {list(self.robot.planning_joints)})",
                name="start",
                value=self.start,
            )
        if goals.shape[1] != n:
            raise InvalidInputError(
                f"goal has {goals.shape[1]} joint values, robot {self.robot.name!r} plans {n} "
                f"(joints {list(self.robot.planning_joints)})",
                name="goal",
                value=self.goals,
            )
        object.__setattr__(self, "start", start)
        object.__setattr__(self, "goals", goals)


def _goal_model(goals: np.ndarray, model: str, radius: float) -> GoalModel:
    if model == "source":
        if goals.shape[0] != 1:
            raise InvalidInputError(
                "a point source takes one goal; use goal model 'ball' for a "
                f"goal set ({goals.shape[0]} goals given)",
                name="goal_model",
                value=model,
            )
        return PointSource(goals[0])
    if model == "ball":
        return GoalBall(goals, radius)
    raise InvalidInputError(
        f"unknown goal model {model!r}; choose one of {list(GOAL_MODELS)}",
        name="goal_model",
        value=model,
    )


def plan_robot(
    problem: RobotProblem,
    *,
    distance: str | None = None,
    goal_model: str = "source",
    goal_radius: float = 0.1,
    reflecting: bool = False,
    walk: WalkSettings | None = None,
    planner: PlannerSettings | None = None,
    domain: Domain | None = None,
    metadata: dict[str, Any] | None = None,
) -> PlanResult:
    """Plan a path for ``problem`` and record the context needed to replay and verify it.

    Args:
        problem: robot, scene, start and goal(s).
        distance: C-space distance backend (``DISTANCES``); None picks ``default_distance``.
        goal_model: "source" (the paper's point source) or "ball" (goal ball(s) of
            ``goal_radius``, the model to use with importance sampling in high dimension).
        goal_radius: radius of the goal balls, [rad].
        reflecting: Neumann (reflecting) joint limits instead of absorbing ones.
        walk: walk settings.
        planner: planner settings.
        domain: a prebuilt domain (skips building one; ``distance`` is then only recorded).
        metadata: extra context to store.

    Returns:
        The plan; its metadata holds the robot, the scene file and the distance backend.
    """
    robot = problem.robot
    check_free(problem)
    distance = default_distance(robot) if distance is None else distance
    if distance not in DISTANCES:
        raise InvalidInputError(
            f"unknown distance {distance!r}; choose one of {sorted(DISTANCES)}",
            name="distance",
            value=distance,
        )
    domain = make_domain(robot, problem.scene, distance) if domain is None else domain
    goal = _goal_model(problem.goals, goal_model, goal_radius)
    meta = {
        "robot": robot.name if robot.name in _registry_names() else str(robot.urdf_path),
        "planning_joints": list(robot.planning_joints),
        "locked": dict(robot.locked),
        "scene": None if problem.scene_path is None else str(Path(problem.scene_path).resolve()),
        "distance": distance,
        "goal_model": goal_model,
    }
    meta.update(metadata or {})
    return plan(
        domain,
        problem.start,
        goal,
        walk=walk,
        planner=planner,
        box=robot.joint_box(reflecting=reflecting),
        metadata=meta,
    )


#: Task-space clearance below which a configuration counts as in collision, [m].
COLLISION_TOLERANCE = 1e-6


def check_free(problem: RobotProblem) -> None:
    """Reject a start or goal outside the joint limits or in collision, with the exact numbers.

    Raises:
        InvalidInputError: naming the configuration, the violated limits or the clearance [m] and
            the closest (link geometry, obstacle) pair by the exact Coal distance.
    """
    from .robot.distance import closest_pair

    robot = problem.robot
    named = [("start", problem.start)] + [
        (f"goal[{k}]" if len(problem.goals) > 1 else "goal", g) for k, g in enumerate(problem.goals)
    ]
    for name, q in named:
        bad = np.flatnonzero((q < robot.lower) | (q > robot.upper))
        if bad.size:
            j = int(bad[0])
            raise InvalidInputError(
                f"{name} joint {robot.planning_joints[j]!r} = {q[j]:.4f} is outside its limits "
                f"[{robot.lower[j]:.4f}, {robot.upper[j]:.4f}]",
                name=name,
                value=q,
            )
        d, link, obstacle = closest_pair(robot, problem.scene, q)
        if d <= COLLISION_TOLERANCE:
            raise InvalidInputError(
                f"{name} {np.round(q, 4).tolist()} is in collision: clearance {d:.4g} m between "
                f"{link!r} and obstacle {obstacle!r}",
                name=name,
                value=q,
            )


def _registry_names() -> list[str]:
    from .robot.model import available_robots

    return available_robots()


def configuration_vector(values: ArrayLike, name: str) -> np.ndarray:
    """A joint vector from user input, as floats; shape checks happen in ``RobotProblem``."""
    try:
        return np.asarray(values, dtype=float).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(
            f"{name} must be numbers, got {values!r}", name=name, value=values
        ) from exc

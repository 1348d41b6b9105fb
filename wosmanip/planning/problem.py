"""A planning problem for a robot in a scene (``RobotProblem``, from arguments or a MoveIt
request) and its validity check (``check_free``), with the tolerances both apply."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from ..errors import InvalidInputError
from ..pose import PoseGoal
from ..robot.distance import COLLISION_TOLERANCE

if TYPE_CHECKING:
    from ..robot.distance import ExactDistance
    from ..robot.model import Robot
    from ..scene.request import MotionRequest
    from ..scene.scene import Scene


#: How far past a joint limit a request's joint value may lie and be moved onto it [rad, or m for
#: a prismatic joint]. URDF limits are often written to 5 decimals (the MBM Fetch's roll joints:
#: ±3.14159 for ±π), and requests made from the exact value fall just outside: 19 of the 70
#: Fetch problems of the shared subset, by at most 2.7e-6 rad.
LIMIT_TOLERANCE = 1e-5


@dataclass(frozen=True)
class RobotProblem:
    """A planning problem for a robot: where it is, where it goes, and among what.

    Attributes:
        robot: the robot (planning joints define the configuration space).
        scene: the obstacles.
        scene_path: the scene file, recorded for replay and verification (None if built in code).
        start: start configuration, shape (n,), [rad].
        goals: goal configuration(s), shape (k, n), [rad]; None (or k = 0) when the goal is a
            pose (``plan_robot(..., goal_pose=...)``).
        goal_tolerances: per goal and joint, (below, above) >= 0, shape (k, n, 2), [rad]: the
            goal region is the box goal - below <= q <= goal + above (a MoveIt request's joint
            tolerances); None for exact goals.
        goal_pose: a pose goal in place of goal configurations (``plan_robot`` turns it into a
            goal set); None for joint goals.
        adjusted: what ``from_request`` changed in the request's values, one line each (a value
            within ``LIMIT_TOLERANCE`` past a limit, moved onto it); recorded in the plan's
            metadata (``request_adjusted``).

    ``RobotProblem.from_request`` builds one from a MoveIt motion request.
    """

    robot: Robot
    scene: Scene
    scene_path: Path | None
    start: np.ndarray
    goals: np.ndarray | None = None
    goal_tolerances: np.ndarray | None = None
    goal_pose: PoseGoal | None = None
    adjusted: tuple[str, ...] = ()

    @classmethod
    def from_request(
        cls, request: MotionRequest, robot: Robot, scene: Scene, *, scene_path: Path | None = None
    ) -> RobotProblem:
        """The problem a MoveIt motion request poses to ``robot`` in ``scene``.

        The start state over the planning joints (the joints the robot holds, ``locked``, or
        does not take from a start state, ``state_notes``, are dropped), and either the joint
        goals with their tolerance box (a missing tolerance is 0) or the pose goal. A value at
        most ``LIMIT_TOLERANCE`` past its joint limit is moved onto the limit (``adjusted``
        says so); one farther out stays, for ``check_free`` to refuse. Load the robot for the
        request first (its ``group_name`` planned, the rest held at the start state:
        ``load_robot(name, group=..., start_state=request.start)``). Objects that the start
        state or the scene's robot state hold are attached to the problem's robot
        (``wosmanip.robot.attached``), posed at the start.

        Raises:
            InvalidInputError: a request joint that is neither planned nor held, or a planning
                joint missing from the start or a goal (``MotionRequest.to_vectors``).
        """
        start, goals = request.to_vectors(
            robot.planning_joints, ignore=[*robot.locked, *robot.state_notes]
        )
        tolerances = None
        if len(goals):  # joint goals: their tolerance box is the goal region
            tolerances = request.goal_tolerances(robot.planning_joints, locked=robot.locked)
        adjusted: list[str] = []
        start = _onto_limits(robot, start, "start", adjusted)
        held = (*scene.attached, *request.attached)
        if held:  # the scene's robot state and the start state hold them, posed at the start
            from ..robot.attached import resolve_attached

            robot = robot.attach(resolve_attached(robot, held, start))
        goals = np.array([_onto_limits(robot, g, f"goal[{k}]", adjusted)
                          for k, g in enumerate(goals)]).reshape(goals.shape)  # fmt: skip
        return cls(robot=robot, scene=scene, scene_path=scene_path, start=start, goals=goals,
                   goal_tolerances=tolerances, goal_pose=request.pose_goal,
                   adjusted=tuple(adjusted))  # fmt: skip

    def __post_init__(self) -> None:
        n = self.robot.dim
        start = np.asarray(self.start, dtype=float)
        raw = np.zeros((0, n)) if self.goals is None else np.asarray(self.goals, dtype=float)
        goals = raw.reshape(0, n) if raw.size == 0 and raw.ndim <= 2 else np.atleast_2d(raw)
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
        if self.goal_pose is not None and not isinstance(self.goal_pose, PoseGoal):
            raise InvalidInputError(
                f"goal_pose must be a wosmanip.PoseGoal, got {type(self.goal_pose).__name__}",
                name="goal_pose",
                value=self.goal_pose,
            )
        object.__setattr__(self, "start", start)
        object.__setattr__(self, "goals", goals)
        if self.goal_tolerances is not None:
            tol = np.asarray(self.goal_tolerances, dtype=float)
            if tol.shape != (*goals.shape, 2):
                raise InvalidInputError(
                    f"goal_tolerances must have shape {(*goals.shape, 2)} (below, above per goal "
                    f"and joint), got {tol.shape}",
                    name="goal_tolerances",
                    value=self.goal_tolerances,
                )
            if not np.all(np.isfinite(tol) & (tol >= 0)):
                raise InvalidInputError(
                    f"goal tolerances must be finite numbers >= 0 [rad], got {tol.tolist()}",
                    name="goal_tolerances",
                    value=self.goal_tolerances,
                )
            object.__setattr__(self, "goal_tolerances", tol)

    def goal_region(self) -> list[dict[str, Any]] | None:
        """The goal region as recorded in path.json: per goal its centre, the tolerance box
        (clipped to the joint limits) and the radius of the ball inscribed in it, [rad]; None
        for exact goals."""
        if self.goal_tolerances is None or not len(self.goals):
            return None
        lo, hi = self.robot.lower, self.robot.upper
        out = []
        for g, tol in zip(self.goals, self.goal_tolerances, strict=True):
            out.append(
                {
                    "center": g.tolist(),
                    "lower": np.maximum(g - tol[:, 0], lo).tolist(),
                    "upper": np.minimum(g + tol[:, 1], hi).tolist(),
                    "inscribed_radius": float(np.min(tol)),
                }
            )
        return out


def _onto_limits(robot: Robot, q: np.ndarray, name: str, notes: list[str]) -> np.ndarray:
    """q with each value at most ``LIMIT_TOLERANCE`` past its joint limit moved onto it, a line
    per move in ``notes``; farther values are left for ``check_free`` to refuse."""
    out = np.array(q, dtype=float)
    for j, (v, lo, hi) in enumerate(zip(out, robot.lower, robot.upper, strict=True)):
        past = lo - v if v < lo else v - hi if v > hi else 0.0
        if 0.0 < past <= LIMIT_TOLERANCE:
            out[j] = lo if v < lo else hi
            notes.append(f"{name} joint {robot.planning_joints[j]!r} = {float(v)!r} is "
                         f"{past:.2g} past its limit {float(out[j])!r}: moved onto it")  # fmt: skip
    return out


def check_free(problem: RobotProblem, *, exact: ExactDistance | None = None) -> ExactDistance:
    """Reject a start or goal outside the joint limits or in collision, with the exact numbers.

    Validity is decided by exact Coal on the robot's own geometry: a configuration is valid when
    it lies in the closed joint box (a value on a limit is legal) and every obstacle and allowed
    self pair is more than ``COLLISION_TOLERANCE`` apart. Near-contact configurations (a grasp a
    few millimetres from the object) are valid; the planner reaches them through certified
    chains of exact safe balls.

    Args:
        problem: the problem.
        exact: the exact distance of the problem's robot and scene, if built already; it must
            be of that robot and scene.

    Returns:
        The exact distance of the problem's robot and scene, for the planner to reuse.

    Raises:
        InvalidInputError: naming the configuration, the violated limits or the clearance [m] and
            the closest pair by the exact Coal distance.
    """
    from ..robot.distance import ExactDistance

    robot = problem.robot
    if exact is None:
        exact = ExactDistance(robot, problem.scene)
    elif exact.robot is not robot or exact.scene is not problem.scene:
        raise InvalidInputError(
            "exact must be the exact distance of the problem's robot (with the scene's allowed "
            "collisions) in its scene",
            name="exact",
            value=exact,
        )
    named = [("start", problem.start)] + [
        (f"goal[{k}]" if len(problem.goals) > 1 else "goal", g) for k, g in enumerate(problem.goals)
    ]
    for name, q in named:
        nan = np.flatnonzero(~np.isfinite(q))
        if nan.size:
            j = int(nan[0])
            what = "NaN" if np.isnan(q[j]) else f"{q[j]} (infinite)"
            raise InvalidInputError(
                f"{name} joint {robot.planning_joints[j]!r} is {what}; joint values must be "
                "finite numbers",
                name=name,
                value=q,
            )
        bad = np.flatnonzero((q < robot.lower) | (q > robot.upper))
        if bad.size:
            j = int(bad[0])
            raise InvalidInputError(
                f"{name} joint {robot.planning_joints[j]!r} = {q[j]:.4f} is outside its limits "
                f"[{robot.lower[j]:.4f}, {robot.upper[j]:.4f}]",
                name=name,
                value=q,
            )
        closest = exact.closest(q)
        if closest.distance <= COLLISION_TOLERANCE:
            what = "robot link" if closest.self_pair else "obstacle"
            raise InvalidInputError(
                f"{name} {np.round(q, 4).tolist()} is in collision: clearance "
                f"{closest.distance:.4g} m between {closest.first!r} and {what} "
                f"{closest.second!r}",
                name=name,
                value=q,
            )
    return exact


def robot_in_scene(robot: Robot, scene: Scene) -> Robot:
    """The robot with the scene's allowed collisions applied (a MoveIt scene's ACM).

    Pairs of two robot links leave the self-collision check, next to the SRDF's. A pair allowing
    a robot link to touch an obstacle is refused: the distances never skip obstacles. Pairs
    naming neither a link with geometry nor an obstacle are ignored, as MoveIt does.

    Raises:
        InvalidInputError: a link-obstacle pair, naming both.
    """
    if not scene.allowed_collisions:
        return robot
    links = set(robot.link_names())
    objects = {o.name.split("/", 1)[0] for o in scene.obstacles}
    mixed = sorted(
        p
        for p in scene.allowed_collisions
        if (p[0] in links and p[1] in objects) or (p[1] in links and p[0] in objects)
    )
    if mixed:
        raise InvalidInputError(
            f"scene {scene.name!r}: the allowed collision matrix lets robot links touch "
            f"obstacles {mixed}; only robot-robot pairs are supported (remove those obstacles "
            "instead)",
            name="allowed_collision_matrix",
            value=mixed,
        )
    pairs = [p for p in scene.allowed_collisions if p[0] in links and p[1] in links]
    return robot.allow_collisions(pairs) if pairs else robot


def configuration_vector(values: ArrayLike, name: str) -> np.ndarray:
    """A joint vector from user input, as floats; shape checks happen in ``RobotProblem``."""
    try:
        return np.asarray(values, dtype=float).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(
            f"{name} must be numbers, got {values!r}", name=name, value=values
        ) from exc

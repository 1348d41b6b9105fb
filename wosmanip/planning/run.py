"""``plan_robot``: check the problem, build the goal model and the domain, run the strategy, and
record in the result what ``replay`` and ``verify`` need to rebuild the robot and scene."""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..domains.base import is_lower_bound
from ..errors import InvalidInputError, TimeBudgetExceeded
from ..goal_set import GoalSetSettings, plan_goal_set, pose_goal_set
from ..planner import PlannerSettings, PlanResult
from ..pose import PoseGoal
from ..walk import WalkSettings
from .backends import DISTANCES, default_distance, distance_backend, make_domain
from .goal_models import GOAL_MODELS, goal_model_entry, make_goal
from .problem import RobotProblem, check_free, robot_in_scene
from .strategies import STRATEGIES, PlanContext, strategy_of

if TYPE_CHECKING:
    from ..domains.base import Domain
    from ..robot.distance import ExactDistance
    from ..robot.model import Robot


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
    goal_pose: PoseGoal | None = None,
    goal_set: GoalSetSettings | None = None,
    exact: ExactDistance | None = None,
) -> PlanResult:
    """Plan a path for ``problem`` and record the context needed to replay and verify it.

    Args:
        problem: robot, scene, start and goal(s), and the goal tolerances if any.
        distance: C-space distance backend (``DISTANCES``); None picks ``default_distance``.
        goal_model: "source" (the paper's point source) or "ball" (goal ball(s) of
            ``goal_radius``, the model to use with importance sampling in high dimension).
        goal_radius: radius of the goal balls, [rad].
        reflecting: Neumann (reflecting) joint limits instead of absorbing ones.
        walk: walk settings.
        planner: planner settings.
        domain: a prebuilt domain (skips building one; ``distance`` is then only recorded).
        metadata: extra context to store.
        goal_pose: a pose goal in place of the problem's goal configurations (which must then
            be empty; None: the problem's ``goal_pose``, if any): its collision-free IK
            solutions become the goal set
            (``wosmanip.goal_set``); the guided strategy plans to them one at a time, in
            order, and stops at the first reached.
        goal_set: how the pose goal becomes a goal set (IK seeds, order, attempts).
        exact: prebuilt exact distances of the problem's robot (with the scene's allowed
            collisions) in its scene (skips building them; ``wosmanip.Planner`` passes its own).

    Returns:
        The plan; its metadata holds the robot, the scene file, the distance backend and
        whether it is a proven lower bound (``lower_bound``: without it nothing is certified),
        the self-collision model checked (``self_collision``: source, SRDF path, pairs),
        the goal region (``goal_region``) when the goals have tolerances, and for a pose goal
        ``metadata["pose_goal"]``: the goal, the IK counts (found, in collision, kept), the
        time in IK, the attempts, and the pose error at the goal reached by forward
        kinematics. ``goal_index`` is the index of the goal reached in ``goal``.

    The time budget (``planner.time_budget``) covers the whole call from here: the checks, the
    IK of a pose goal (it starts no seed past the budget), the domain, and the planner, which
    gets what is left. A budget spent before planning gives status "timeout", not an error.
    ``walk.importance`` is honoured by the guided planner too (its default, with ``walk``
    None, is importance sampling toward each sub-goal).

    Raises:
        InvalidInputError: a bad start or goal (``check_free``), both joint goals and a pose
            goal, or neither, an unknown backend or goal model, a goal ball that holds the
            start or is wider than the joint box, or a pose goal with no collision-free IK
            solution (with the best residual).
    """
    planner = PlannerSettings() if planner is None else planner
    started = time.monotonic()
    deadline = started + planner.time_budget if np.isfinite(planner.time_budget) else None
    robot = robot_in_scene(problem.robot, problem.scene)
    if goal_pose is not None and problem.goal_pose is not None:
        raise InvalidInputError(
            "the problem has a pose goal already: leave out plan_robot's goal_pose",
            name="goal_pose",
            value=goal_pose,
        )
    goal_pose = problem.goal_pose if goal_pose is None else goal_pose
    if goal_pose is not None and len(problem.goals):
        raise InvalidInputError(
            f"give goal configurations or a pose goal, not both ({len(problem.goals)} goal "
            "configuration(s) and a pose goal given)",
            name="goal_pose",
            value=goal_pose,
        )
    if goal_pose is None and not len(problem.goals):
        raise InvalidInputError(
            "the problem has no goal: give goal configurations or a pose goal",
            name="goals",
            value=problem.goals,
        )
    exact = check_free(dataclasses.replace(problem, robot=robot), exact=exact)
    pose_info: dict[str, Any] | None = None
    spent: str | None = None  # why the budget ran out before planning, if it did
    if goal_pose is not None:
        goal_set = GoalSetSettings() if goal_set is None else goal_set
        try:
            found = pose_goal_set(robot, exact, problem.start, goal_pose, goal_set, deadline)
        except TimeBudgetExceeded as exc:
            spent = str(exc)
    if goal_pose is not None and spent is None:
        # the pose's own tolerances made the goal set: no joint tolerance box
        problem = dataclasses.replace(problem, goals=found.goals, goal_tolerances=None,
                                      goal_pose=None)  # fmt: skip
        goal_pose = goal_pose.with_frame(found.ik.frame)
        pose_info = {
            "goal": goal_pose.to_dict(),
            **found.summary(goal_set.order),
            "max_attempts": goal_set.attempts,
        }
    distance = default_distance(robot, problem.scene) if distance is None else distance
    distance_backend(distance)
    strategy = strategy_of(planner.strategy)
    goal_model_entry(goal_model)  # an unknown name is refused before anything is built
    if not strategy.accepts(goal_model):
        raise InvalidInputError(
            f"the {planner.strategy} strategy plans to goal models that declare guiding "
            f"({[k for k, v in GOAL_MODELS.items() if v.guiding]}); goal model {goal_model!r} "
            f"needs one of {[k for k, v in STRATEGIES.items() if v.accepts(goal_model)]}",
            name="goal_model",
            value=goal_model,
        )
    goal = None
    if spent is None:
        goal = make_goal(
            problem.goals, goal_model, goal_radius, problem.start, robot, planner.strategy
        )
    domain = make_domain(robot, problem.scene, distance) if domain is None else domain
    lower_bound = DISTANCES[distance].lower_bound and is_lower_bound(domain)
    region = problem.goal_region()
    meta = {
        "robot": robot.name if robot.name in _registry_names() else str(robot.urdf_path),
        "planning_joints": list(robot.planning_joints),
        "locked": dict(robot.locked),
        **_group_metadata(robot),
        "scene": None if problem.scene_path is None else str(Path(problem.scene_path).resolve()),
        "distance": distance,
        "lower_bound": lower_bound,
        "goal_model": goal_model,
        "strategy": planner.strategy,
        # The pairs checked (after the scene's allowed collisions), so verify checks the same.
        "self_collision": robot.self_collision(),
    }
    if robot.attached:  # what it holds, so verify and the replay rebuild the same robot
        meta["attached"] = [a.to_dict() for a in robot.attached]
    if region is not None:
        meta["goal_region"] = region
    if problem.adjusted:
        meta["request_adjusted"] = list(problem.adjusted)
    meta.update(metadata or {})
    if spent is not None:
        return _budget_spent(problem, robot, walk, planner, meta, goal_model, goal_radius,
                             f"time budget {planner.time_budget:g} s spent: {spent}",
                             time.monotonic() - started)  # fmt: skip
    context = PlanContext(problem=problem, robot=robot, domain=domain, exact=exact, walk=walk,
                          goal_model=goal_model, goal_radius=goal_radius, goal=goal,
                          reflecting=reflecting, metadata=meta, deadline=deadline,
                          region=region)  # fmt: skip
    plan_one = strategy.prepare(context, planner)
    if pose_info is None:
        return plan_one(problem.goals, planner)
    if strategy.one_goal_at_a_time:
        result, attempts = plan_goal_set(
            plan_one, problem.goals, planner, pose_info["max_attempts"], deadline
        )
        pose_info["attempts"] = attempts
    else:
        result = plan_one(problem.goals, planner)
        pose_info["attempts"] = [
            {"goal": "all", "status": result.status.value, "seconds": result.timings["total_s"]}
        ]
    return _with_pose_info(result, robot, goal_pose, pose_info)


def _budget_spent(problem, robot, walk, planner, meta, goal_model, goal_radius, reason,
                  seconds) -> PlanResult:  # fmt: skip
    """A "timeout" result at the start, for a budget spent before the planner ran (in the IK
    of a pose goal): no path, no certificate (the start's radius is not computed: NaN)."""
    n = robot.dim
    walk = WalkSettings() if walk is None else walk
    box = robot.joint_box()
    return PlanResult(
        status="timeout",
        reason=reason,
        waypoints=np.asarray(problem.start, dtype=float).reshape(1, n),
        safe_radii=np.array([np.nan]),
        gradients=np.zeros((0, n)),
        gradient_se=np.zeros((0, n)),
        direction_se=np.zeros(0),
        start=np.asarray(problem.start, dtype=float),
        goal=np.zeros((0, n)),
        goal_index=-1,
        timings={"total_s": seconds, "walks_s": 0.0, "per_step_s": seconds},
        n_walks=0,
        n_distance_queries=0,
        settings={
            "walk": dataclasses.asdict(walk),
            "planner": dataclasses.asdict(planner),
            "goal_model": goal_model,
            "goal_radius": goal_radius,
            "box": {
                "lower": box.lower.tolist(),
                "upper": box.upper.tolist(),
                "reflecting": box.reflecting.tolist(),
            },
        },
        metadata=dict(meta),
        method="none",
    )


def _with_pose_info(
    result: PlanResult, robot: Robot, goal_pose: PoseGoal, info: dict[str, Any]
) -> PlanResult:
    """The result with ``metadata["pose_goal"]``: IK counts, attempts, and the pose error at
    the goal reached, by forward kinematics (None when no goal was reached)."""
    from ..robot.ik import pose_residual

    info["reached"] = result.goal_index if result.success else None
    if result.success:
        dp, do = pose_residual(robot, result.waypoints[-1], goal_pose)
        info["reached_position_error_m"] = dp
        info["reached_orientation_error_rad"] = [float(x) for x in do]
    timings = {**result.timings, "ik_s": info["goal_set_s"]}
    return dataclasses.replace(
        result, timings=timings, metadata={**result.metadata, "pose_goal": info}
    )


def _group_metadata(robot: Robot) -> dict[str, Any]:
    """What rebuilds a robot planned by group (``wosmanip.plan_metadata``): the SRDF group,
    the folders given for its meshes, and the start-state joints it did not take, with why.
    Nothing for a robot loaded without them (the named robots' path.json stays as it was)."""
    out: dict[str, Any] = {}
    if robot.group is not None:
        out["group"] = robot.group
    if robot.package_dirs:
        out["package_dirs"] = [str(Path(p).resolve()) for p in robot.package_dirs]
    if robot.state_notes:
        out["start_state_ignored"] = dict(robot.state_notes)
    return out


def _registry_names() -> list[str]:
    from ..robot.model import available_robots

    return available_robots()

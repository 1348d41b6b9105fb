"""The planning strategies (``STRATEGIES``), and what the guided one plans with besides its domain.

A strategy is one registry entry, like a distance backend (``DISTANCES``): what it is, which goal
models it takes (``Strategy.accepts``, from what each model declares in ``GOAL_MODELS``), how it
takes a pose goal's goal set, and ``prepare``, which turns what
``plan_robot`` has checked and built (a ``PlanContext``) into ``plan(goals, settings) ->
PlanResult``. ``plan_robot`` only looks the strategy up: it never reads the strategy's name
again, and the goal-set loop (``wosmanip.goal_set.plan_goal_set``) wraps any ``plan``.
A new strategy is one function and one entry here.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from ..errors import InvalidInputError
from ..goals import GoalModel
from ..planner import PlannerSettings, PlanResult, plan, plan_guided
from .goal_models import GOAL_MODELS, make_goal

if TYPE_CHECKING:
    from ..domains.base import Domain
    from ..robot.distance import ExactDistance
    from ..robot.model import Robot
    from ..walk import WalkSettings
    from .problem import RobotProblem

#: A prepared strategy: goal configurations (m, n) and the planner settings -> the plan.
PlanFunction = Callable[[NDArray[np.float64], PlannerSettings], PlanResult]


@dataclass(frozen=True, kw_only=True)
class PlanContext:
    """What ``plan_robot`` has checked and built when the strategy takes over.

    Attributes:
        problem: the problem (a pose goal's IK solutions are its goals by now).
        robot: the robot with the scene's allowed collisions applied.
        domain: the C-space domain the walks see.
        exact: exact distances of ``robot`` in the scene (``check_free``'s).
        walk: walk settings (None: the planner's defaults).
        goal_model: one of ``GOAL_MODELS``.
        goal_radius: radius of the goal balls [rad].
        goal: the goal model of ``problem.goals`` (checked as the strategy asks).
        reflecting: Neumann joint limits for the walks (the plain ascent).
        metadata: what the result records (robot, scene, backend, ...).
        deadline: ``time.monotonic()`` time [s] the plan must end by, or None.
        region: the goal region of a request's tolerances (``RobotProblem.goal_region``).
    """

    problem: RobotProblem
    robot: Robot
    domain: Domain
    exact: ExactDistance
    walk: WalkSettings | None
    goal_model: str
    goal_radius: float
    goal: GoalModel
    reflecting: bool
    metadata: dict[str, Any]
    deadline: float | None
    region: list[dict[str, Any]] | None

    def goal_of(self, goals: NDArray[np.float64], strategy: str) -> GoalModel:
        """The goal model of ``goals``: the one built already when they are the problem's."""
        if goals is self.problem.goals:
            return self.goal
        return make_goal(goals, self.goal_model, self.goal_radius, self.problem.start,
                         self.robot, strategy)  # fmt: skip


@dataclass(frozen=True, kw_only=True)
class Strategy:
    """A planning strategy of ``plan_robot``: one entry of ``STRATEGIES``.

    Attributes:
        description: what it does.
        guided: it plans along a certified guide, so it takes only the goal models that
            declare ``guiding`` (``GoalModelEntry``); False takes every one.
        one_goal_at_a_time: a pose goal's goal set is planned one goal at a time, in order, up
            to the first reached (``wosmanip.goal_set.plan_goal_set``); False plans to all of
            them at once.
        prepare: (context, settings) -> ``PlanFunction``; what it builds once (a finer cover,
            say) serves every goal of a goal set.
    """

    description: str
    guided: bool
    one_goal_at_a_time: bool
    prepare: Callable[[PlanContext, PlannerSettings], PlanFunction]

    def accepts(self, goal_model: str) -> bool:
        """Whether it plans to the goal model named ``goal_model`` (one of ``GOAL_MODELS``)."""
        return not self.guided or GOAL_MODELS[goal_model].guiding


def _guide_domain(domain: Domain, planner: PlannerSettings) -> Domain | None:
    """The finer sphere cover that measures the guided planner's certificate
    (``PlannerSettings.guide_spheres``), or None: the walks' domain measures everything (not a
    sphere cover, or ``guide_spheres`` 0)."""
    finer = getattr(domain, "with_spheres", None)
    if finer is None or planner.guide_spheres == 0:
        return None
    return finer(planner.guide_spheres)


def _retreat_guide(robot: Robot):
    """q -> the joint direction that backs the end effector out along its approach axis
    (``Robot.approach_axis`` of its frame, z for most grippers, reversed; orientation kept), or
    None without an end-effector frame.

    Grasps approach along that axis, so backing out along it is how a hand leaves a shelf; the
    escape chains follow it without closing any near pair.
    """
    if robot.ee_frame is None or not robot.model.existFrame(robot.ee_frame):
        return None
    import pinocchio as pin

    fid = robot.frame_id(robot.ee_frame)
    data = robot.model.createData()
    axis = np.asarray(robot.approach_axis, dtype=float)
    twist = np.concatenate([-axis / np.linalg.norm(axis), np.zeros(3)])

    def retreat(q: np.ndarray) -> np.ndarray:
        pin.computeJointJacobians(robot.model, data, robot.configuration(q))
        pin.updateFramePlacements(robot.model, data)
        jac = pin.getFrameJacobian(robot.model, data, fid, pin.LOCAL)[:, robot.v_index]
        return np.linalg.lstsq(jac, twist, rcond=None)[0]

    return retreat


def _prepare_ascent(ctx: PlanContext, settings: PlannerSettings) -> PlanFunction:
    region = ctx.region
    # The ascent stops on entering the ball inscribed in the tolerance box.
    tolerance = 0.0 if region is None else min(r["inscribed_radius"] for r in region)

    def plan_ascent(goals: NDArray[np.float64], settings: PlannerSettings) -> PlanResult:
        return plan(
            ctx.domain,
            ctx.problem.start,
            ctx.goal_of(goals, "ascent"),
            walk=ctx.walk,
            planner=settings,
            box=ctx.robot.joint_box(reflecting=ctx.reflecting),
            metadata=ctx.metadata,
            goal_tolerance=tolerance,
            deadline=ctx.deadline,
        )

    return plan_ascent


def _prepare_guided(ctx: PlanContext, settings: PlannerSettings) -> PlanFunction:
    guides = [g for g in (_retreat_guide(ctx.robot),) if g is not None]
    guide_domain = _guide_domain(ctx.domain, settings)
    importance = True if ctx.walk is None else ctx.walk.importance

    # The guided planner ends exactly at a goal configuration, inside any tolerance box.
    def plan_one(goals: NDArray[np.float64], settings: PlannerSettings) -> PlanResult:
        return plan_guided(
            ctx.domain,
            ctx.problem.start,
            ctx.goal_of(goals, "guided"),
            box=ctx.robot.joint_box(),
            walk=ctx.walk,
            planner=settings,
            exact=ctx.exact,
            escape_guides=guides,
            metadata=ctx.metadata,
            deadline=ctx.deadline,
            importance=importance,
            guide_domain=guide_domain,
        )

    return plan_one


#: Planning strategies: name -> what it is, the goal models it climbs, how it takes a goal set,
#: and how to prepare it. ``PlannerSettings.strategy`` names one; a new strategy is one entry.
STRATEGIES: dict[str, Strategy] = {
    "ascent": Strategy(
        description="gradient ascent on the WoS potential of the goal itself (the paper's "
        "planner, arXiv:2406.01713)",
        guided=False,
        one_goal_at_a_time=False,
        prepare=_prepare_ascent,
    ),
    "guided": Strategy(
        description="WoS ascent through sub-goal balls along a certified ball-tree guide, "
        "for goals behind obstacles",
        guided=True,
        one_goal_at_a_time=True,
        prepare=_prepare_guided,
    ),
}


def strategy_of(name: str) -> Strategy:
    """The entry of ``STRATEGIES`` named ``name``.

    Raises:
        InvalidInputError: for a name that is not in ``STRATEGIES``.
    """
    strategy = STRATEGIES.get(name)
    if strategy is None:
        raise InvalidInputError(
            f"unknown strategy {name!r}; choose one of {list(STRATEGIES)}",
            name="strategy",
            value=name,
        )
    return strategy

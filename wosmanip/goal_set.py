"""Pose goals as goal sets: IK solutions kept by exact Coal, then planned to in order.

``pose_goal_set`` solves a ``PoseGoal`` by multi-start IK (``wosmanip.robot.ik``), keeps the
distinct solutions that exact Coal finds collision-free (the test every start and goal passes,
``wosmanip.planning.check_free``), and orders them: by joint-space distance from the start (the
default: the nearest goal is usually the shortest path) or by exact clearance (widest first:
the easiest to reach from outside near contact).

``plan_goal_set`` plans to such a set with a planner that takes one goal (the guided planner):
it tries the goals in order, each with an equal share of the time budget left, and stops at the
first one reached. The ascent planner takes the whole set at once (a ``GoalBall`` with several
centres), so it does not need this loop.
"""

from __future__ import annotations

import dataclasses
import logging
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from ._validate import positive_int
from .errors import InvalidInputError, TimeBudgetExceeded
from .planner import PlannerSettings, PlanResult
from .pose import PoseGoal

if TYPE_CHECKING:
    from .robot.distance import ExactDistance
    from .robot.ik import IKResult, IKSettings
    from .robot.model import Robot

__all__ = ["GOAL_ORDERS", "GoalSet", "GoalSetSettings", "plan_goal_set", "pose_goal_set"]

log = logging.getLogger(__name__)

#: How the kept IK solutions are ordered: name -> what comes first.
GOAL_ORDERS = {
    "distance": "the solution nearest the start in joint space",
    "clearance": "the solution with the largest exact clearance",
}


def _ik_settings():
    from .robot.ik import IKSettings

    return IKSettings()


@dataclass(frozen=True, kw_only=True)
class GoalSetSettings:
    """How a pose goal becomes a goal set, and how many of its goals are planned to.

    Attributes:
        ik: the multi-start IK settings (seeds, iterations, merging distance).
        max_goals: at most this many collision-free solutions are kept (the first in
            ``order``).
        attempts: a one-goal planner (guided) tries at most this many goals.
        order: "distance" or "clearance" (``GOAL_ORDERS``).
    """

    ik: IKSettings = field(default_factory=_ik_settings)
    max_goals: int = 16
    attempts: int = 3
    order: str = "distance"

    def __post_init__(self) -> None:
        positive_int(self.max_goals, "max_goals")
        positive_int(self.attempts, "attempts")
        if self.order not in GOAL_ORDERS:
            raise InvalidInputError(
                f"goal order must be one of {sorted(GOAL_ORDERS)}, got {self.order!r}",
                name="order",
                value=self.order,
            )


@dataclass(frozen=True)
class GoalSet:
    """The collision-free IK solutions of a pose goal, in planning order.

    Attributes:
        goals: (k, n) the kept solutions [rad], k >= 1.
        clearances: (k,) exact task-space clearance of each [m].
        distances: (k,) joint-space distance of each from the start [rad].
        ik: the IK result (every distinct solution, the best residual).
        n_in_collision: distinct solutions refused by exact Coal.
        seconds: IK and collision checks [s].
    """

    goals: NDArray[np.float64]
    clearances: NDArray[np.float64]
    distances: NDArray[np.float64]
    ik: IKResult
    n_in_collision: int
    seconds: float

    @property
    def n_found(self) -> int:
        """Distinct IK solutions within the tolerances."""
        return len(self.ik.solutions)

    def summary(self, order: str) -> dict[str, Any]:
        """JSON-ready counts and times (for a result's metadata)."""
        return {
            "frame": self.ik.frame,
            "n_seeds": self.ik.n_seeds,
            "n_converged": self.ik.n_converged,
            "n_found": self.n_found,
            "n_in_collision": self.n_in_collision,
            "n_kept": len(self.goals),
            "order": order,
            "clearances_m": self.clearances.tolist(),
            "distances_rad": self.distances.tolist(),
            "ik_s": self.ik.seconds,
            "goal_set_s": self.seconds,
        }


def pose_goal_set(
    robot: Robot,
    exact: ExactDistance,
    start: NDArray[np.float64],
    goal: PoseGoal,
    settings: GoalSetSettings | None = None,
    deadline: float | None = None,
) -> GoalSet:
    """Solve ``goal`` by IK and keep the distinct collision-free solutions (module docstring).

    Args:
        robot: the robot (with the scene's allowed collisions applied).
        exact: its exact distance in the scene.
        start: (n,) the start configuration, the first IK seed [rad].
        goal: the pose goal.
        settings: goal-set settings.
        deadline: a ``time.monotonic()`` time [s] after which IK starts no further seed (the
            plan's time budget).

    Raises:
        TimeBudgetExceeded: the deadline passed in IK before a collision-free solution was
            found.
        InvalidInputError: an unknown frame; no IK solution within the tolerances (the message
            gives the best residual); or every solution in collision (the message gives the
            closest pair and the best residual).
    """
    from .robot.distance import COLLISION_TOLERANCE
    from .robot.ik import solve_ik

    settings = GoalSetSettings() if settings is None else settings
    t0 = time.perf_counter()
    ik = solve_ik(robot, goal, seeds=start, settings=settings.ik, deadline=deadline)
    where = (
        f"goal pose of frame {ik.frame!r} at {np.round(goal.position, 4).tolist()} "
        f"quaternion {np.round(goal.quaternion, 4).tolist()}"
    )
    residual = (
        f"best residual {ik.best_position_error:.3g} m and {ik.best_orientation_error:.3g} rad "
        f"over {ik.n_seeds} IK seeds (tolerances {goal.position_tolerance:g} m, "
        f"{goal.orientation_tolerance.max():g} rad)"
    )
    spent = (
        f"the time budget ran out in IK after {ik.n_seeds} of "
        f"{settings.ik.n_seeds + 1} seeds ({time.perf_counter() - t0:.1f} s)"
    )
    if len(ik.solutions) == 0:
        if ik.timed_out:
            raise TimeBudgetExceeded(f"{spent}, before any solution of the {where} was found")
        raise InvalidInputError(
            f"{where} is unreachable: no IK solution within the joint limits; {residual}",
            name="goal_pose",
            value=goal,
        )
    closest = [exact.closest(q) for q in ik.solutions]
    clear = np.array([c.distance for c in closest])
    free = clear > COLLISION_TOLERANCE
    if not np.any(free) and ik.timed_out:
        raise TimeBudgetExceeded(
            f"{spent}; the {len(ik.solutions)} solutions found so far of the {where} collide"
        )
    if not np.any(free):
        worst = closest[int(np.argmax(clear))]
        what = "robot link" if worst.self_pair else "obstacle"
        raise InvalidInputError(
            f"{where} is reachable only in collision: all {len(ik.solutions)} IK solutions "
            f"collide (the clearest has {worst.distance:.3g} m between {worst.first!r} and "
            f"{what} {worst.second!r}), no collision-free solution; {residual}",
            name="goal_pose",
            value=goal,
        )
    goals, clear = ik.solutions[free], clear[free]
    dist = np.linalg.norm(goals - start, axis=1)
    key = dist if settings.order == "distance" else -clear
    keep = np.argsort(key, kind="stable")[: settings.max_goals]
    seconds = time.perf_counter() - t0
    log.info("pose goal: %d IK solutions, %d collision-free, %d kept (%.2f s)",
             len(ik.solutions), int(free.sum()), len(keep), seconds)  # fmt: skip
    return GoalSet(
        goals=goals[keep],
        clearances=clear[keep],
        distances=dist[keep],
        ik=ik,
        n_in_collision=int((~free).sum()),
        seconds=seconds,
    )


def plan_goal_set(
    plan_one: Callable[[NDArray[np.float64], PlannerSettings], PlanResult],
    goals: NDArray[np.float64],
    planner: PlannerSettings,
    attempts: int,
    deadline: float | None = None,
) -> tuple[PlanResult, list[dict[str, Any]]]:
    """Plan to the first reachable goal of an ordered set, with a one-goal planner.

    Goal k gets the budget left divided by the attempts left, so an early goal that cannot be
    reached leaves time for the next ones, and unused time carries over.

    Args:
        plan_one: (goal (1, n), planner settings) -> a plan to that goal.
        goals: (k, n) goals in the order to try [rad].
        planner: planner settings; ``time_budget`` is shared by all attempts [s].
        attempts: at most this many goals are tried.
        deadline: a ``time.monotonic()`` time [s] the whole set must end by (the plan's time
            budget less what IK spent); None: ``planner.time_budget`` from the call.

    Returns:
        The plan (``goal`` is the whole set and ``goal_index`` the goal reached, -1 if none;
        ``n_walks``, ``n_distance_queries`` and ``timings["total_s"]`` add up every attempt) and
        one record per attempt: goal index, status, seconds.
    """
    if len(goals) == 0:
        raise InvalidInputError("a goal set needs at least one goal", name="goals", value=goals)
    n = min(int(attempts), len(goals))
    t0 = time.perf_counter()
    records: list[dict[str, Any]] = []
    walks = queries = 0
    result = None
    for k in range(n):
        left = planner.time_budget - (time.perf_counter() - t0)
        if deadline is not None:
            left = min(left, deadline - time.monotonic())
        if k > 0 and left <= 0:
            break
        share = dataclasses.replace(planner, time_budget=max(left, 1e-3) / (n - k))
        t = time.perf_counter()
        result = plan_one(goals[k : k + 1], share)
        records.append(
            {"goal": k, "status": result.status.value, "seconds": time.perf_counter() - t}
        )
        walks += result.n_walks
        queries += result.n_distance_queries
        log.info("goal %d of %d: %s", k, len(goals), result.status.value)
        if result.success or result.status == "interrupted":  # Ctrl-C ends the whole set
            break
    if result is None:  # unreachable: the first attempt always runs
        raise InvalidInputError("no goal was tried", name="goals", value=goals)
    reached = len(records) - 1 if result.success else -1
    reason = result.reason
    if result.success:
        reason = f"{reason}; goal {reached} of a set of {len(goals)}"
    else:
        statuses = ", ".join(f"{r['goal']}: {r['status']}" for r in records)
        reason = f"none of the {len(records)} goals tried was reached ({statuses}); last: {reason}"
    timings = dict(result.timings)
    timings["total_s"] = time.perf_counter() - t0
    combined = dataclasses.replace(
        result,
        reason=reason,
        goal=np.asarray(goals, dtype=float),
        goal_index=reached,
        n_walks=walks,
        n_distance_queries=queries,
        timings=timings,
    )
    return combined, records

"""Gradient ascent on the WoS navigation potential, with a certified path.

Every waypoint q_k has a safe radius d(q_k) (obstacles and every joint-limit face); the step to
q_{k+1} is shorter than d(q_k), so each segment lies in the safe ball of the waypoint it starts
from and the whole path is certified against the distance function. Planning succeeds as soon as a
goal configuration lies inside the current safe ball: the last segment is the straight line to it.
"""

from __future__ import annotations

import dataclasses
import logging
import time
import warnings
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from tqdm.auto import tqdm

from .._validate import as_point, positive
from ..box import Box
from ..domains.base import is_lower_bound
from ..errors import InvalidInputError, TimeBudgetExceeded, WosmanipWarning
from ..goals import GoalModel
from ..walk.estimate import Estimate
from ..walk.settings import WalkSettings
from ..walk.walker import Distance, DistanceLike, Walker
from .result import PlanResult, PlanStatus
from .settings import PlannerSettings

__all__ = ["check_endpoints", "plan", "planning_radius"]

log = logging.getLogger(__name__)


def planning_radius(domain: DistanceLike, q: NDArray[np.float64], box: Box | None) -> float:
    """Safe radius for stepping: min(obstacle clearance, distance to every box face), [rad].

    Unlike the walk's radius it counts reflecting faces too: the path must stay inside the limits.
    A planner that holds a ``Walker`` asks ``Walker.planning_radius``, the same bound.
    """
    d = float(Distance.of(domain).clearance(np.asarray(q, dtype=float)[None, :])[0])
    if box is not None:
        d = min(d, float(box.face_distance(q, absorbing_only=False)))
    return d


def _check_configuration(
    domain: DistanceLike,
    q: ArrayLike,
    name: str,
    dim: int | None,
    box: Box | None,
    on_limit: bool = False,
) -> tuple[NDArray[np.float64], float]:
    """``q`` checked: inside the closed box and clear of the obstacles; ``on_limit`` accepts a
    configuration exactly on a limit face (a goal: the path ends there, the segment into it
    lies in the ball of the waypoint before), else the faces count in its radius."""
    q = as_point(q, name, dim)
    if box is not None and not box.contains(q):
        lo, hi = box.lower, box.upper
        axes = np.flatnonzero((q < lo) | (q > hi)).tolist()
        raise InvalidInputError(
            f"{name} = {np.round(q, 4).tolist()} is outside the joint limits on axes {axes} "
            f"(limits [{np.round(lo, 4).tolist()}, {np.round(hi, 4).tolist()}])",
            name=name,
            value=q,
        )
    d = planning_radius(domain, q, None if on_limit else box)
    if not d > 0:
        raise InvalidInputError(
            f"{name} = {np.round(q, 4).tolist()} is in collision or on the "
            f"boundary (clearance {d:.3g} <= 0)",
            name=name,
            value=q,
        )
    return q, d


def check_endpoints(
    domain: DistanceLike, start: ArrayLike, goal: GoalModel, box: Box | None
) -> tuple[NDArray[np.float64], float, NDArray[np.float64]]:
    """Check that the start and every goal lie in the box with a positive safe radius.

    Returns:
        (start (n,) [rad], its safe radius [rad], goals (k, n) [rad]).

    Raises:
        InvalidInputError: a configuration outside the limits, in collision or on the boundary
            (by ``domain``'s clearance), or of the wrong size.
    """
    q, d = _check_configuration(domain, start, "start", getattr(domain, "dim", None), box)
    n = q.shape[0]
    goals = np.asarray(goal.centers, dtype=float)
    if goals.shape[1] != n:
        raise InvalidInputError(
            f"goal has dimension {goals.shape[1]}, expected {n} (that of start)",
            name="goal",
            value=goal,
        )
    for j, g in enumerate(goals):
        _check_configuration(domain, g, f"goal[{j}]" if len(goals) > 1 else "goal", n, box,
                             on_limit=True)  # fmt: skip
    return q, d, goals


def _stalled(distances: list[float], window: int, tolerance: float) -> bool:
    if len(distances) <= window:
        return False
    best_before = min(distances[:-window])
    return min(distances[-window:]) > best_before - tolerance


def plan(
    domain: DistanceLike,
    start: ArrayLike,
    goal: GoalModel,
    *,
    walk: WalkSettings | None = None,
    planner: PlannerSettings | None = None,
    box: Box | None = None,
    metadata: dict[str, Any] | None = None,
    goal_tolerance: float = 0.0,
    deadline: float | None = None,
) -> PlanResult:
    """Plan from ``start`` to the goal by following the WoS gradient of u.

    The time budget holds inside a gradient estimate too (its walks run in batches, and none
    starts after the deadline), and Ctrl-C ends the plan with status "interrupted" and the path
    so far.

    Args:
        domain: the free configuration space (``clearance(points)``, optionally compiled).
        start: start configuration, shape (n,), [rad].
        goal: ``PointSource`` (the paper's model) or ``GoalBall`` (one or several goals).
        walk: walk settings of every gradient estimate; each estimate draws fresh random streams.
        planner: step and stopping settings.
        box: joint limits; their kind (absorbing or reflecting) is the PDE boundary condition.
        metadata: free-form context stored in the result (robot, scene, distance backend).
            ``lower_bound`` is added: whether the domain's clearance is a proven lower bound
            (``wosmanip.domains.base.is_lower_bound``), without which nothing is certified.
        goal_tolerance: radius of the goal region around each goal, [rad] (a ball inscribed in
            a request's tolerance box): the goal is reached once the safe ball meets it, and the
            path ends at the region's point nearest the last waypoint. 0 ends exactly at a goal.
        deadline: a ``time.monotonic()`` time [s] the plan must end by, besides
            ``planner.time_budget`` from the call (what a caller that spent part of the budget,
            in IK say, leaves); None: the budget alone.

    Returns:
        The result; ``status`` says whether the goal was reached, and ``reason`` why not.

    Raises:
        InvalidInputError: a start or goal in collision, outside the limits, or of the wrong
            size; or settings of another strategy (``planner.strategy`` not "ascent").
    """
    walk = WalkSettings() if walk is None else walk
    planner = PlannerSettings() if planner is None else planner
    if planner.strategy != "ascent":
        # It used to run the plain ascent whatever the settings said.
        raise InvalidInputError(
            f"planner.strategy is {planner.strategy!r}, but plan() is the plain ascent: call "
            "plan_guided for the guided strategy (or wosmanip.planning.plan_robot, which "
            "runs the one the settings name)",
            name="strategy",
            value=planner.strategy,
        )
    q, d, goals = check_endpoints(domain, start, goal, box)
    n = q.shape[0]
    if not goal.boundary_goals and box is not None:
        on = [j for j, g in enumerate(goals) if box.face_distance(g, absorbing_only=True) <= 0]
        if on:
            raise InvalidInputError(
                f"goal {np.round(goals[on[0]], 4).tolist()} lies on an absorbing joint limit "
                "(u = 0 there): a point source on it has no potential to climb; make the "
                "limits reflecting or use a goal ball",
                name="goal",
                value=goals[on[0]],
            )
    walker = Walker(domain, goal, walk, box=box)
    tol = positive(goal_tolerance, "goal_tolerance", allow_zero=True)
    meta = dict(metadata or {})
    meta["lower_bound"] = bool(meta.get("lower_bound", True)) and is_lower_bound(domain)

    waypoints, radii = [q.copy()], [d]
    grads, grad_se, dir_se = [], [], []
    goal_dist = [float(np.min(np.linalg.norm(goals - q, axis=1)))]
    n_walks = 0
    n_queries = 1 + len(goals)
    n_estimates = 0
    t_start = time.perf_counter()
    own = time.monotonic() + planner.time_budget if np.isfinite(planner.time_budget) else None
    deadline = own if deadline is None else deadline if own is None else min(own, deadline)
    t_walks = 0.0
    status, reason, goal_index = PlanStatus.MAX_STEPS, "", -1

    budget = "no time budget" if deadline is None else f"budget {planner.time_budget:g} s"
    bar = tqdm(
        total=planner.max_steps,
        disable=not planner.progress,
        unit="step",
        leave=False,
        desc=f"ascent ({budget}, {walk.n_walks:.3g} walks per estimate)",
    )
    step = 0
    try:
        for step in range(planner.max_steps):
            dists = np.linalg.norm(goals - q, axis=1)
            j = int(np.argmin(dists))
            if dists[j] < d or (tol > 0 and dists[j] < d + tol):
                # The goal (or its tolerance ball) meets the safe ball: end at the goal, or at
                # the ball's point nearest q, which lies inside the safe ball and the limits.
                end = goals[j].copy() if dists[j] < d else _nearest_in_ball(q, goals[j], tol)
                waypoints.append(end)
                radii.append(walker.planning_radius(end))
                n_queries += 1
                status, goal_index = PlanStatus.REACHED, j
                where = "goal" if dists[j] < d else "goal region"
                reason = f"{where} {j} entered the safe ball after {step} steps"
                break
            elapsed = time.perf_counter() - t_start
            if elapsed > planner.time_budget or (
                deadline is not None and time.monotonic() >= deadline
            ):
                status = PlanStatus.TIMEOUT
                reason = f"time budget {planner.time_budget:g} s spent after {step} steps"
                break

            if goal.distance(q) <= 0:
                # Inside the goal set u is constant; head for its centre, still within d.
                direction = (goals[j] - q) / dists[j]
                est = None
            else:
                est, direction, cost = _gradient(walker, q, n_estimates, planner, deadline)
                n_estimates += cost.batches
                n_walks += cost.walks
                n_queries += cost.queries
                t_walks += cost.seconds
                tries = cost.batches
                if cost.timed_out:
                    status = PlanStatus.TIMEOUT
                    reason = (
                        f"time budget {planner.time_budget:g} s spent after {step} steps "
                        f"(inside a gradient estimate, after {cost.walks} walks)"
                    )
                    break
                if direction is None:
                    status = PlanStatus.NO_GRADIENT
                    reason = (
                        f"gradient estimate zero or non-finite at step {step} after "
                        f"{tries} draws (q = {np.round(q, 4).tolist()})"
                    )
                    break
            s = min(planner.step_max, planner.step_fraction * d)
            q = q + s * direction
            d = walker.planning_radius(q)
            n_queries += 1
            if not d > 0:  # cannot happen for a certified step; guards a wrong distance function
                status = PlanStatus.NO_GRADIENT
                reason = (
                    f"step {step} left the free space (clearance {d:.3g}): distance not certified"
                )
                break
            waypoints.append(q.copy())
            radii.append(d)
            if est is not None:
                grads.append(est.gradient)
                grad_se.append(est.gradient_se)
                dir_se.append(est.direction_se)
            else:
                grads.append(np.zeros(n))
                grad_se.append(np.zeros(n))
                dir_se.append(0.0)
            goal_dist.append(float(np.min(np.linalg.norm(goals - q, axis=1))))
            bar.update(1)
            postfix = {"dist": f"{goal_dist[-1]:.3f}", "radius": f"{d:.3f}"}
            if deadline is not None:
                postfix["left"] = f"{max(deadline - time.monotonic(), 0.0):.1f}s"
            bar.set_postfix(postfix)
            if _stalled(goal_dist, planner.stall_window, planner.stall_tolerance):
                status = PlanStatus.STALLED
                reason = (
                    f"distance to the goal did not improve by {planner.stall_tolerance:g} "
                    f"over {planner.stall_window} steps (best {min(goal_dist):.4f})"
                )
                break
        else:
            reason = f"{planner.max_steps} steps without reaching the goal (distance {goal_dist[-1]:.4f})"
    except KeyboardInterrupt as exc:
        cost = getattr(exc, "wos_cost", None)  # the estimate Ctrl-C stopped: what ran counts
        if cost is not None:
            n_walks += cost.walks
            t_walks += cost.seconds
        status, goal_index = PlanStatus.INTERRUPTED, -1
        reason = f"interrupted (Ctrl-C) after {step} steps; the path so far is kept"
        # Keep the whole steps only: Ctrl-C may land between the appends of one step.
        k = min(len(waypoints), len(radii), *(len(a) + 1 for a in (grads, grad_se, dir_se)))
        del waypoints[k:], radii[k:], grads[k - 1 :], grad_se[k - 1 :], dir_se[k - 1 :]
    finally:
        bar.close()

    total = time.perf_counter() - t_start
    n_steps = max(len(waypoints) - 1, 1)
    return PlanResult(
        status=status,
        reason=reason,
        waypoints=np.array(waypoints),
        safe_radii=np.array(radii),
        gradients=np.array(grads).reshape(-1, n),
        gradient_se=np.array(grad_se).reshape(-1, n),
        direction_se=np.array(dir_se),
        start=np.asarray(waypoints[0]),
        goal=goals,
        goal_index=goal_index,
        timings={"total_s": total, "walks_s": t_walks, "per_step_s": total / n_steps},
        n_walks=n_walks,
        n_distance_queries=n_queries,
        settings={
            "walk": dataclasses.asdict(walk),
            "planner": dataclasses.asdict(planner),
            "goal_model": type(goal).__name__,
            "goal_radius": getattr(goal, "radius", None),
            "box": None
            if box is None
            else {
                "lower": box.lower.tolist(),
                "upper": box.upper.tolist(),
                "reflecting": box.reflecting.tolist(),
            },
        },
        metadata=meta,
    )


def _nearest_in_ball(
    q: NDArray[np.float64], center: NDArray[np.float64], radius: float
) -> NDArray[np.float64]:
    """The point of the closed ball B(center, radius) nearest q (q outside it), pulled inside by
    1e-9 of the radius so that rounding cannot put it on the far side of the boundary."""
    offset = q - center
    return center + offset * (radius * (1.0 - 1e-9) / float(np.linalg.norm(offset)))


def _gradient(
    walker: Walker,
    q: NDArray[np.float64],
    n_done: int,
    planner: PlannerSettings,
    deadline: float | None = None,
) -> tuple[Estimate, NDArray[np.float64] | None, _Cost]:
    """Unit gradient direction at q.

    Adds walks to a zero or uncertain estimate up to ``planner.max_walks``, then redraws a zero or
    non-finite one from fresh streams a bounded number of times. Returns the last estimate, the
    direction (None if no usable one was found) and what it cost; ``cost.timed_out`` when the
    deadline (``time.monotonic()`` [s]) passed inside an estimate.
    """
    t0 = time.perf_counter()
    walk = walker.settings
    budget = max(planner.max_walks or walk.n_walks, walk.n_walks)
    cost = _Cost()
    for _ in range(planner.gradient_retries + 1):
        est = None
        while est is None or est.stats.n_walks < budget:
            # Disjoint walk ranges: every batch of a plan draws fresh, reproducible streams.
            offset = (n_done + cost.batches) * walk.n_walks
            steps_before = 0 if est is None else est.stats.total_steps
            try:
                with warnings.catch_warnings():
                    # Heavy-tailed steps show in direction_se; a warning per step would drown
                    # the user.
                    warnings.simplefilter("ignore", WosmanipWarning)
                    est = walker.estimate(q, walk_offset=offset, previous=est, deadline=deadline)
            except KeyboardInterrupt as exc:  # Ctrl-C: the caller counts the walks that ran
                cost.walks += int(getattr(exc, "walks_done", 0))
                cost.seconds = time.perf_counter() - t0
                exc.wos_cost = cost
                raise
            except TimeBudgetExceeded as exc:
                partial = est if exc.partial is None else exc.partial
                if partial is not None:
                    cost.walks += partial.stats.n_walks - (0 if est is None else est.stats.n_walks)
                    cost.queries += 1 + partial.stats.total_steps - steps_before
                cost.batches += 1
                cost.timed_out = True
                cost.seconds = time.perf_counter() - t0
                return partial, None, cost
            cost.batches += 1
            cost.walks += walk.n_walks
            cost.queries += 1 + est.stats.total_steps - steps_before
            norm = float(np.linalg.norm(est.gradient))
            usable = bool(np.isfinite(norm) and norm > 0)
            if usable and est.direction_se <= planner.target_direction_se:
                break
        if usable:
            cost.seconds = time.perf_counter() - t0
            return est, est.gradient / norm, cost
    cost.seconds = time.perf_counter() - t0
    return est, None, cost


@dataclasses.dataclass
class _Cost:
    """What one gradient cost: walk batches, walks, distance queries, seconds."""

    batches: int = 0
    walks: int = 0
    queries: int = 0
    seconds: float = 0.0
    timed_out: bool = False

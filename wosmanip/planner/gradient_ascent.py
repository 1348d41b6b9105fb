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

from .._validate import as_point
from ..domains.box import Box
from ..errors import InvalidInputError, WosmanipWarning
from ..pde import GoalBall, GoalModel
from ..walk.engine import DistanceLike, Estimate, _clearance_checked, estimate
from ..walk.settings import WalkSettings
from .result import PlanResult, PlanStatus
from .settings import PlannerSettings

__all__ = ["plan", "planning_radius"]

log = logging.getLogger(__name__)


def planning_radius(domain: DistanceLike, q: NDArray[np.float64], box: Box | None) -> float:
    """Safe radius for stepping: min(obstacle clearance, distance to every box face), [rad].

    Unlike the walk's radius it counts reflecting faces too: the path must stay inside the limits.
    """
    clearance = domain.clearance if hasattr(domain, "clearance") else domain
    d = float(_clearance_checked(clearance, q[None, :])[0])
    if box is not None:
        d = min(d, float(box.face_distance(q, absorbing_only=False)))
    return d


def _check_configuration(
    domain: DistanceLike, q: ArrayLike, name: str, dim: int | None, box: Box | None
) -> tuple[NDArray[np.float64], float]:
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
    d = planning_radius(domain, q, box)
    if not d > 0:
        raise InvalidInputError(
            f"{name} = {np.round(q, 4).tolist()} is in collision or on the "
            f"boundary (clearance {d:.3g} <= 0)",
            name=name,
            value=q,
        )
    return q, d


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
) -> PlanResult:
    """Plan from ``start`` to the goal by following the WoS gradient of u.

    Args:
        domain: the free configuration space (``clearance(points)``, optionally compiled).
        start: start configuration, shape (n,), [rad].
        goal: ``PointSource`` (the paper's model) or ``GoalBall`` (one or several goals).
        walk: walk settings of every gradient estimate; each estimate draws fresh random streams.
        planner: step and stopping settings.
        box: joint limits; their kind (absorbing or reflecting) is the PDE boundary condition.
        metadata: free-form context stored in the result (robot, scene, distance backend).

    Returns:
        The result; ``status`` says whether the goal was reached, and ``reason`` why not.

    Raises:
        InvalidInputError: a start or goal in collision, outside the limits, or of the wrong size.
    """
    walk = WalkSettings() if walk is None else walk
    planner = PlannerSettings() if planner is None else planner
    dim = getattr(domain, "dim", None)
    q, d = _check_configuration(domain, start, "start", dim, box)
    n = q.shape[0]
    goals = np.asarray(goal.centers, dtype=float)
    if goals.shape[1] != n:
        raise InvalidInputError(
            f"goal has dimension {goals.shape[1]}, expected {n} (that of start)",
            name="goal",
            value=goal,
        )
    for j, g in enumerate(goals):
        _check_configuration(domain, g, f"goal[{j}]" if len(goals) > 1 else "goal", n, box)

    waypoints, radii = [q.copy()], [d]
    grads, grad_se, dir_se = [], [], []
    goal_dist = [float(np.min(np.linalg.norm(goals - q, axis=1)))]
    n_walks = 0
    n_queries = 1 + len(goals)
    n_estimates = 0
    t_start = time.perf_counter()
    t_walks = 0.0
    status, reason, goal_index = PlanStatus.MAX_STEPS, "", -1

    bar = tqdm(total=planner.max_steps, disable=not planner.progress, unit="step", leave=False)
    try:
        for step in range(planner.max_steps):
            dists = np.linalg.norm(goals - q, axis=1)
            j = int(np.argmin(dists))
            if dists[j] < d:
                waypoints.append(goals[j].copy())
                radii.append(planning_radius(domain, goals[j], box))
                n_queries += 1
                status, goal_index = PlanStatus.REACHED, j
                reason = f"goal {j} entered the safe ball after {step} steps"
                break
            elapsed = time.perf_counter() - t_start
            if elapsed > planner.time_budget:
                status = PlanStatus.TIMEOUT
                reason = f"time budget {planner.time_budget:g} s spent after {step} steps"
                break

            if isinstance(goal, GoalBall) and dists[j] <= goal.radius:
                # Inside the goal set u is constant; head for its centre, still within d.
                direction = (goals[j] - q) / dists[j]
                est = None
            else:
                est, direction, cost = _gradient(domain, q, goal, walk, box, n_estimates, planner)
                n_estimates += cost.batches
                n_walks += cost.walks
                n_queries += cost.queries
                t_walks += cost.seconds
                tries = cost.batches
                if direction is None:
                    status = PlanStatus.NO_GRADIENT
                    reason = (
                        f"gradient estimate zero or non-finite at step {step} after "
                        f"{tries} draws (q = {np.round(q, 4).tolist()})"
                    )
                    break
            s = min(planner.step_max, planner.step_fraction * d)
            q = q + s * direction
            d = planning_radius(domain, q, box)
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
            bar.set_postfix(dist=f"{goal_dist[-1]:.3f}", radius=f"{d:.3f}")
            if _stalled(goal_dist, planner.stall_window, planner.stall_tolerance):
                status = PlanStatus.STALLED
                reason = (
                    f"distance to the goal did not improve by {planner.stall_tolerance:g} "
                    f"over {planner.stall_window} steps (best {min(goal_dist):.4f})"
                )
                break
        else:
            reason = f"{planner.max_steps} steps without reaching the goal (distance {goal_dist[-1]:.4f})"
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
        metadata=dict(metadata or {}),
    )


def _gradient(
    domain: DistanceLike,
    q: NDArray[np.float64],
    goal: GoalModel,
    walk: WalkSettings,
    box: Box | None,
    n_done: int,
    planner: PlannerSettings,
) -> tuple[Estimate, NDArray[np.float64] | None, _Cost]:
    """Unit gradient direction at q.

    Adds walks to a zero or uncertain estimate up to ``planner.max_walks``, then redraws a zero or
    non-finite one from fresh streams a bounded number of times. Returns the last estimate, the
    direction (None if no usable one was found) and what it cost.
    """
    t0 = time.perf_counter()
    budget = max(planner.max_walks or walk.n_walks, walk.n_walks)
    cost = _Cost()
    for _ in range(planner.gradient_retries + 1):
        est = None
        while est is None or est.stats.n_walks < budget:
            # Disjoint walk ranges: every batch of a plan draws fresh, reproducible streams.
            offset = (n_done + cost.batches) * walk.n_walks
            steps_before = 0 if est is None else est.stats.total_steps
            with warnings.catch_warnings():
                # Heavy-tailed steps show in direction_se; a warning per step would drown the user.
                warnings.simplefilter("ignore", WosmanipWarning)
                est = estimate(domain, q, goal, walk, box=box, walk_offset=offset, previous=est)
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

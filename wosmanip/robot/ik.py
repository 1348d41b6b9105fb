"""Inverse kinematics on Pinocchio: damped least squares from many seeds, inside the joint limits.

``solve_ik(robot, goal)`` runs a damped-least-squares (Levenberg-Marquardt) iteration from the
given seeds (say, the start) and from ``IKSettings.n_seeds`` configurations drawn uniformly in
the joint box, keeps every run that ends within the goal's tolerances, and merges runs that
ended at the same configuration. A 7-DoF arm has a one-parameter family of solutions per pose
(and several families), so the seeds find distinct goal configurations; the planner keeps the
collision-free ones as its goal set (``wosmanip.planning``).

Why our own solver rather than pink: pink (pin-pink) solves one differential-IK step as a
quadratic program over weighted tasks and limits, through qpsolvers and a QP backend. Reaching a
single pose from many seeds needs none of its task stacking; it needs the iteration, a
convergence test against MoveIt-style tolerances and box limits, which here are a clip (the
box is the whole constraint set). Writing the iteration takes ~60 lines on Pinocchio, which is
already a dependency; pink would add two dependencies and still leave the multi-start loop,
the convergence test and the deduplication to us.

The step: with e = log6(T_frame^-1 T_target) (a twist in the frame, [m] and [rad]) and
J_e = Jlog6 · J_frame (6 x n, LOCAL), dq = J_e^T (J_e J_e^T + λ I)^-1 e, its norm capped at
``max_step``, then q is clipped into the joint box. Clipping at an active limit may stall a
run; the other seeds cover for it.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from .._validate import positive, positive_int
from ..errors import InvalidInputError
from ..pose import PoseGoal, orientation_error
from .model import Robot

__all__ = ["IKResult", "IKSettings", "pose_residual", "resolve_goal_frame", "solve_ik"]

log = logging.getLogger(__name__)


@dataclass(frozen=True, kw_only=True)
class IKSettings:
    """Settings of the multi-start damped-least-squares IK.

    Attributes:
        n_seeds: random seeds drawn uniformly in the joint box, besides the given seeds.
        max_iterations: iterations per seed.
        damping: λ of the damped least squares [m² and rad², per twist component], > 0.
        max_step: largest joint step per iteration [rad], > 0.
        precision: a run stops once every error is below this fraction of its tolerance.
        distinct: solutions closer than this in joint space are one solution [rad].
        seed: random seed of the drawn seeds.
    """

    n_seeds: int = 64
    max_iterations: int = 200
    damping: float = 1e-6
    max_step: float = 0.5
    precision: float = 1e-3
    distinct: float = 1e-2
    seed: int = 0

    def __post_init__(self) -> None:
        positive_int(self.n_seeds, "n_seeds", minimum=0)
        positive_int(self.max_iterations, "max_iterations")
        positive(self.damping, "damping")
        positive(self.max_step, "max_step")
        positive(self.precision, "precision")
        positive(self.distinct, "distinct")
        positive_int(self.seed, "seed", minimum=0)


@dataclass(frozen=True)
class IKResult:
    """What the seeds found.

    Attributes:
        solutions: (k, n) distinct configurations within the tolerances, in the order found
            (the given seeds first) [rad].
        position_errors: (k,) distance of the frame origin to the target at each [m].
        orientation_errors: (k,) rotation angle between the frame and the target at each [rad].
        frame: the frame solved for.
        n_seeds: runs made.
        n_converged: runs that ended within the tolerances (before merging).
        best: (n,) the configuration of the smallest residual over all runs [rad].
        best_position_error: its position error [m].
        best_orientation_error: its rotation angle [rad].
        seconds: wall-clock time [s].
        timed_out: the deadline passed before every seed ran (``n_seeds`` counts those that
            did).
    """

    solutions: NDArray[np.float64]
    position_errors: NDArray[np.float64]
    orientation_errors: NDArray[np.float64]
    frame: str
    n_seeds: int
    n_converged: int
    best: NDArray[np.float64]
    best_position_error: float
    best_orientation_error: float
    seconds: float
    timed_out: bool = False


def resolve_goal_frame(robot: Robot, goal: PoseGoal) -> tuple[str, int]:
    """The frame a goal places (its own, else the robot's end-effector frame) and its id.

    Raises:
        InvalidInputError: no frame and no end-effector frame, an unknown frame (the message
            lists the robot's body frames), or a reference frame that is not the root.
    """
    from ..scene.moveit import DEFAULT_WORLD_FRAMES

    frame = goal.frame or robot.ee_frame
    if frame is None:
        raise InvalidInputError(
            f"robot {robot.name!r} has no end-effector frame; name the goal frame",
            name="frame",
            value=None,
        )
    if not robot.model.existFrame(frame):
        bodies = [f.name for f in robot.model.frames if f.type == pin.FrameType.BODY]
        raise InvalidInputError(
            f"robot {robot.name!r} has no frame {frame!r} for the goal pose; its links are "
            f"{bodies} (and {robot.ee_frame!r} is its end-effector frame)",
            name="frame",
            value=frame,
        )
    root = robot.model.frames[1].name if len(robot.model.frames) > 1 else "universe"
    accepted = ("", "universe", root, *DEFAULT_WORLD_FRAMES)
    if goal.reference_frame is not None and goal.reference_frame not in accepted:
        raise InvalidInputError(
            f"goal pose is given in frame {goal.reference_frame!r}; only the robot's root "
            f"frame is supported: one of {sorted(set(accepted) - {''})} or empty",
            name="reference_frame",
            value=goal.reference_frame,
        )
    return frame, int(robot.model.getFrameId(frame))


def pose_residual(robot: Robot, q: ArrayLike, goal: PoseGoal) -> tuple[float, NDArray[np.float64]]:
    """Position error [m] and orientation error components (3,) [rad] of ``goal`` at ``q``,
    measured as the goal's tolerances are (``wosmanip.pose``), by forward kinematics."""
    _, fid = resolve_goal_frame(robot, goal)
    placement = robot.forward(q).oMf[fid]
    dp = float(np.linalg.norm(placement.translation - goal.position))
    return dp, orientation_error(placement.rotation, goal.rotation, goal.orientation_error)


def solve_ik(
    robot: Robot,
    goal: PoseGoal,
    *,
    seeds: ArrayLike | None = None,
    settings: IKSettings | None = None,
    deadline: float | None = None,
) -> IKResult:
    """Every distinct joint configuration that places the goal's frame at its pose.

    Args:
        robot: the robot; only its planning joints move.
        goal: the pose, its frame and tolerances.
        seeds: (m, n) or (n,) configurations to start from first (e.g. the start) [rad];
            clipped into the joint box.
        settings: IK settings.
        deadline: a ``time.monotonic()`` time [s] after which no further seed is started (a
            plan's time budget); None: every seed runs.

    Returns:
        The solutions within the tolerances and the best residual over all runs.

    Raises:
        InvalidInputError: an unknown frame, a reference frame other than the root, or seeds
            of the wrong shape.
    """
    settings = IKSettings() if settings is None else settings
    t0 = time.perf_counter()
    frame, fid = resolve_goal_frame(robot, goal)
    lo, hi = robot.lower, robot.upper
    given = np.zeros((0, robot.dim)) if seeds is None else np.atleast_2d(np.asarray(seeds, float))
    if given.shape[1] != robot.dim or not np.all(np.isfinite(given)):
        raise InvalidInputError(
            f"IK seeds must be finite with {robot.dim} joint values each, got shape {given.shape}",
            name="seeds",
            value=seeds,
        )
    rng = np.random.default_rng(settings.seed)

    def seeds_in_order():
        """The given seeds, then the drawn ones, drawn in chunks as they are needed (the same
        values as one draw of all: the generator fills rows in order), clipped into the box."""
        yield from np.clip(given, lo, hi)
        left = settings.n_seeds
        while left > 0:
            m = min(left, 4096)
            yield from np.clip(lo + rng.random((m, robot.dim)) * (hi - lo), lo, hi)
            left -= m

    n_starts = len(given) + settings.n_seeds

    target = pin.SE3(goal.rotation, goal.position)
    data = robot.model.createData()
    stop_p = settings.precision * goal.position_tolerance
    stop_o = settings.precision * goal.orientation_tolerance
    found, perr, oerr = [], [], []
    best_q, best = None, (np.inf, np.inf, np.inf)
    n_conv = 0
    n_run = 0
    for q0 in seeds_in_order():
        if best_q is None:
            best_q = q0
        if deadline is not None and n_run and time.monotonic() >= deadline:
            break
        n_run += 1
        q, dp, do = _descend(robot, data, fid, target, goal, q0, settings, stop_p, stop_o)
        score = dp / goal.position_tolerance + float(
            np.max(np.abs(do) / goal.orientation_tolerance)
        )
        angle = float(np.linalg.norm(orientation_error(_rot(robot, data, fid, q), goal.rotation)))
        if score < best[0]:
            best_q, best = q, (score, dp, angle)
        if dp <= goal.position_tolerance and np.all(np.abs(do) <= goal.orientation_tolerance):
            n_conv += 1
            if not found or np.min(np.linalg.norm(np.array(found) - q, axis=1)) > settings.distinct:
                found.append(q)
                perr.append(dp)
                oerr.append(angle)
    seconds = time.perf_counter() - t0
    log.info("IK for %s: %d of %d runs converged, %d distinct, %.2f s", frame, n_conv,
             n_run, len(found), seconds)  # fmt: skip
    return IKResult(
        solutions=np.array(found, dtype=float).reshape(-1, robot.dim),
        position_errors=np.array(perr, dtype=float),
        orientation_errors=np.array(oerr, dtype=float),
        frame=frame,
        n_seeds=n_run,
        n_converged=n_conv,
        best=np.asarray(best_q, dtype=float),
        best_position_error=float(best[1]),
        best_orientation_error=float(best[2]),
        seconds=seconds,
        timed_out=n_run < n_starts,
    )


def _rot(robot: Robot, data: pin.Data, fid: int, q: NDArray[np.float64]) -> NDArray[np.float64]:
    pin.forwardKinematics(robot.model, data, robot.configuration(q))
    return pin.updateFramePlacement(robot.model, data, fid).rotation


#: A run that has not halved its error over this many iterations has stalled (a limit, a
#: singularity or a far basin): it stops, and the other seeds cover for it.
_STALL_WINDOW = 25


def _descend(robot, data, fid, target, goal, q0, settings, stop_p, stop_o):
    """One damped-least-squares run; returns (q, position error [m], orientation error (3,)).

    The loop measures the orientation by the rotation vector (``pin.log3``, cheap); the
    returned error is measured as the goal asks (``orientation_error``).
    """
    model, cols = robot.model, robot.v_index
    lo, hi = robot.lower, robot.upper
    full = robot.configuration(q0)
    q = full[robot.q_index]  # a view would alias: q is copied below on every step
    eye = settings.damping * np.eye(6)
    r_target_t = goal.rotation.T
    history: list[float] = []
    for _ in range(settings.max_iterations):
        pin.computeJointJacobians(model, data, full)  # forward kinematics and joint Jacobians
        placement = pin.updateFramePlacement(model, data, fid)
        dp = float(np.linalg.norm(placement.translation - goal.position))
        do = np.abs(pin.log3(r_target_t @ placement.rotation))
        if dp <= stop_p and np.all(do <= stop_o):
            break
        history.append(
            dp / goal.position_tolerance + float(np.max(do / goal.orientation_tolerance))
        )
        if len(history) > _STALL_WINDOW and history[-1] > 0.5 * history[-1 - _STALL_WINDOW]:
            break
        to_target = placement.actInv(target)
        err = pin.log6(to_target).vector
        jac = pin.Jlog6(to_target.inverse()) @ pin.getFrameJacobian(model, data, fid, pin.LOCAL)
        jac = jac[:, cols]
        dq = jac.T @ np.linalg.solve(jac @ jac.T + eye, err)
        norm = float(np.linalg.norm(dq))
        if norm > settings.max_step:
            dq *= settings.max_step / norm
        q = np.clip(q + dq, lo, hi)
        full[robot.q_index] = q
    pin.forwardKinematics(model, data, full)
    placement = pin.updateFramePlacement(model, data, fid)
    dp = float(np.linalg.norm(placement.translation - goal.position))
    return (
        q.copy(),
        dp,
        orientation_error(placement.rotation, goal.rotation, goal.orientation_error),
    )

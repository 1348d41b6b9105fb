"""The goal model of a plan and what the guided strategy plans with besides its domain: the
finer cover of its certificate and the retreat guides of its escape chains."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..errors import InvalidInputError
from ..pde import GoalBall, GoalModel, PointSource
from ..planner import PlannerSettings
from .settings import GOAL_MODELS

if TYPE_CHECKING:
    from ..domains.base import Domain
    from ..robot.model import Robot


def _goal_model(
    goals: np.ndarray,
    model: str,
    radius: float,
    start: np.ndarray,
    robot: Robot,
    strategy: str = "ascent",
) -> GoalModel:
    """The goal model; ``strategy`` "ascent" also refuses a goal ball that holds the start or
    outgrows the joint box (``check_goal_radius``). The guided planner ends exactly at the
    ball's centre along a certified guide, so the radius does not decide where it goes."""
    # Checked with either model: a bad radius is a typo even where the point source ignores it.
    if not (np.isfinite(float(radius)) and float(radius) > 0):
        raise InvalidInputError(
            f"goal_radius must be a finite number > 0 [rad], got {radius!r}",
            name="goal_radius",
            value=radius,
        )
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
        if strategy == "ascent":
            check_goal_radius(radius, start, goals, robot.lower, robot.upper)
        return GoalBall(goals, radius)
    raise InvalidInputError(
        f"unknown goal model {model!r}; choose one of {list(GOAL_MODELS)}",
        name="goal_model",
        value=model,
    )


def check_goal_radius(
    radius: float,
    start: np.ndarray,
    goals: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
) -> None:
    """Refuse a goal ball that cannot be planned to honestly.

    A ball that holds the start leaves nothing to plan (u is constant on it, so the walks carry
    no direction), and one wider than the joint box along some axis no longer marks a goal.

    Args:
        radius: goal-ball radius [rad].
        start: (n,) start [rad]; goals: (k, n) goal centres [rad].
        lower, upper: (n,) joint limits [rad].

    Raises:
        InvalidInputError: naming the radius and the bound it breaks.
    """
    radius = float(radius)
    if not (np.isfinite(radius) and radius > 0):
        raise InvalidInputError(
            f"goal_radius must be a finite number > 0 [rad], got {radius!r}",
            name="goal_radius",
            value=radius,
        )
    gap = float(np.min(np.linalg.norm(goals - start, axis=1)))
    if radius >= gap:
        raise InvalidInputError(
            f"goal_radius {radius:g} rad holds the start ({gap:.4g} rad from the goal): the goal "
            f"ball must not contain the start; use a radius below {gap:.4g}",
            name="goal_radius",
            value=radius,
        )
    widths = np.asarray(upper, float) - np.asarray(lower, float)
    narrow = float(np.min(widths))
    if 2.0 * radius > narrow:
        raise InvalidInputError(
            f"goal_radius {radius:g} rad is wider than the joint box (its narrowest joint range "
            f"is {narrow:.4g} rad): use a radius of at most {narrow / 2:.4g}",
            name="goal_radius",
            value=radius,
        )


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

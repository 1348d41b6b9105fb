"""Pose goals: where a robot frame must go, with the tolerances of a MoveIt goal.

A ``PoseGoal`` is plain data: a position [m] and a unit quaternion (x, y, z, w) in the robot's
root frame (MoveIt's planning frame; wosmanip accepts only the identity virtual joint, so the
world and the root frame coincide), the frame that must reach it, and tolerances. It comes from
``wosmanip plan --goal-pose``, from a MoveIt request's position and orientation constraints
(``wosmanip.scene.request``) or from code; ``wosmanip.robot.ik`` solves it and
``wosmanip.planning.plan_robot(..., goal_pose=...)`` plans to the collision-free solutions.

Tolerances follow MoveIt's constraints: the frame origin must lie within ``position_tolerance``
[m] of the target (a sphere region), and each component of the orientation error of the frame in
the target's axes must lie within ``orientation_tolerance`` [rad]: the rotation vector
(MoveIt's ``parameterization: 1``) or the intrinsic XYZ Euler angles (``parameterization: 0``,
MoveIt's default) of R_target^T R.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ._validate import unit_quaternion
from .errors import InvalidInputError

__all__ = [
    "DEFAULT_ORIENTATION_TOLERANCE",
    "DEFAULT_POSITION_TOLERANCE",
    "ORIENTATION_ERRORS",
    "PoseGoal",
    "orientation_error",
]

#: Default position tolerance [m] (MoveIt's ``goal_position_tolerance`` default).
DEFAULT_POSITION_TOLERANCE = 1e-4
#: Default orientation tolerance per axis [rad] (MoveIt's ``goal_orientation_tolerance``).
DEFAULT_ORIENTATION_TOLERANCE = 1e-3
#: How an orientation error is measured: MoveIt's parameterizations 1 and 0.
ORIENTATION_ERRORS = ("rotation_vector", "xyz_euler")


@dataclass(frozen=True, kw_only=True)
class PoseGoal:
    """A target pose for one robot frame.

    Attributes:
        position: (3,) target position of the frame origin in the robot's root frame [m].
        quaternion: (4,) target orientation (x, y, z, w); a near-unit quaternion (norm within
            ``wosmanip._validate.QUATERNION_TOLERANCE`` of 1) is normalized, anything else
            (a zero quaternion included) is refused.
        frame: the robot frame that must reach the pose (MoveIt's ``link_name``); None: the
            robot's end-effector frame (Panda ``panda_hand_tcp``).
        reference_frame: the frame the pose is given in; None, "" or a world frame name
            (``wosmanip.scene.DEFAULT_WORLD_FRAMES``, or the robot's root link).
        position_tolerance: radius of the ball the frame origin must reach [m], > 0.
        orientation_tolerance: (3,) bound on each component of the orientation error [rad],
            > 0 (a number is used for all three axes).
        orientation_error: "rotation_vector" or "xyz_euler" (``ORIENTATION_ERRORS``).
    """

    position: NDArray[np.float64]
    quaternion: NDArray[np.float64]
    frame: str | None = None
    reference_frame: str | None = None
    position_tolerance: float = DEFAULT_POSITION_TOLERANCE
    orientation_tolerance: Any = DEFAULT_ORIENTATION_TOLERANCE
    orientation_error: str = "rotation_vector"

    def __post_init__(self) -> None:
        position = _finite_vector(self.position, 3, "goal pose position [x, y, z]")
        quaternion = np.array(unit_quaternion(self.quaternion, "goal pose quaternion"))
        tol = float(_positive(self.position_tolerance, "position tolerance [m]"))
        otol = np.broadcast_to(np.asarray(self.orientation_tolerance, dtype=float), (3,)).copy()
        for v in otol:
            _positive(v, "orientation tolerance [rad]")
        if self.orientation_error not in ORIENTATION_ERRORS:
            raise InvalidInputError(
                f"orientation_error must be one of {list(ORIENTATION_ERRORS)}, got "
                f"{self.orientation_error!r}",
                name="orientation_error",
                value=self.orientation_error,
            )
        if self.frame is not None and (not isinstance(self.frame, str) or not self.frame):
            raise InvalidInputError(
                f"goal frame must be a nonempty frame name, got {self.frame!r}",
                name="frame",
                value=self.frame,
            )
        for arr in (position, quaternion, otol):
            arr.flags.writeable = False
        object.__setattr__(self, "position", position)
        object.__setattr__(self, "quaternion", quaternion)
        object.__setattr__(self, "position_tolerance", tol)
        object.__setattr__(self, "orientation_tolerance", otol)

    @property
    def rotation(self) -> NDArray[np.float64]:
        """(3, 3) target rotation, frame axes in root coordinates."""
        from scipy.spatial.transform import Rotation

        return Rotation.from_quat(self.quaternion).as_matrix()

    def with_frame(self, frame: str) -> PoseGoal:
        """The same goal for a named frame."""
        import dataclasses

        return dataclasses.replace(self, frame=frame)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready description (for a result's metadata)."""
        return {
            "frame": self.frame,
            "reference_frame": self.reference_frame,
            "position": self.position.tolist(),
            "quaternion": self.quaternion.tolist(),
            "position_tolerance": self.position_tolerance,
            "orientation_tolerance": self.orientation_tolerance.tolist(),
            "orientation_error": self.orientation_error,
        }


def orientation_error(
    rotation: NDArray[np.float64], target: NDArray[np.float64], kind: str = "rotation_vector"
) -> NDArray[np.float64]:
    """Orientation error of ``rotation`` against ``target``, in the target's axes.

    Args:
        rotation: (3, 3) the frame's rotation in root coordinates.
        target: (3, 3) the target rotation.
        kind: "rotation_vector" (log of R_target^T R) or "xyz_euler" (its intrinsic XYZ angles).

    Returns:
        (3,) the error components [rad].
    """
    from scipy.spatial.transform import Rotation

    diff = Rotation.from_matrix(np.asarray(target).T @ np.asarray(rotation))
    return diff.as_rotvec() if kind == "rotation_vector" else diff.as_euler("XYZ")


def _finite_vector(value: Any, n: int, what: str) -> NDArray[np.float64]:
    try:
        arr = np.array(value, dtype=float).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(
            f"{what} must be {n} numbers, got {value!r}", name=what, value=value
        ) from exc
    if arr.shape != (n,) or not np.all(np.isfinite(arr)):
        raise InvalidInputError(
            f"{what} must be {n} finite numbers, got {np.asarray(value).tolist()}",
            name=what,
            value=value,
        )
    return arr


def _positive(value: Any, what: str) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(
            f"{what} must be a number > 0, got {value!r}", name=what, value=value
        ) from exc
    if not (np.isfinite(v) and v > 0):
        raise InvalidInputError(
            f"{what} must be a finite number > 0, got {value!r}", name=what, value=value
        )
    return v

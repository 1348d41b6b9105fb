"""Trajectory files: MoveIt ``moveit_msgs/RobotTrajectory`` YAML and CSV.

The YAML is the message as ROS 2 writes it (``ros2 topic echo`` style)::

    joint_trajectory:
      header: {frame_id: panda_link0}
      joint_names: [panda_joint1, ..., panda_joint7]
      points:
        - positions: [...]           # [rad]
          velocities: [...]          # [rad/s]
          accelerations: [...]       # [rad/s²]
          effort: []
          time_from_start: {sec: 0, nanosec: 10000000}
    multi_dof_joint_trajectory: {header: {frame_id: panda_link0}, joint_names: [], points: []}

``read_moveit_yaml`` also takes ROS 1's ``{secs, nsecs}``. Times are whole nanoseconds (the
message's resolution); positions, velocities and accelerations are written with full double
precision. The CSV has one row per sample: ``time_from_start`` [s], then the positions,
velocities and accelerations of each joint (``<joint>_position`` ...).
"""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from ..errors import InvalidInputError
from .core import Trajectory

__all__ = ["read_moveit_yaml", "trajectory_yaml_dict", "write_csv", "write_moveit_yaml"]


def trajectory_yaml_dict(trajectory: Trajectory, frame_id: str = "") -> dict[str, Any]:
    """The ``RobotTrajectory`` message of a trajectory, as plain data.

    Args:
        trajectory: the trajectory.
        frame_id: the header frame (the robot's root frame).
    """
    points = []
    for t, q, v, a in zip(
        trajectory.times,
        trajectory.positions,
        trajectory.velocities,
        trajectory.accelerations,
        strict=True,
    ):
        ns = round(float(t) * 1e9)
        points.append(
            {
                # + 0.0 writes a negative zero as 0.0
                "positions": [float(x) + 0.0 for x in q],
                "velocities": [float(x) + 0.0 for x in v],
                "accelerations": [float(x) + 0.0 for x in a],
                "effort": [],
                "time_from_start": {"sec": ns // 1_000_000_000, "nanosec": ns % 1_000_000_000},
            }
        )
    header = {"frame_id": frame_id}
    return {
        "joint_trajectory": {
            "header": header,
            "joint_names": list(trajectory.joint_names),
            "points": points,
        },
        "multi_dof_joint_trajectory": {"header": dict(header), "joint_names": [], "points": []},
    }


def write_moveit_yaml(trajectory: Trajectory, path: str | Path, frame_id: str = "") -> Path:
    """Write a trajectory as a MoveIt ``RobotTrajectory`` YAML file (module docstring).

    Raises:
        InvalidInputError: the file cannot be written.
    """
    path = Path(path)
    text = yaml.safe_dump(
        trajectory_yaml_dict(trajectory, frame_id), sort_keys=False, default_flow_style=None
    )
    return _write(path, text)


def read_moveit_yaml(
    path: str | Path, *, velocity_limits: Any, acceleration_limits: Any
) -> Trajectory:
    """Read a ``RobotTrajectory`` YAML file: joint names, and per point the positions,
    velocities, accelerations and time.

    Args:
        path: the file.
        velocity_limits: (n,) limits to attach [rad/s] (the message carries none), e.g. the
            robot's, so that ``Trajectory.limit_excess`` checks the file against them.
        acceleration_limits: (n,) [rad/s²].

    Raises:
        InvalidInputError: unreadable file, invalid YAML, or a malformed message (the message
            names the point and the field).
    """
    path = Path(path)
    try:
        doc = yaml.safe_load(path.read_text())
    except OSError as exc:
        raise InvalidInputError(f"cannot read {path}: {exc.strerror}", name="path") from exc
    except yaml.YAMLError as exc:
        raise InvalidInputError(f"{path} is not valid YAML: {exc}", name="path") from exc
    jt = doc.get("joint_trajectory") if isinstance(doc, dict) else None
    if not isinstance(jt, dict):
        raise InvalidInputError(
            f"{path}: expected a RobotTrajectory with a 'joint_trajectory' mapping",
            name="joint_trajectory",
            value=None,
        )
    names = jt.get("joint_names")
    points = jt.get("points")
    if not isinstance(names, list) or not names or not isinstance(points, list) or not points:
        raise InvalidInputError(
            f"{path}: joint_trajectory needs nonempty 'joint_names' and 'points'",
            name="joint_trajectory",
            value=None,
        )
    n = len(names)
    rows: dict[str, list[list[float]]] = {"positions": [], "velocities": [], "accelerations": []}
    times = []
    for i, p in enumerate(points):
        where = f"{path}: joint_trajectory.points[{i}]"
        if not isinstance(p, dict):
            raise InvalidInputError(f"{where} must be a mapping", name="points", value=p)
        for key, out in rows.items():
            values = p.get(key)
            if not isinstance(values, list) or len(values) != n:
                raise InvalidInputError(
                    f"{where}: field {key!r} must hold {n} numbers (one per joint), got {values!r}",
                    name=key,
                    value=values,
                )
            out.append([float(x) for x in values])
        times.append(_seconds(p.get("time_from_start"), where))
    return Trajectory(
        joint_names=tuple(str(x) for x in names),
        times=np.array(times),
        positions=np.array(rows["positions"]),
        velocities=np.array(rows["velocities"]),
        accelerations=np.array(rows["accelerations"]),
        velocity_limits=velocity_limits,
        acceleration_limits=acceleration_limits,
        waypoint_times=np.array(times[:1]),
        method="moveit_yaml",
    )


def _seconds(value: Any, where: str) -> float:
    if isinstance(value, dict):
        for sec, nsec in (("sec", "nanosec"), ("secs", "nsecs")):
            if sec in value:
                return int(value[sec]) + int(value.get(nsec, 0)) * 1e-9
    raise InvalidInputError(
        f"{where}: field 'time_from_start' must be {{sec, nanosec}} (or {{secs, nsecs}}), got "
        f"{value!r}",
        name="time_from_start",
        value=value,
    )


def write_csv(trajectory: Trajectory, path: str | Path) -> Path:
    """Write a trajectory as CSV: ``time_from_start`` [s], then each joint's position,
    velocity and acceleration columns.

    Raises:
        InvalidInputError: the file cannot be written.
    """
    path = Path(path)
    names = trajectory.joint_names
    header = ["time_from_start"] + [
        f"{j}_{kind}" for kind in ("position", "velocity", "acceleration") for j in names
    ]
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with path.open("w", newline="") as fh:
            writer = csv.writer(fh)
            writer.writerow(header)
            for t, q, v, a in zip(
                trajectory.times,
                trajectory.positions,
                trajectory.velocities,
                trajectory.accelerations,
                strict=True,
            ):
                writer.writerow([repr(float(x) + 0.0) for x in (t, *q, *v, *a)])
    except OSError as exc:
        raise InvalidInputError(
            f"cannot write {path}: {exc.strerror or exc}", name="path", value=str(path)
        ) from exc
    return path


def _write(path: Path, text: str) -> Path:
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    except OSError as exc:
        raise InvalidInputError(
            f"cannot write {path}: {exc.strerror or exc}", name="path", value=str(path)
        ) from exc
    return path

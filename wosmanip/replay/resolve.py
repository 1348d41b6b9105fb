"""What a replay shows, found and checked before anything is drawn.

A replay starts from a ``PlanResult`` or the path.json it was written to. This module reads it,
rebuilds its robot and scene from its metadata (through ``wosmanip.plan_metadata``, the reader that
``verify`` uses too, so both see the same robot and scene), or takes the ``robot=`` and ``scene=``
overrides, and checks the waypoints against the robot, the options, and the output path, so that a
bad input fails with one ``InvalidInputError`` before any geometry is built or any file written.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import InvalidInputError, WosmanipError
from ..plan_metadata import metadata_robot, metadata_scene
from ..planner.result import PlanResult
from ..robot import Robot, available_robots, load_robot
from ..scene import Scene

#: Values of ``write_replay``'s ``geometry`` argument.
GEOMETRY_KINDS = ("collision", "visual")


def read_result(result_or_path: PlanResult | str | Path) -> tuple[PlanResult, Path | None]:
    """The plan to show, and the folder its relative metadata paths may be next to.

    Args:
        result_or_path: a ``PlanResult``, or the path of a path.json.

    Returns:
        The result, and the folder of its path.json (None for a ``PlanResult`` given in code).

    Raises:
        InvalidInputError: a missing or corrupt path.json, or an argument of another type.
    """
    if isinstance(result_or_path, PlanResult):
        return result_or_path, None
    if isinstance(result_or_path, (str, Path)):
        path = Path(result_or_path)
        return PlanResult.from_json(path), path.resolve().parent
    raise InvalidInputError(
        "write_replay takes a PlanResult or the path of a path.json, got "
        f"{type(result_or_path).__name__}",
        name="result_or_path",
        value=result_or_path,
    )


def check_output(html_path: str | Path) -> Path:
    """The output path, checked before any work: writable, or creatable, as a file."""
    out = Path(html_path)

    def fail(why: str) -> InvalidInputError:
        return InvalidInputError(
            f"cannot write replay {str(out)!r}: {why}", name="html_path", value=str(out)
        )

    if out.is_dir():
        raise fail("it is a directory")
    if out.exists():
        if not os.access(out, os.W_OK):
            raise fail("permission denied")
        return out
    parent = out.parent
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent
    if not parent.is_dir():
        raise fail(f"{str(parent)!r} is not a directory")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise fail(f"permission denied in {str(parent)!r}")
    return out


def check_options(
    geometry: str, fps: float, duration: float | None, samples: int, max_triangles: int
) -> None:
    """Check ``write_replay``'s options (see there for their meaning and units).

    Raises:
        InvalidInputError: an unknown geometry kind, a non-positive or non-finite fps or
            duration, fewer than 3 safe-ball samples or fewer than 100 triangles.
    """
    if geometry not in GEOMETRY_KINDS:
        raise InvalidInputError(
            f"geometry must be one of {list(GEOMETRY_KINDS)}, got {geometry!r}",
            name="geometry",
            value=geometry,
        )
    for name, value, lo in (("fps", fps, 0.0), ("duration", duration, 0.0)):
        if value is None:
            continue
        ok = isinstance(value, (int, float)) and not isinstance(value, bool)
        if not ok or not math.isfinite(value) or value <= lo:
            raise InvalidInputError(
                f"{name} must be a finite number > {lo:g}, got {value!r}", name=name, value=value
            )
    for name, value, lo in (
        ("safe_ball_samples", samples, 3),
        ("max_triangles", max_triangles, 100),
    ):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < lo:
            raise InvalidInputError(
                f"{name} must be an integer >= {lo}, got {value!r}", name=name, value=value
            )


def resolve_robot(
    robot: Robot | str | Path | None,
    metadata: Mapping[str, Any],
    source_dir: Path | None,
    *,
    visual: bool,
) -> Robot:
    """The robot to draw: ``robot`` if given, else the one ``metadata["robot"]`` names.

    Args:
        robot: a ``Robot``, a robot name or a URDF path; None: ``metadata["robot"]``.
        metadata: the plan's ``PlanResult.metadata``.
        source_dir: the folder of the path.json, where relative paths are also tried.
        visual: whether the visual geometry is drawn (a ``Robot`` loaded without it is reloaded
            with it).

    Raises:
        InvalidInputError: an unknown robot, or one whose visual geometry cannot be loaded.
    """
    if isinstance(robot, Robot):
        return robot if not visual or robot.visual_model is not None else _with_visual(robot)
    meta = dict(metadata) if robot is None else {"robot": robot}
    return metadata_robot(meta, source_dir=source_dir, visual=visual)


def _with_visual(robot: Robot) -> Robot:
    """``robot`` reloaded with its visual geometry, the same joints locked at the same values."""
    key: str | Path = robot.name if robot.name in available_robots() else robot.urdf_path
    try:
        srdf = robot.srdf_path if robot.self_collision_source == "srdf" else None
        loaded = load_robot(key, visual=True, locked=dict(robot.locked), srdf=srdf,
                            group=robot.group, package_dirs=robot.package_dirs or None)  # fmt: skip
    except WosmanipError as exc:
        raise InvalidInputError(
            f"robot {robot.name!r} has no visual geometry and reloading it "
            f"failed ({exc}); load it with load_robot(..., visual=True)",
            name="robot",
            value=robot.name,
        ) from exc
    if loaded.model.nq != robot.model.nq or loaded.planning_joints != robot.planning_joints:
        raise InvalidInputError(
            f"robot {robot.name!r} has no visual geometry; load it with "
            "load_robot(..., visual=True)",
            name="robot",
            value=robot.name,
        )
    return loaded.attach(robot.attached) if robot.attached else loaded


def resolve_scene(
    scene: Scene | str | Path | None, metadata: Mapping[str, Any], source_dir: Path | None
) -> Scene:
    """The obstacles to draw: ``scene`` if given, else ``metadata["scene"]``, else none.

    Raises:
        InvalidInputError: a scene that cannot be found or read (see
            ``wosmanip.plan_metadata.metadata_scene``).
    """
    if isinstance(scene, Scene):
        return scene
    meta = metadata if scene is None else {"scene": scene}
    return metadata_scene(meta, source_dir=source_dir, required=False)


def check_waypoints(result: PlanResult, robot: Robot) -> NDArray[np.float64]:
    """The path's waypoints, checked against the robot.

    Returns:
        The waypoints, shape (k, robot.dim), k >= 1, [rad].

    Raises:
        InvalidInputError: no waypoints, a joint count other than the robot's planning joints,
            or non-finite values.
    """
    wp = np.asarray(result.waypoints, dtype=float)
    if wp.ndim != 2 or wp.shape[0] == 0:
        raise InvalidInputError(
            f"path has no waypoints (shape {wp.shape})", name="waypoints", value=wp.shape
        )
    if wp.shape[1] != robot.dim:
        raise InvalidInputError(
            f"path has {wp.shape[1]} joints, robot {robot.name} plans {robot.dim}",
            name="waypoints",
            value=wp.shape,
        )
    if not np.all(np.isfinite(wp)):
        raise InvalidInputError("path has non-finite waypoints", name="waypoints", value=None)
    return wp

"""Independent verification of a planned path with dense exact Coal queries.

The planner certifies its path against the distance function it planned with. ``verify_path``
does not trust that function: it rebuilds the robot and scene named in the path's metadata and
checks configurations spaced at most ``resolution`` apart along every segment with the exact Coal
distance (obstacles and, when available, allowed self-collision pairs).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .errors import InvalidInputError
from .planner.result import PlanResult

__all__ = ["VerifyReport", "verify_path"]


@dataclass(frozen=True)
class VerifyReport:
    """What the dense check found.

    Attributes:
        collision_free: no checked configuration is closer than ``tolerance`` to collision.
        min_clearance: smallest exact task-space clearance along the path, [m].
        where: configuration of the smallest clearance, shape (n,), [rad].
        segment: index of the segment holding it.
        pair: (robot geometry, obstacle or robot geometry) of the smallest clearance.
        n_checked: configurations checked.
        resolution: largest joint-space spacing between checked configurations, [rad].
        tolerance: clearance at or below which a configuration counts as in collision, [m].
        collisions: indices of the segments with a colliding configuration.
    """

    collision_free: bool
    min_clearance: float
    where: NDArray[np.float64]
    segment: int
    pair: tuple[str, str]
    n_checked: int
    resolution: float
    tolerance: float
    collisions: tuple[int, ...]

    def to_dict(self) -> dict[str, Any]:
        return {
            "collision_free": self.collision_free,
            "min_clearance": self.min_clearance,
            "where": self.where.tolist(),
            "segment": self.segment,
            "pair": list(self.pair),
            "n_checked": self.n_checked,
            "resolution": self.resolution,
            "tolerance": self.tolerance,
            "collisions": list(self.collisions),
        }


def _robot_and_scene(result: PlanResult):
    from .robot import load_robot
    from .scene import load_scene

    meta = result.metadata
    if "robot" not in meta:
        raise InvalidInputError("the path has no metadata['robot']: it was not planned for a robot"
                                " (plan with `wosmanip plan` or wosmanip.planning.plan_robot)",
                                name="path", value=None)  # fmt: skip
    robot = load_robot(meta["robot"], locked=meta.get("locked"))
    if robot.dim != result.dim:
        raise InvalidInputError(f"the path has {result.dim} joints but robot {robot.name!r} plans "
                                f"{robot.dim} ({list(robot.planning_joints)})", name="path",
                                value=result.dim)  # fmt: skip
    scene_file = meta.get("scene")
    if not scene_file:
        raise InvalidInputError("the path has no metadata['scene'] to verify against",
                                name="path", value=None)  # fmt: skip
    return robot, load_scene(Path(scene_file))


def verify_path(
    path: PlanResult | str | Path, *, resolution: float = 0.005, tolerance: float = 1e-6
) -> VerifyReport:
    """Re-check a path densely with exact Coal distances.

    Args:
        path: a ``PlanResult`` or the path of a path.json.
        resolution: largest joint-space spacing between checked configurations, [rad].
        tolerance: clearance at or below which a configuration is in collision, [m].

    Returns:
        The report; ``collision_free`` is the verdict.

    Raises:
        InvalidInputError: unreadable path, no robot/scene metadata, or a joint-count mismatch.
    """
    from .robot.distance import closest_pair

    result = path if isinstance(path, PlanResult) else PlanResult.from_json(path)
    if not resolution > 0:
        raise InvalidInputError(f"resolution must be > 0, got {resolution!r}", name="resolution",
                                value=resolution)  # fmt: skip
    robot, scene = _robot_and_scene(result)
    self_distance = _self_distance_fn(robot)
    best = (np.inf, np.zeros(result.dim), -1, ("", ""))
    collisions: list[int] = []
    n_checked = 0
    w = result.waypoints
    segments = [(w[0], w[0])] if len(w) == 1 else list(zip(w[:-1], w[1:], strict=True))
    for k, (a, b) in enumerate(segments):
        m = max(2, int(np.ceil(np.linalg.norm(b - a) / resolution)) + 1)
        hit = False
        for q in np.linspace(a, b, m):
            d, link, other = closest_pair(robot, scene, q)
            if self_distance is not None:
                ds, la, lb = self_distance(q)
                if ds < d:
                    d, link, other = ds, la, lb
            n_checked += 1
            if d < best[0]:
                best = (d, q.copy(), k, (link, other))
            hit |= d <= tolerance
        if hit:
            collisions.append(k)
    return VerifyReport(
        collision_free=not collisions,
        min_clearance=float(best[0]),
        where=best[1],
        segment=best[2],
        pair=best[3],
        n_checked=n_checked,
        resolution=resolution,
        tolerance=tolerance,
        collisions=tuple(collisions),
    )


def _self_distance_fn(robot):
    """Exact self-distance over the allowed pairs, if the robot has any (None otherwise)."""
    try:
        from .robot.spheres import exact_self_distance
    except ImportError:
        return None
    if not robot.collision_model.collisionPairs:
        return None
    return lambda q: exact_self_distance(robot, q)

"""Independent verification of a planned path with dense exact Coal queries.

The planner certifies its path against the distance function it planned with. ``verify_path``
does not trust that function: it rebuilds the robot and scene named in the path's metadata and
checks configurations spaced at most ``resolution`` apart along every segment with the exact Coal
distance (obstacles and, when available, allowed self-collision pairs).

Discrete checks alone can miss a thin obstacle (a point obstacle is never hit exactly by a
sample). So between neighbouring checks q, q' the verifier also asks the Lipschitz question: with
K the global Lipschitz constant of the forward kinematics, no point of the robot moves more than
K·|q' - q| along the segment, so d(q) + d(q') > K·|q' - q| proves the whole piece free. Where that
fails the piece is bisected (to a bounded depth); a piece that can be neither proved free nor
refined further counts as a collision.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .errors import InvalidInputError
from .planner.result import PlanResult

__all__ = ["VerifyReport", "verify_path", "verify_waypoints"]


@dataclass(frozen=True)
class VerifyReport:
    """What the dense check found.

    Attributes:
        collision_free: no checked configuration is within ``tolerance`` of collision, and every
            piece between neighbouring checks is proved free by the Lipschitz bound.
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
        raise InvalidInputError(
            "the path has no metadata['robot']: it was not planned for a robot"
            " (plan with `wosmanip plan` or wosmanip.planning.plan_robot)",
            name="path",
            value=None,
        )
    robot = load_robot(meta["robot"], locked=meta.get("locked"))
    if robot.dim != result.dim:
        raise InvalidInputError(
            f"the path has {result.dim} joints but robot {robot.name!r} plans "
            f"{robot.dim} ({list(robot.planning_joints)})",
            name="path",
            value=result.dim,
        )
    scene_file = meta.get("scene")
    if not scene_file:
        raise InvalidInputError(
            "the path has no metadata['scene'] to verify against", name="path", value=None
        )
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
    result = path if isinstance(path, PlanResult) else PlanResult.from_json(path)
    robot, scene = _robot_and_scene(result)
    return verify_waypoints(
        robot, scene, result.waypoints, resolution=resolution, tolerance=tolerance
    )


def verify_waypoints(
    robot,
    scene,
    waypoints: NDArray[np.float64],
    *,
    resolution: float = 0.005,
    tolerance: float = 1e-6,
) -> VerifyReport:
    """The dense, Lipschitz-certified check of ``verify_path`` on a bare polyline.

    Args:
        robot: the robot (``wosmanip.robot.Robot``).
        scene: the obstacles (``wosmanip.scene.Scene``).
        waypoints: shape (K+1, n), [rad].
        resolution: largest joint-space spacing between checked configurations, [rad].
        tolerance: clearance at or below which a configuration is in collision, [m].
    """
    from .robot.distance import closest_pair
    from .robot.lipschitz import fk_lipschitz_constant

    if not resolution > 0:
        raise InvalidInputError(
            f"resolution must be > 0, got {resolution!r}", name="resolution", value=resolution
        )
    w = np.atleast_2d(np.asarray(waypoints, dtype=float))
    if w.shape[1] != robot.dim or w.shape[0] < 1:
        raise InvalidInputError(
            f"waypoints must have shape (K+1, {robot.dim}), got {w.shape}",
            name="waypoints",
            value=w.shape,
        )
    lipschitz = fk_lipschitz_constant(robot)
    self_distance = _self_distance_fn(robot)
    state = {"best": (np.inf, np.zeros(robot.dim), -1, ("", "")), "n": 0}

    def check(q: NDArray[np.float64], k: int) -> float:
        d, link, other = closest_pair(robot, scene, q)
        d_c = d / lipschitz
        if self_distance is not None:
            ds, la, lb = self_distance(q)
            # Both links of a self pair move: their distance changes at most twice as fast.
            if ds / (2 * lipschitz) < d_c:
                d, link, other, d_c = ds, la, lb, ds / (2 * lipschitz)
        state["n"] += 1
        if d < state["best"][0]:
            state["best"] = (d, q.copy(), k, (link, other))
        return -1.0 if d <= tolerance else d_c

    collisions: list[int] = []
    segments = [(w[0], w[0])] if len(w) == 1 else list(itertools.pairwise(w))
    for k, (a, b) in enumerate(segments):
        m = max(2, int(np.ceil(np.linalg.norm(b - a) / resolution)) + 1)
        qs = np.linspace(a, b, m)
        ds = [check(q, k) for q in qs]
        hit = any(d < 0 for d in ds)
        for j in range(m - 1):
            if hit:
                break
            hit = not _certify(qs[j], ds[j], qs[j + 1], ds[j + 1], check, k)
        if hit:
            collisions.append(k)
    best = state["best"]
    n_checked = state["n"]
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


_MAX_DEPTH = 24  # bisections of one piece: 2^-24 of 0.005 rad is below 1e-9 rad


def _certify(qa, da, qb, db, check, k: int) -> bool:
    """Prove the piece [qa, qb] free from the C-space clearances da, db at its ends (bisecting)."""
    stack = [(qa, da, qb, db, 0)]
    while stack:
        qa, da, qb, db, depth = stack.pop()
        if da < 0 or db < 0:
            return False
        if da + db > np.linalg.norm(qb - qa):
            continue
        if depth >= _MAX_DEPTH:
            return False
        qm = 0.5 * (qa + qb)
        dm = check(qm, k)
        stack += [(qa, da, qm, dm, depth + 1), (qm, dm, qb, db, depth + 1)]
    return True


def _self_distance_fn(robot):
    """Exact self-distance over the allowed pairs, if the robot has any (None otherwise)."""
    from .robot.distance import closest_self_pair

    if len(robot.collision_model.collisionPairs) == 0:
        return None
    return lambda q: closest_self_pair(robot, q)

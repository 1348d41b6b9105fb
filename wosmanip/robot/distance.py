"""Task-space distance between a robot's collision geometry and a static scene, with Coal.

d_τ(q) = min over (robot geometry, obstacle) pairs of Coal's signed distance [m] (negative when
penetrating). For primitive pairs with a closed-form Coal routine (sphere-cylinder, sphere-capsule,
sphere-sphere, ...) it is exact to rounding; pairs that go through GJK/EPA (meshes, boxes) are exact
up to Coal's GJK tolerance (1e-6 m by default). Coal measures a mesh (BVH) as a triangle soup, not a
solid, so an obstacle entirely inside a mesh link reads as a positive distance.
"""

from __future__ import annotations

import coal
import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InvalidInputError
from ..scene.scene import Scene
from .model import Robot

__all__ = ["closest_pair", "closest_self_pair", "task_distance", "task_distances"]


class _Pairs:
    """Coal objects for one (robot, scene): built once, reused over many configurations."""

    def __init__(self, robot: Robot, scene: Scene) -> None:
        self.robot = robot
        self.geoms = [g.geometry for g in robot.collision_model.geometryObjects]
        self.geom_names = [g.name for g in robot.collision_model.geometryObjects]
        self.obstacles = scene.geometries()
        self.obstacle_names = [o.name for o in scene.obstacles]
        self.request = coal.DistanceRequest()
        self.request.enable_signed_distance = True
        self.result = coal.DistanceResult()

    def distance(self, q: NDArray[np.float64]) -> float:
        return self.closest(q)[0]

    def closest(self, q: NDArray[np.float64]) -> tuple[float, int, int]:
        """(distance [m], robot geometry index, obstacle index) of the closest pair."""
        if not self.obstacles or not self.geoms:
            return float("inf"), -1, -1  # nothing to hit: the joint limits alone bound the walk
        gdata = self.robot.geometry_data(q)
        best, bi, bj = float("inf"), -1, -1
        for i, geom in enumerate(self.geoms):
            om = gdata.oMg[i]
            tf = coal.Transform3s(om.rotation, om.translation)
            for j, (obs, obs_tf) in enumerate(self.obstacles):
                self.result.clear()
                d = coal.distance(geom, tf, obs, obs_tf, self.request, self.result)
                if d < best:
                    best, bi, bj = d, i, j
        return best, bi, bj


def task_distance(robot: Robot, scene: Scene, q: ArrayLike) -> float:
    """Task-space distance d_τ(q) between the robot and the obstacles.

    Args:
        robot: the robot (its collision geometry is placed with ``pin.updateGeometryPlacements``).
        scene: the obstacles.
        q: (n,) planning joint values [rad].

    Returns:
        The smallest signed Coal distance over all (link geometry, obstacle) pairs [m]; +inf for an
        empty scene.
    """
    arr = np.asarray(q, dtype=float)
    if arr.shape != (robot.dim,):
        raise InvalidInputError(
            f"q must have shape ({robot.dim},), got {arr.shape}", name="q", value=q
        )
    return _Pairs(robot, scene).distance(arr)


def closest_pair(robot: Robot, scene: Scene, q: ArrayLike) -> tuple[float, str, str]:
    """The closest (robot geometry, obstacle) pair at q.

    Args:
        robot: the robot.
        scene: the obstacles.
        q: (n,) planning joint values [rad].

    Returns:
        (signed distance [m], robot geometry name, obstacle name); names are "" for an empty scene.
    """
    arr = np.asarray(q, dtype=float)
    if arr.shape != (robot.dim,):
        raise InvalidInputError(
            f"q must have shape ({robot.dim},), got {arr.shape}", name="q", value=q
        )
    pairs = _Pairs(robot, scene)
    d, i, j = pairs.closest(arr)
    if i < 0:
        return d, "", ""
    return d, pairs.geom_names[i], pairs.obstacle_names[j]


def task_distances(robot: Robot, scene: Scene, q: ArrayLike) -> NDArray[np.float64]:
    """Batched ``task_distance``: one Coal query per (configuration, geometry, obstacle).

    Args:
        robot: the robot.
        scene: the obstacles.
        q: (m, n) planning joint values [rad].

    Returns:
        (m,) task-space distances [m].
    """
    arr = np.atleast_2d(np.asarray(q, dtype=float))
    if arr.ndim != 2 or arr.shape[1] != robot.dim:
        raise InvalidInputError(
            f"q must have shape (m, {robot.dim}), got {np.shape(q)}", name="q", value=q
        )
    pairs = _Pairs(robot, scene)
    return np.array([pairs.distance(row) for row in arr], dtype=float)


def closest_self_pair(robot: Robot, q: ArrayLike) -> tuple[float, str, str]:
    """The closest allowed self-collision pair at q, by exact Coal distance.

    The pairs are ``robot.collision_model.collisionPairs``: for a named arm, the non-adjacent pairs
    its SRDF leaves enabled.

    Args:
        robot: the robot.
        q: (n,) planning joint values [rad].

    Returns:
        (signed distance [m], geometry name, geometry name); (inf, "", "") without pairs.
    """
    arr = np.asarray(q, dtype=float)
    if arr.shape != (robot.dim,):
        raise InvalidInputError(
            f"q must have shape ({robot.dim},), got {arr.shape}", name="q", value=q
        )
    objects = robot.collision_model.geometryObjects
    pairs = robot.collision_model.collisionPairs
    if len(pairs) == 0:
        return float("inf"), "", ""
    gdata = robot.geometry_data(arr)
    request = coal.DistanceRequest()
    request.enable_signed_distance = True
    result = coal.DistanceResult()
    best, names = float("inf"), ("", "")
    for pair in pairs:
        i, j = int(pair.first), int(pair.second)
        ti = coal.Transform3s(gdata.oMg[i].rotation, gdata.oMg[i].translation)
        tj = coal.Transform3s(gdata.oMg[j].rotation, gdata.oMg[j].translation)
        result.clear()
        d = coal.distance(objects[i].geometry, ti, objects[j].geometry, tj, request, result)
        if d < best:
            best, names = d, (objects[i].name, objects[j].name)
    return best, names[0], names[1]

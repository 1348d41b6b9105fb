"""Independent exact distances for the tests: plain ``coal.distance`` on every pair, on geometry
placed by a fresh Pinocchio ``GeometryData``, with none of ``ExactDistance``'s skips or hulls.

It shares nothing with ``wosmanip.robot.distance`` but the robot and the scene.
"""

from __future__ import annotations

from collections.abc import Sequence

import coal
import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from wosmanip.robot import Robot
from wosmanip.scene import Scene


def placements(robot: Robot, q: NDArray[np.float64]) -> list[coal.Transform3s]:
    """World transform of every robot collision geometry at q (n,) [rad], placed by Pinocchio."""
    data = robot.model.createData()
    gdata = pin.GeometryData(robot.collision_model)
    pin.updateGeometryPlacements(
        robot.model, data, robot.collision_model, gdata, robot.configuration(q)
    )
    return [coal.Transform3s(m.rotation, m.translation) for m in gdata.oMg]


def pair_distances(
    robot: Robot,
    scene: Scene,
    q: NDArray[np.float64],
    geometries: Sequence[int],
    obstacles: Sequence[int],
    self_pairs: Sequence[tuple[int, int]],
) -> NDArray[np.float64]:
    """Signed Coal distance [m] of every pair, in ``ExactDistance``'s pair order (geometry ×
    obstacle, then the self pairs), at each configuration of q (m, n): shape (m, n_pairs)."""
    objs = robot.collision_model.geometryObjects
    scene_geoms = scene.geometries()
    request = coal.DistanceRequest()
    request.enable_signed_distance = True
    out = []
    for row in np.atleast_2d(q):
        tf = placements(robot, row)
        d = []
        for g in geometries:
            for o in obstacles:
                obs, obs_tf = scene_geoms[o]
                d.append(
                    coal.distance(
                        objs[g].geometry, tf[g], obs, obs_tf, request, coal.DistanceResult()
                    )
                )
        for a, b in self_pairs:
            d.append(
                coal.distance(
                    objs[a].geometry, tf[a], objs[b].geometry, tf[b], request, coal.DistanceResult()
                )
            )
        out.append(d)
    return np.array(out, dtype=float).reshape(len(out), -1)


def min_distance(
    robot: Robot,
    scene: Scene,
    q: NDArray[np.float64],
    geometries: Sequence[int] | None = None,
    obstacles: Sequence[int] | None = None,
    self_pairs: Sequence[tuple[int, int]] | None = None,
) -> NDArray[np.float64]:
    """Smallest pair distance [m] per configuration of q (m, n); +inf without pairs.

    None selects every geometry, every obstacle and the robot's collision pairs.
    """
    n_geoms = len(robot.collision_model.geometryObjects)
    geometries = range(n_geoms) if geometries is None else geometries
    obstacles = range(len(scene.obstacles)) if obstacles is None else obstacles
    if self_pairs is None:
        self_pairs = [(int(p.first), int(p.second)) for p in robot.collision_model.collisionPairs]
    d = pair_distances(robot, scene, q, geometries, obstacles, self_pairs)
    return d.min(axis=1, initial=np.inf)

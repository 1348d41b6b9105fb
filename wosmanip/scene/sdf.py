"""Signed distances of obstacle primitives, packed for compiled code.

``obstacle_rows(scene)`` packs every obstacle of a scene as one float64 row (layout below) and
``_sd`` (numba, inlined into the kernels that use it) gives the exact signed distance from a point
to one row: negative inside. Each primitive is convex, so its signed distance is 1-Lipschitz.
Shapes without a packer (meshes, convex polytopes, ...) are packed as the box of their local
AABB, which contains them: its distance never exceeds theirs.

Row layout (17 floats): [kind, p (3), R (9, row-major: world <- local), a, b, c, inflation]:
kind 0 sphere (a = radius), 1 box (a, b, c half sides), 2 capsule (a radius, b half-length, axis
local z), 3 cylinder (same), 4 half-space (n = (a, b, c) unit, offset p[0]: sd = n·x - p[0]),
5 plane (two-sided |n·x - p[0]|), 6 axis-aligned box (a box with identity rotation); the
inflation (Coal's swept-sphere radius) is subtracted from sd.
"""

from __future__ import annotations

from collections.abc import Callable

import coal
import numba
import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InvalidInputError
from .scene import Scene

__all__ = ["OBSTACLE_PACKERS", "obstacle_rows", "obstacle_signed_distance"]

_OBSTACLE = 17

SPHERE, BOX, CAPSULE, CYLINDER, HALFSPACE, PLANE, AABB = 0, 1, 2, 3, 4, 5, 6


def _row(kind: int, position, rotation, a=0.0, b=0.0, c=0.0, inflation=0.0) -> NDArray:
    return np.concatenate(
        [
            [float(kind)],
            np.asarray(position, dtype=float).reshape(3),
            np.asarray(rotation, dtype=float).reshape(9),
            [a, b, c, inflation],
        ]
    )


def _inflation(g) -> float:
    getter = getattr(g, "getSweptSphereRadius", None)
    return float(getter()) if getter is not None else 0.0


def _pack_sphere(g, rot, trans):
    return _row(SPHERE, trans, rot, float(g.radius), inflation=_inflation(g))


def _pack_box(g, rot, trans):
    return _row(BOX, trans, rot, *np.asarray(g.halfSide, dtype=float), inflation=_inflation(g))


def _pack_capsule(g, rot, trans):
    return _row(CAPSULE, trans, rot, float(g.radius), float(g.halfLength),
                inflation=_inflation(g))  # fmt: skip


def _pack_cylinder(g, rot, trans):
    return _row(CYLINDER, trans, rot, float(g.radius), float(g.halfLength),
                inflation=_inflation(g))  # fmt: skip


def _plane_world(g, rot, trans):
    n = rot @ np.asarray(g.n, dtype=float)
    norm = float(np.linalg.norm(n))
    return n / norm, (float(g.d) + float(n @ trans)) / norm


def _pack_halfspace(g, rot, trans):
    n, d = _plane_world(g, rot, trans)
    return _row(HALFSPACE, (d, 0.0, 0.0), np.eye(3), *n, inflation=_inflation(g))


def _pack_plane(g, rot, trans):
    n, d = _plane_world(g, rot, trans)
    return _row(PLANE, (d, 0.0, 0.0), np.eye(3), *n, inflation=_inflation(g))


def _pack_bounding_box(g, rot, trans):
    """Any bounded shape (mesh, convex, ...): the box of its local AABB, which contains it."""
    g.computeLocalAABB()
    lo = np.asarray(g.aabb_local.min_, dtype=float)
    hi = np.asarray(g.aabb_local.max_, dtype=float)
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
        raise InvalidInputError(f"obstacle geometry {type(g).__name__} is unbounded and has no "
                                "packer; add one to OBSTACLE_PACKERS", name="scene",
                                value=type(g).__name__)  # fmt: skip
    mid, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
    return _row(BOX, trans + rot @ mid, rot, *half, inflation=_inflation(g))


#: Coal geometry class -> (geometry, world rotation (3, 3), world translation (3,)) -> obstacle
#: row (layout: module docstring). Looked up by class, then base classes; an unlisted class is
#: packed as its local AABB box (``_pack_bounding_box``), conservative for any bounded shape.
OBSTACLE_PACKERS: dict[type, Callable] = {
    coal.Sphere: _pack_sphere,
    coal.Box: _pack_box,
    coal.Capsule: _pack_capsule,
    coal.Cylinder: _pack_cylinder,
    coal.Halfspace: _pack_halfspace,
    coal.Plane: _pack_plane,
}


def obstacle_rows(scene: Scene) -> NDArray[np.float64]:
    """Packed obstacle rows (k, 17) of a scene (``OBSTACLE_PACKERS``)."""
    rows = []
    for geom, tf in scene.geometries():
        rot, trans = np.asarray(tf.getRotation()), np.asarray(tf.getTranslation())
        for cls in type(geom).__mro__:
            if cls in OBSTACLE_PACKERS:
                rows.append(OBSTACLE_PACKERS[cls](geom, rot, trans))
                break
        else:
            rows.append(_pack_bounding_box(geom, rot, trans))
    out = np.array(rows, dtype=float).reshape(-1, _OBSTACLE)
    aligned = (out[:, 0] == BOX) & np.all(out[:, 4:13] == np.eye(3).reshape(-1), axis=1)
    out[aligned, 0] = AABB  # a box with identity rotation: no rotation in the kernel
    return out


@numba.njit(inline="always")
def _sd(data, e, x, y, z):  # pragma: no cover - compiled
    """Signed distance from (x, y, z) to the obstacle row at data[e]."""
    kind = int(data[e])
    dx, dy, dz = x - data[e + 1], y - data[e + 2], z - data[e + 3]
    if kind == AABB:
        qx = abs(dx) - data[e + 13]
        qy = abs(dy) - data[e + 14]
        qz = abs(dz) - data[e + 15]
        ox, oy, oz = max(qx, 0.0), max(qy, 0.0), max(qz, 0.0)
        return np.sqrt(ox * ox + oy * oy + oz * oz) + min(max(qx, max(qy, qz)), 0.0) - data[e + 16]
    if kind == SPHERE:
        return np.sqrt(dx * dx + dy * dy + dz * dz) - data[e + 13] - data[e + 16]
    if kind == HALFSPACE:
        return data[e + 13] * x + data[e + 14] * y + data[e + 15] * z - data[e + 1] - data[e + 16]
    if kind == PLANE:
        return (
            abs(data[e + 13] * x + data[e + 14] * y + data[e + 15] * z - data[e + 1]) - data[e + 16]
        )
    lx = data[e + 4] * dx + data[e + 7] * dy + data[e + 10] * dz
    ly = data[e + 5] * dx + data[e + 8] * dy + data[e + 11] * dz
    lz = data[e + 6] * dx + data[e + 9] * dy + data[e + 12] * dz
    if kind == BOX:
        qx = abs(lx) - data[e + 13]
        qy = abs(ly) - data[e + 14]
        qz = abs(lz) - data[e + 15]
        ox, oy, oz = max(qx, 0.0), max(qy, 0.0), max(qz, 0.0)
        return np.sqrt(ox * ox + oy * oy + oz * oz) + min(max(qx, max(qy, qz)), 0.0) - data[e + 16]
    if kind == CAPSULE:
        t = min(max(lz, -data[e + 14]), data[e + 14])
        w = lz - t
        return np.sqrt(lx * lx + ly * ly + w * w) - data[e + 13] - data[e + 16]
    # CYLINDER
    dr = np.sqrt(lx * lx + ly * ly) - data[e + 13]
    da = abs(lz) - data[e + 14]
    orr, oa = max(dr, 0.0), max(da, 0.0)
    return min(max(dr, da), 0.0) + np.sqrt(orr * orr + oa * oa) - data[e + 16]


@numba.njit(cache=True)
def _sd_many(rows, points):  # pragma: no cover - compiled
    out = np.empty((points.shape[0], rows.shape[0]))
    flat = rows.reshape(-1)
    for i in range(points.shape[0]):
        for o in range(rows.shape[0]):
            out[i, o] = _sd(flat, _OBSTACLE * o, points[i, 0], points[i, 1], points[i, 2])
    return out


def obstacle_signed_distance(rows: ArrayLike, points: ArrayLike) -> NDArray[np.float64]:
    """Signed distances (m, k) from points (m, 3) to packed obstacle rows (k, 17) [m]."""
    r = np.ascontiguousarray(rows, dtype=float).reshape(-1, _OBSTACLE)
    p = np.ascontiguousarray(points, dtype=float).reshape(-1, 3)
    return _sd_many(r, p)

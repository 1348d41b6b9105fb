"""Signed distances of obstacle primitives, packed for compiled code.

``obstacle_rows(scene)`` packs every obstacle of a scene as one float64 row (layout below) and
``_sd`` (numba, inlined into the kernels that use it) gives the exact signed distance from a point
to one row: negative inside. Each primitive is convex, so its signed distance is 1-Lipschitz.
Shapes without a packer (meshes, convex polytopes, ...) are packed as the box of their local
AABB, which contains them: its distance never exceeds theirs.

Row layout (17 floats): [kind, p (3), R (9, row-major: world <- local), a, b, c, inflation]:
kind 0 sphere (a = radius), 1 box (a, b, c half sides), 2 capsule (a radius, b half-length, axis
local z), 3 cylinder (same), 4 half-space (n = (a, b, c) unit, offset p[0]: sd = n·x - p[0]),
5 plane (two-sided |n·x - p[0]|), 6 axis-aligned box (a box with identity rotation), 7 point
cloud (a = point radius, b = offset of its k-d tree block from the row's start: p and R are
unused, the block holds world points; ``wosmanip.scene.cloud_tree``); the inflation (Coal's
swept-sphere radius) is subtracted from sd.

Point clouds. ``_sd_bound`` is ``_sd`` but for a cloud, where it is a cheaper lower bound (the
grid of ``cloud_tree.cloud_bound``), for culling. ``obstacle_rows`` packs a ``points`` obstacle as its world bounding box grown by
the point radius (a lower bound, as for any shape without a packer: every ball is inside it), so
its rows stay 17 floats each. ``pack_obstacles`` packs it exactly, as a kind-7 row whose block
follows the rows: sd = min over points |x - p| - point radius, the signed distance to the union
of the balls (1-Lipschitz; exact, through the tree).
"""
# numba-stamp: scene/cloud_tree.py=3b7bac92b3a6

from __future__ import annotations

import functools
from collections.abc import Callable

import coal
import numba
import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InvalidInputError
from .cloud_tree import cloud_bound, cloud_distance, pack_cloud
from .scene import Obstacle, Scene

__all__ = ["OBSTACLE_PACKERS", "cloud_block", "obstacle_rows", "obstacle_signed_distance",
           "pack_obstacles"]  # fmt: skip

_OBSTACLE = 17

SPHERE, BOX, CAPSULE, CYLINDER, HALFSPACE, PLANE, AABB, POINTS = 0, 1, 2, 3, 4, 5, 6, 7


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


def _geometry_row(geom, tf) -> NDArray[np.float64]:
    rot, trans = np.asarray(tf.getRotation()), np.asarray(tf.getTranslation())
    for cls in type(geom).__mro__:
        if cls in OBSTACLE_PACKERS:
            return OBSTACLE_PACKERS[cls](geom, rot, trans)
    return _pack_bounding_box(geom, rot, trans)


def _cloud_box_row(o: Obstacle) -> NDArray[np.float64]:
    """A ``points`` obstacle as the world box of its balls (a lower bound of its distance)."""
    lo, hi = o.aabb()
    return _row(BOX, 0.5 * (lo + hi), np.eye(3), *(0.5 * (hi - lo)))


def _finish(out: NDArray[np.float64]) -> NDArray[np.float64]:
    aligned = (out[:, 0] == BOX) & np.all(out[:, 4:13] == np.eye(3).reshape(-1), axis=1)
    out[aligned, 0] = AABB  # a box with identity rotation: no rotation in the kernel
    return out


def obstacle_rows(scene: Scene) -> NDArray[np.float64]:
    """Packed obstacle rows (k, 17) of a scene (``OBSTACLE_PACKERS``); a ``points`` obstacle
    is packed as the box of its balls (module docstring)."""
    rows = []
    for o in scene.obstacles:
        if o.type == "points":
            rows.append(_cloud_box_row(o))
        else:
            rows.append(_geometry_row(o.geometry(), o.transform()))
    return _finish(np.array(rows, dtype=float).reshape(-1, _OBSTACLE))


@functools.lru_cache(maxsize=8)
def cloud_block(o: Obstacle) -> NDArray[np.float64]:
    """The packed k-d tree of a ``points`` obstacle's world points (``cloud_tree.pack_cloud``),
    read-only, built once per obstacle: a plan builds its domain more than once (the walks'
    cover and the guide's finer one) and its exact distance too."""
    block = pack_cloud(o.points())
    block.flags.writeable = False
    return block


def pack_obstacles(scene: Scene) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Exact packed obstacles: rows (k, 17) and the blocks (m,) that must follow them.

    Like ``obstacle_rows``, but a ``points`` obstacle is a kind-7 row (its exact distance)
    whose k-d tree block lies b floats after the row's start, b counted with the blocks placed
    right after the k rows: ``np.concatenate([rows.reshape(-1), blocks])``. Without point
    clouds the rows are ``obstacle_rows(scene)``'s and the blocks are empty.
    """
    rows, blocks = [], []
    k = len(scene.obstacles)
    used = 0
    for i, o in enumerate(scene.obstacles):
        if o.type != "points":
            rows.append(_geometry_row(o.geometry(), o.transform()))
            continue
        block = cloud_block(o)
        rows.append(_row(POINTS, np.zeros(3), np.eye(3), float(o.point_radius),
                         float(_OBSTACLE * (k - i) + used)))  # fmt: skip
        blocks.append(block)
        used += block.shape[0]
    out = _finish(np.array(rows, dtype=float).reshape(-1, _OBSTACLE))
    return out, (np.concatenate(blocks) if blocks else np.zeros(0))


@numba.njit(inline="always")
def _sd(data, e, x, y, z):  # pragma: no cover - compiled
    """Signed distance from (x, y, z) to the obstacle row at data[e], of any kind."""
    if int(data[e]) == POINTS:
        return cloud_distance(data, e + int(data[e + 14]), x, y, z, np.inf) - data[e + 13]
    return _sd_primitive(data, e, x, y, z)


@numba.njit(inline="always")
def _sd_primitive(data, e, x, y, z):  # pragma: no cover - compiled
    """``_sd`` of a row that is not a point cloud. The sphere-cover kernel's inner loop calls
    it (it handles clouds apart): with the cloud's branch and call inlined there, the Panda's
    walk step was 14-24 % slower (demos/step_time_before_after.py)."""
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


@numba.njit(inline="always")
def _sd_bound(data, e, x, y, z):  # pragma: no cover - compiled
    """A lower bound of ``_sd`` that is cheap for every row: ``_sd`` itself, but for a point
    cloud its grid bound (``cloud_tree.cloud_bound``) minus the point radius."""
    if int(data[e]) == POINTS:
        return cloud_bound(data, e + int(data[e + 14]), x, y, z) - data[e + 13]
    return _sd_primitive(data, e, x, y, z)


@numba.njit(cache=True)
def _sd_many(rows, points):  # pragma: no cover - compiled
    out = np.empty((points.shape[0], rows.shape[0]))
    flat = rows.reshape(-1)
    for i in range(points.shape[0]):
        for o in range(rows.shape[0]):
            out[i, o] = _sd(flat, _OBSTACLE * o, points[i, 0], points[i, 1], points[i, 2])
    return out


@numba.njit(cache=True)
def _sd_flat(flat, k, points):  # pragma: no cover - compiled
    out = np.empty((points.shape[0], k))
    for i in range(points.shape[0]):
        for o in range(k):
            out[i, o] = _sd(flat, _OBSTACLE * o, points[i, 0], points[i, 1], points[i, 2])
    return out


def obstacle_signed_distance(
    rows: ArrayLike, points: ArrayLike, blocks: ArrayLike | None = None
) -> NDArray[np.float64]:
    """Signed distances (m, k) from points (m, 3) to packed obstacle rows (k, 17) [m]; the
    blocks of ``pack_obstacles`` when the rows hold point clouds."""
    r = np.ascontiguousarray(rows, dtype=float).reshape(-1, _OBSTACLE)
    p = np.ascontiguousarray(points, dtype=float).reshape(-1, 3)
    if blocks is None or not np.size(blocks):
        if np.any(r[:, 0] == POINTS):
            raise InvalidInputError("obstacle rows of point clouds need their blocks "
                                    "(pack_obstacles)", name="blocks", value=None)  # fmt: skip
        return _sd_many(r, p)
    flat = np.concatenate([r.reshape(-1), np.asarray(blocks, dtype=float).reshape(-1)])
    return _sd_flat(flat, r.shape[0], p)

"""The robot's and the scene's geometry as meshcat objects.

Coal's primitives become meshcat's (its cylinders and cones turned onto Coal's z axis), Coal's
convex and BVH meshes become indexed triangle meshes (16-bit indices when they fit, decimated by
vertex clustering to a triangle budget, for display only), the scene's obstacles are drawn at their
size (a point obstacle as a small marker, a half-space as a 2 m plate) and the end-effector trace
as a tube. Each robot part keeps the corners of its local bounding box, which the camera fit uses.
Nothing here knows about the path or the page.
"""

from __future__ import annotations

import math
import re
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import coal
import numpy as np
import umsgpack
from numpy.typing import NDArray

from ..errors import InvalidInputError, WosmanipWarning
from ..robot import Robot
from ..scene import Obstacle
from .style import ROBOT_COLLISION_COLOR
from .viewer import mg


class _ZAxisCylinder(mg.Cylinder):
    """A cylinder (or cone) along its local z axis, like Coal's (three.js's is along y)."""

    def intrinsic_transform(self) -> NDArray[np.float64]:
        # meshcat flattens this matrix row-major and three.js reads it column-major, so the
        # transpose is written: the cylinder's y axis is turned onto z by a rotation about x.
        rot = np.array([[1.0, 0, 0, 0], [0, 0, -1.0, 0], [0, 1.0, 0, 0], [0, 0, 0, 1.0]])
        return rot.T


class _IndexedMesh(mg.TriangularMeshGeometry):
    """meshcat's triangle mesh, with 16-bit indices when they fit (half the size of 32-bit)."""

    def lower(self, object_data: Any) -> dict[str, Any]:
        data = super().lower(object_data)
        if self.vertices.shape[0] <= 65536:
            faces = np.asarray(self.faces, dtype=np.uint16)
            data["data"]["index"] = {
                "itemSize": 1,
                "type": "Uint16Array",
                "normalized": False,
                "array": umsgpack.Ext(0x14, faces.tobytes()),
            }
        return data


class Ordered(mg.Object):
    """A meshcat object drawn in a given three.js ``renderOrder`` (lower first)."""

    def __init__(self, inner: mg.Object, order: int) -> None:
        self.inner = inner
        self.order = order
        self.uuid = inner.uuid

    def lower(self) -> dict[str, Any]:
        data = self.inner.lower()
        data["object"]["renderOrder"] = self.order
        return data


def mesh(vertices: NDArray[np.float64], faces: NDArray[np.int64]) -> mg.TriangularMeshGeometry:
    """A meshcat triangle mesh: vertices shape (v, 3) [m], faces shape (f, 3) vertex indices."""
    return _IndexedMesh(np.asarray(vertices, dtype=np.float32), np.asarray(faces, dtype=np.uint32))


def _capsule_mesh(
    radius: float, half_length: float, rings: int = 8, sides: int = 24
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Vertices and faces of a capsule along z: a UV sphere split at the equator and stretched."""
    theta = np.concatenate(
        [np.linspace(0.0, np.pi / 2, rings + 1), np.linspace(np.pi / 2, np.pi, rings + 1)]
    )
    offset = np.where(np.arange(theta.size) <= rings, half_length, -half_length)
    phi = np.linspace(0.0, 2 * np.pi, sides, endpoint=False)
    st, ct = np.sin(theta)[:, None], np.cos(theta)[:, None]
    verts = np.stack(
        [
            radius * st * np.cos(phi),
            radius * st * np.sin(phi),
            np.broadcast_to(radius * ct + offset[:, None], (theta.size, sides)),
        ],
        axis=-1,
    ).reshape(-1, 3)
    return verts, _grid_faces(theta.size, sides)


def _grid_faces(rows: int, sides: int) -> NDArray[np.int64]:
    """Faces joining consecutive rings of ``sides`` vertices (closed around each ring)."""
    i = np.arange(rows - 1)[:, None]
    k = np.arange(sides)[None, :]
    a = i * sides + k
    b = i * sides + (k + 1) % sides
    c = a + sides
    d = b + sides
    return np.concatenate(
        [np.stack([a, b, d], -1).reshape(-1, 3), np.stack([a, d, c], -1).reshape(-1, 3)]
    )


def tube(
    points: NDArray[np.float64], radius: float, sides: int = 6
) -> tuple[NDArray[np.float64], NDArray[np.int64]] | None:
    """A tube of the given radius around a polyline (rotation-minimizing frames)."""
    keep = np.concatenate([[True], np.linalg.norm(np.diff(points, axis=0), axis=1) > 1e-9])
    pts = points[keep]
    if pts.shape[0] < 2:
        return None
    tan = np.gradient(pts, axis=0)
    tan /= np.maximum(np.linalg.norm(tan, axis=1, keepdims=True), 1e-300)
    normals = np.empty_like(pts)
    n = _perpendicular(tan[0])
    for i, t in enumerate(tan):
        n = n - np.dot(n, t) * t
        norm = np.linalg.norm(n)
        n = _perpendicular(t) if norm < 1e-9 else n / norm
        normals[i] = n
    binormals = np.cross(tan, normals)
    ang = np.linspace(0.0, 2 * np.pi, sides, endpoint=False)
    ring = (
        np.cos(ang)[None, :, None] * normals[:, None, :]
        + np.sin(ang)[None, :, None] * binormals[:, None, :]
    )
    verts = (pts[:, None, :] + radius * ring).reshape(-1, 3)
    return verts, _grid_faces(pts.shape[0], sides)


def _perpendicular(t: NDArray[np.float64]) -> NDArray[np.float64]:
    axis = np.eye(3)[int(np.argmin(np.abs(t)))]
    v = np.cross(t, axis)
    return v / np.linalg.norm(v)


def _bvh_arrays(geom: Any) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    verts = np.asarray(geom.vertices(), dtype=float).reshape(-1, 3)
    tri = geom.tri_indices
    faces = np.array(
        [[t[0], t[1], t[2]] for t in (tri(i) for i in range(geom.num_tris))], dtype=np.int64
    ).reshape(-1, 3)
    return verts, faces


def _convex_arrays(geom: Any) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    from scipy.spatial import ConvexHull

    pts = np.asarray(geom.points(), dtype=float).reshape(-1, 3)
    return pts, np.asarray(ConvexHull(pts).simplices, dtype=np.int64)


def _decimate(
    verts: NDArray[np.float64], faces: NDArray[np.int64], max_faces: int
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Vertex-clustering decimation to at most ``max_faces`` triangles (display only)."""
    if faces.shape[0] <= max_faces or verts.shape[0] == 0:
        return verts, faces
    lo_v = verts.min(axis=0)
    extent = float(np.ptp(verts, axis=0).max()) or 1.0

    def cluster(cell: float):
        cells = np.floor((verts - lo_v) / cell).astype(np.int64)
        dims = cells.max(axis=0) + 1
        keys = (cells[:, 0] * dims[1] + cells[:, 1]) * dims[2] + cells[:, 2]
        _, inv = np.unique(keys, return_inverse=True)
        inv = inv.reshape(-1)
        f = inv[faces]
        ok = (f[:, 0] != f[:, 1]) & (f[:, 1] != f[:, 2]) & (f[:, 0] != f[:, 2])
        f = f[ok]
        fs = np.sort(f, axis=1)
        n_v = int(inv.max()) + 1
        _, first = np.unique((fs[:, 0] * n_v + fs[:, 1]) * n_v + fs[:, 2], return_index=True)
        f = f[np.sort(first)]
        counts = np.bincount(inv, minlength=int(inv.max()) + 1).astype(float)
        v = np.stack([np.bincount(inv, weights=verts[:, j]) for j in range(3)], axis=1)
        return v / counts[:, None], f

    lo, hi = extent * 1e-4, extent * 0.5
    best = cluster(hi)
    for _ in range(20):
        mid = math.sqrt(lo * hi)
        v, f = cluster(mid)
        if f.shape[0] <= max_faces:
            hi, best = mid, (v, f)
        else:
            lo = mid
        if hi / lo < 1.05:
            break
    used = np.unique(best[1])
    remap = np.full(best[0].shape[0], -1, dtype=np.int64)
    remap[used] = np.arange(used.size)
    return best[0][used], remap[best[1]]


def rgba_to_hex(rgba: Any) -> tuple[int, float]:
    c = np.clip(np.asarray(rgba, dtype=float).reshape(-1), 0.0, 1.0)
    if c.size < 3:
        return 0xE6E6E6, 1.0
    r, g, b = (round(float(v) * 255) for v in c[:3])
    rgb = (r << 16) | (g << 8) | b
    return rgb, float(c[3]) if c.size > 3 else 1.0


#: (8, 3) the signs of a box's corners relative to its centre, in units of its half extents.
BOX_SIGNS = np.array([[i, j, k] for i in (-1, 1) for j in (-1, 1) for k in (-1, 1)], dtype=float)


def _local_corners(geom: Any, placement: NDArray[np.float64]) -> NDArray[np.float64]:
    """(8, 3) corners of a Coal geometry's local bounding box, in its joint's frame."""
    try:
        geom.computeLocalAABB()
        lo, hi = np.asarray(geom.aabb_local.min_), np.asarray(geom.aabb_local.max_)
    except (AttributeError, RuntimeError):
        lo = hi = np.zeros(3)
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
        lo = hi = np.zeros(3)
    pts = (lo + hi) / 2 + BOX_SIGNS * (hi - lo) / 2
    return pts @ placement[:3, :3].T + placement[:3, 3]


def safe_name(name: str) -> str:
    """``name`` as one meshcat path element (characters other than [A-Za-z0-9_.-] become _)."""
    return re.sub(r"[^A-Za-z0-9_.-]", "_", name) or "_"


@dataclass
class Part:
    """One robot geometry: where it hangs and how to build a fresh meshcat geometry of it."""

    name: str
    joint: int
    placement: NDArray[np.float64]  # (4, 4) in the joint frame
    make: Callable[[int | None], mg.Geometry]  # triangle budget (meshes) -> geometry
    faces: int  # triangles of a mesh, 0 for a primitive
    color: tuple[int, float]
    corners: NDArray[np.float64]  # (8, 3) of its local bounding box, in the joint frame


def robot_parts(robot: Robot, geometry: str, min_link_radius: float) -> list[Part]:
    """The pieces of the robot's collision or visual geometry, each ready to be drawn.

    Args:
        robot: the robot (with its ``visual_model`` loaded for "visual").
        geometry: "collision" (drawn in one colour) or "visual" (in the URDF's colours).
        min_link_radius: smallest display radius of a sphere, cylinder or capsule [m]: links of
            radius 0 (the RR arm's segments) are drawn this thick.

    Returns:
        One part per drawable geometry object, with unique meshcat-safe names.

    Warns:
        WosmanipWarning: for a geometry type that cannot be drawn (it is left out).
    """
    gmodel = robot.collision_model if geometry == "collision" else robot.visual_model
    if gmodel is None:  # pragma: no cover - resolve_robot loads it
        raise InvalidInputError(
            f"robot {robot.name!r} has no {geometry} geometry",
            name="geometry",
            value=geometry,
        )
    parts: list[Part] = []
    used: set[str] = set()
    # Held objects keep their own colour (``ATTACHED_COLOR``) in either geometry.
    held = {f"{a.name}/{k}" for a in robot.attached for k in range(len(a.shapes))}
    for gobj in gmodel.geometryObjects:
        made = _part_geometry(gobj.geometry, min_link_radius)
        if made is None:
            warnings.warn(
                f"replay: geometry {gobj.name!r} of type "
                f"{type(gobj.geometry).__name__} is not drawn (unsupported)",
                WosmanipWarning,
                stacklevel=3,
            )
            continue
        make, faces = made
        name = safe_name(gobj.name)
        while name in used:
            name += "_"
        used.add(name)
        if geometry == "collision" and gobj.name not in held:
            color = (ROBOT_COLLISION_COLOR, 1.0)
        else:
            color = rgba_to_hex(gobj.meshColor)
        placement = gobj.placement.homogeneous.copy()
        parts.append(
            Part(
                name,
                int(gobj.parentJoint),
                placement,
                make,
                faces,
                color,
                _local_corners(gobj.geometry, placement),
            )
        )
    return parts


def _part_geometry(
    g: Any, min_link_radius: float
) -> tuple[Callable[[int | None], mg.Geometry], int] | None:
    """How to draw one Coal geometry: a factory of meshcat geometries and its triangle count.

    The factory takes a triangle budget (None: all of them) and caches each decimation; the count
    is 0 for a primitive. None for a type that cannot be drawn, or an empty mesh.
    """
    min_r = min_link_radius
    if isinstance(g, coal.Box):
        size = [float(2 * h) for h in g.halfSide]
        return (lambda _b: mg.Box(size)), 0
    if isinstance(g, coal.Sphere):
        r = max(float(g.radius), min_r)
        return (lambda _b: mg.Sphere(r)), 0
    if isinstance(g, coal.Ellipsoid):
        radii = [float(v) for v in g.radii]
        return (lambda _b: mg.Ellipsoid(radii)), 0
    if isinstance(g, coal.Cylinder):
        r, h = max(float(g.radius), min_r), 2 * float(g.halfLength)
        return (lambda _b: _ZAxisCylinder(h, r)), 0
    if isinstance(g, coal.Cone):
        r, h = float(g.radius), 2 * float(g.halfLength)
        return (lambda _b: _ZAxisCylinder(h, radiusTop=0.0, radiusBottom=r)), 0
    if isinstance(g, coal.Capsule):
        v, f = _capsule_mesh(max(float(g.radius), min_r), float(g.halfLength))
        return (lambda _b: mesh(v, f)), 0
    if isinstance(g, coal.ConvexBase):
        v, f = _convex_arrays(g)
    elif hasattr(g, "tri_indices") and hasattr(g, "vertices"):
        v, f = _bvh_arrays(g)
    else:
        return None
    if f.shape[0] == 0:
        return None
    cache: dict[int | None, mg.Geometry] = {}

    def make(budget: int | None) -> mg.Geometry:
        if budget not in cache:
            cache[budget] = _decimate(v, f, budget) if budget is not None else (v, f)
        return mesh(*cache[budget])

    return make, int(f.shape[0])


def obstacle_geometry(
    obs: Obstacle, marker_radius: float
) -> tuple[mg.Geometry, NDArray[np.float64], NDArray[np.float64]]:
    """The geometry, its local half extents and the offset of its centre from the pose."""
    marker = marker_radius
    zero = np.zeros(3)
    if obs.type == "sphere":
        r = max(float(obs.radius or 0.0), marker)
        return mg.Sphere(r), np.full(3, r), zero
    if obs.type == "box":
        h = np.asarray(obs.half_extents, dtype=float)
        return mg.Box([float(v) for v in 2 * h]), h, zero
    r, length = max(float(obs.radius or 0.0), marker), float(obs.length or 0.0)
    if obs.type == "cylinder":
        return _ZAxisCylinder(length, r), np.array([r, r, length / 2]), zero
    if obs.type == "capsule":
        half = np.array([r, r, length / 2 + r])
        return mesh(*_capsule_mesh(r, length / 2)), half, zero
    if obs.type == "mesh":
        verts = np.asarray(obs.vertices(), dtype=float)
        lo, hi = verts.min(axis=0), verts.max(axis=0)
        return mesh(verts, obs.triangles()), np.maximum((hi - lo) / 2, marker), zero
    if obs.type == "halfspace":
        # An unbounded plane: draw a 2 m square plate of it around the foot of the origin.
        n = np.asarray(obs.normal, dtype=float)
        u = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
        u /= np.linalg.norm(u)
        v = np.cross(n, u)
        foot = n * float(obs.offset)
        corners = np.array([foot + a * u + b * v for a in (-1, 1) for b in (-1, 1)])
        faces = np.array([[0, 1, 3], [0, 3, 2], [0, 3, 1], [0, 2, 3]])
        return mesh(corners, faces), np.full(3, marker), zero
    # A type added to the scene format later: draw its bounding box from Coal.
    g = obs.geometry()
    g.computeLocalAABB()
    lo, hi = np.asarray(g.aabb_local.min_), np.asarray(g.aabb_local.max_)
    half = np.maximum((hi - lo) / 2, marker)
    return mg.Box([float(v) for v in 2 * half]), half, (lo + hi) / 2

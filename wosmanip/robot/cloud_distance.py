"""Exact Coal distance between a robot geometry and a point-cloud obstacle.

A ``points`` obstacle is the union of balls B(p, r) (``wosmanip.scene.points``). Coal measures
no distance to a point cloud (its point-cloud BVH is refused by every distance routine) and its
octree would measure voxels, not the balls. So ``CloudDistance`` measures the geometry against
the balls themselves, each a ``coal.Sphere(r)``, and skips the balls that cannot be nearer:

1. the geometry lies in its bounding sphere B(c, R), so ball p is at least |p - c| - R - r
   away. The ball measured first is the one of the point nearest a hull vertex (16 of them,
   spread out) of a mesh or convex shape, or nearest c for a primitive; only points with
   |p - c| < best + R + r can then be nearer, and of those only the points whose signed
   distance to shapes that hold the geometry is below best + r: the closed-form primitive
   itself (sphere, box, capsule, cylinder: ``scene.sdf``, exact) or, for a mesh or convex
   shape, the box of its local AABB and its 26-DOP (compiled,
   ``_cloud_kernels.cloud_survivors``, on the cloud's k-d tree). A link is long: on MBM's
   box problem as a 5 mm cloud, the nearest vertex's ball and the DOP left 329 candidates a
   query on average, where the centre's ball and the box left 926;
2. a mesh's or convex shape's candidates get a tighter lower bound: the largest of the signed
   plane distances of its convex hull's faces (a point is at least that far from the hull,
   which contains the shape), minus r;
3. they are measured with Coal in increasing order of that bound until the bound reaches the
   best distance found; given the geometry's convex hull, each is first measured against the
   hull (a Coal ``Convex``, about 1.5 µs against 9.5 µs for a Panda link's mesh), a lower
   bound up to Coal's tolerance, and against the mesh only when that can still be nearer
   (the Panda's links are convex, so that is about one candidate in ten).

Every ball that is skipped is at least the returned distance away, so the result is Coal's
minimum over all the balls (exact up to Coal's GJK tolerance, like every pair of
``ExactDistance``), with Coal's closest points.
"""

from __future__ import annotations

import itertools

import coal
import numpy as np
from numpy.typing import NDArray
from scipy.spatial import ConvexHull

from ..scene.sdf import OBSTACLE_PACKERS, _inflation
from ._cloud_kernels import cloud_survivors, nearest_point, nearest_points, placed_bounds

__all__ = ["CloudDistance"]

#: How far a Coal distance to a hull may read above the distance to the mesh it holds [m]: the
#: solvers' tolerance (1e-6 m); the largest excess seen on the Panda's links was 1.2e-7 m.
_HULL_SLACK = 1e-6
#: Hull vertices of a geometry whose nearest points pick the first ball measured.
_PROBES = 16


def _dop_directions() -> NDArray[np.float64]:
    """The 26 unit directions of a 26-DOP: every non-zero vector of {-1, 0, 1}^3, normalised."""
    d = np.array([v for v in itertools.product((-1.0, 0.0, 1.0), repeat=3) if any(v)])
    return np.ascontiguousarray(d / np.linalg.norm(d, axis=1, keepdims=True))


_DOP_DIRS = _dop_directions()
_NO_DIRS = np.zeros((0, 3))
#: The hull faces (normals, offsets) of a geometry without a hull: none.
_NO_PLANES = (_NO_DIRS, np.zeros(0))


class _Bound:
    """Lower bounds of a geometry's signed distance to points [m]: ``row`` (a packed obstacle
    row, in the world at a placement) holds it, ``planes`` (its hull's faces, in its own frame)
    when it is a mesh or a convex shape."""

    def __init__(self, geometry: coal.CollisionGeometry) -> None:
        self.packer = None
        self.planes = None
        self.dop = (_NO_DIRS, np.zeros(0))
        self.probes = None
        # The local AABB (grown by the swept-sphere radius): a box that holds every shape.
        geometry.computeLocalAABB()
        lo = np.asarray(geometry.aabb_local.min_, dtype=float)
        hi = np.asarray(geometry.aabb_local.max_, dtype=float)
        inflation = _inflation(geometry)
        self.box = (0.5 * (lo + hi), 0.5 * (hi - lo), inflation)
        for cls in type(geometry).__mro__:
            if cls in OBSTACLE_PACKERS:
                self.packer = OBSTACLE_PACKERS[cls]
                return
        # Any other bounded shape: measured through that box.
        verts = None
        if isinstance(geometry, coal.BVHModelBase):
            verts = np.asarray(geometry.vertices(), dtype=float).reshape(-1, 3)
        elif isinstance(geometry, coal.ConvexBase):
            verts = np.asarray(geometry.points(), dtype=float).reshape(-1, 3)
        if verts is not None and len(verts) >= 4:
            try:
                hull = ConvexHull(verts)
            except Exception:  # flat or degenerate: the bounding sphere decides
                return
            eq = hull.equations  # n·x + offset <= 0 inside, |n| = 1
            self.planes = (eq[:, :3].copy(), eq[:, 3] - inflation)
            # Its k-DOP: the support planes u·x <= max_v u·v (+ inflation) in fixed directions.
            self.dop = (_DOP_DIRS, (verts @ _DOP_DIRS.T).max(axis=0) + inflation)
            self.probes = _spread(verts[hull.vertices], _PROBES)

    def placed(self, geometry, rot, trans) -> tuple[NDArray[np.float64], ...]:
        """At the placement (rot (3, 3) C-contiguous, trans (3,)): (the packed row (17,) of
        the shape that holds the geometry, lo (3,) and hi (3,) of a world box that holds it,
        the unit directions (k, 3) and offsets (k,) of its k-DOP's half-spaces u·x <= offset
        in the world, none for a primitive, whose exact distance bounds it)."""
        mid, half, inflation = self.box
        if self.packer is None:
            dirs, support = self.dop
            return placed_bounds(rot, trans, mid, half, inflation, dirs, support)
        row = np.ascontiguousarray(self.packer(geometry, rot, trans), dtype=float)
        c = trans + rot @ mid
        h = np.abs(rot) @ half + inflation
        return row, c - h, c + h, *self.dop


def _spread(points: NDArray[np.float64], m: int) -> NDArray[np.float64]:
    """At most m of points (k, 3), spread out: farthest-point order from the first."""
    if len(points) <= m:
        return np.ascontiguousarray(points, dtype=float)
    chosen = [0]
    d = np.linalg.norm(points - points[0], axis=1)
    for _ in range(m - 1):
        i = int(np.argmax(d))
        chosen.append(i)
        d = np.minimum(d, np.linalg.norm(points - points[i], axis=1))
    return np.ascontiguousarray(points[chosen], dtype=float)


class CloudDistance:
    """The exact distance of robot geometries to one point cloud (module docstring).

    Attributes:
        points: (N, 3) world points [m].
        radius: the point radius r [m].
    """

    def __init__(
        self, block: NDArray[np.float64], radius: float, bounds: dict | None = None
    ) -> None:
        """Args: block: the cloud's packed k-d tree (``scene.cloud_tree.pack_cloud``, world
        points); radius: the point radius [m]; bounds: the geometries' bounds by key, shared
        (read-only once made) by the clouds of one robot; None: this instance's own.

        An instance is not thread-safe (it moves one Coal transform), like ``ExactDistance``,
        which makes its own."""
        self.block = block
        n, op = int(block[0]), int(block[3])
        self.points = block[op : op + 3 * n].reshape(n, 3)  # tree order
        self.radius = float(radius)
        self._sphere = coal.Sphere(self.radius)
        self._place = coal.Transform3s()
        self._bounds: dict[int, _Bound] = {} if bounds is None else bounds

    def nearest(self, centres: NDArray[np.float64]) -> NDArray[np.float64]:
        """Distance (m,) from each of centres (m, 3) to the nearest point [m] (no radius)."""
        q = np.ascontiguousarray(centres, dtype=float).reshape(-1, 3)
        return nearest_points(self.block, q)[0]

    def distance(
        self,
        key: int,
        geometry: coal.CollisionGeometry,
        tf: coal.Transform3s,
        centre: NDArray[np.float64],
        bound_radius: float,
        request: coal.DistanceRequest,
        result: coal.DistanceResult,
        hull: coal.CollisionGeometry | None = None,
    ) -> tuple[float, NDArray[np.float64], NDArray[np.float64]]:
        """Coal's signed distance of ``geometry`` at ``tf`` to the nearest ball [m], with the
        closest points (on the geometry, on the ball) in the world.

        Args:
            key: an id of the geometry (its tighter bound is built once per key).
            geometry: the robot geometry, in its own frame.
            tf: its world placement.
            centre: (3,) world centre of a sphere of radius ``bound_radius`` [m] holding it.
            bound_radius: that sphere's radius [m].
            request, result: Coal's (signed distance enabled by the caller).
            hull: the convex hull of a mesh ``geometry`` (it must hold the geometry), or None.
        """
        if key not in self._bounds:
            self._bounds[key] = _Bound(geometry)
        bound = self._bounds[key]
        rot = np.ascontiguousarray(tf.getRotation(), dtype=float)
        trans = np.ascontiguousarray(tf.getTranslation(), dtype=float)
        # The first ball measured: the one nearest a point of the geometry (a hull vertex), or
        # the centre of its bounding sphere. The nearer it is, the fewer candidates below.
        if bound.probes is not None:
            i0 = int(nearest_point(self.block, bound.probes @ rot.T + trans)[1])
        else:
            c = np.ascontiguousarray(centre, dtype=float)[None]
            i0 = int(nearest_points(self.block, c)[1][0])
        best, p1, p2 = self._measure(i0, geometry, tf, request, result)
        reach = best + bound_radius + self.radius
        if reach <= 0:
            return best, p1, p2
        row, glo, ghi, dirs, offs = bound.placed(geometry, rot, trans)
        normals, offsets = bound.planes if bound.planes is not None else _NO_PLANES
        idx, lb = cloud_survivors(self.block, float(centre[0]), float(centre[1]),
                                  float(centre[2]), reach, row, glo, ghi, dirs, offs, normals,
                                  offsets, rot, trans, best, self.radius, i0)  # fmt: skip
        for i, low in zip(idx.tolist(), lb.tolist(), strict=True):  # increasing bounds
            if low >= best:
                break
            if hull is not None:
                h = self._hull_distance(i, hull, tf, request, result)
                if h - _HULL_SLACK >= best:
                    continue  # the hull, which holds the geometry, is already that far
            d, q1, q2 = self._measure(i, geometry, tf, request, result)
            if d < best:
                best, p1, p2 = d, q1, q2
        return best, p1, p2

    def _hull_distance(self, i, hull, tf, request, result) -> float:
        result.clear()
        self._place.setTranslation(self.points[i])
        return float(coal.distance(hull, tf, self._sphere, self._place, request, result))

    def _measure(self, i, geometry, tf, request, result):
        result.clear()
        self._place.setTranslation(self.points[i])  # one transform, moved: a sphere has no turn
        d = float(coal.distance(geometry, tf, self._sphere, self._place, request, result))
        return d, np.array(result.getNearestPoint1()), np.array(result.getNearestPoint2())

"""Exact Coal distance between a robot geometry and a point-cloud obstacle.

A ``points`` obstacle is the union of balls B(p, r) (``wosmanip.scene.points``). Coal measures
no distance to a point cloud (its point-cloud BVH is refused by every distance routine) and its
octree would measure voxels, not the balls. So ``CloudDistance`` measures the geometry against
the balls themselves, each a ``coal.Sphere(r)``, and skips the balls that cannot be nearer:

1. the geometry lies in its bounding sphere B(c, R), so ball p is at least |p - c| - R - r
   away; the ball of the point nearest c (cKDTree) is measured first, and only points with
   |p - c| < best + R + r can then be nearer (``query_ball_point``);
2. those candidates get a tighter lower bound in the geometry's frame: the signed distance of
   the closed-form primitive (sphere, box, capsule, cylinder: ``scene.sdf``, exact) or, for a
   mesh or convex shape, the largest of the signed plane distances of its convex hull's faces
   (a point is at least that far from the hull, which contains the shape), minus r;
3. they are measured with Coal in increasing order of that bound until the bound reaches the
   best distance found.

Every ball that is skipped is at least the returned distance away, so the result is Coal's
minimum over all the balls (exact up to Coal's GJK tolerance, like every pair of
``ExactDistance``), with Coal's closest points.
"""

from __future__ import annotations

import coal
import numpy as np
from numpy.typing import NDArray
from scipy.spatial import ConvexHull, cKDTree

from ..scene.sdf import OBSTACLE_PACKERS, obstacle_signed_distance

__all__ = ["CloudDistance", "geometry_bound"]


class _Bound:
    """A lower bound of a geometry's signed distance to points in its own frame [m]."""

    def __init__(self, geometry: coal.CollisionGeometry) -> None:
        self.row = None
        self.planes = None
        for cls in type(geometry).__mro__:
            if cls in OBSTACLE_PACKERS:
                self.row = OBSTACLE_PACKERS[cls](geometry, np.eye(3), np.zeros(3))[None]
                return
        verts = None
        if isinstance(geometry, coal.BVHModelBase):
            verts = np.asarray(geometry.vertices(), dtype=float).reshape(-1, 3)
        elif isinstance(geometry, coal.ConvexBase):
            verts = np.asarray(geometry.points(), dtype=float).reshape(-1, 3)
        if verts is not None and len(verts) >= 4:
            try:
                eq = ConvexHull(verts).equations  # n·x + offset <= 0 inside, |n| = 1
            except Exception:  # flat or degenerate: the bounding sphere decides
                return
            getter = getattr(geometry, "getSweptSphereRadius", None)
            inflation = float(getter()) if getter is not None else 0.0
            self.planes = (eq[:, :3].copy(), eq[:, 3] - inflation)

    def __call__(self, local: NDArray[np.float64]) -> NDArray[np.float64] | None:
        """Lower bounds (m,) for points (m, 3) in the geometry frame, or None (no bound)."""
        if self.row is not None:
            return obstacle_signed_distance(self.row, local)[:, 0]
        if self.planes is not None:
            n, off = self.planes
            return np.max(local @ n.T + off, axis=1)
        return None


def geometry_bound(geometry: coal.CollisionGeometry):
    """The lower bound used in step 2 for ``geometry`` (module docstring): a callable from
    points (m, 3) in the geometry's frame to (m,) bounds [m], returning None when the shape
    has none (only its bounding sphere bounds it)."""
    return _Bound(geometry)


class CloudDistance:
    """The exact distance of robot geometries to one point cloud (module docstring).

    Attributes:
        points: (N, 3) world points [m].
        radius: the point radius r [m].
    """

    def __init__(self, points: NDArray[np.float64], radius: float) -> None:
        self.points = np.ascontiguousarray(points, dtype=float)
        self.radius = float(radius)
        self.tree = cKDTree(self.points)
        self._sphere = coal.Sphere(self.radius)
        self._bounds: dict[int, _Bound] = {}

    def nearest(self, centres: NDArray[np.float64]) -> NDArray[np.float64]:
        """Distance (m,) from each of centres (m, 3) to the nearest point [m] (no radius)."""
        return self.tree.query(np.asarray(centres, dtype=float).reshape(-1, 3))[0]

    def distance(
        self,
        key: int,
        geometry: coal.CollisionGeometry,
        tf: coal.Transform3s,
        centre: NDArray[np.float64],
        bound_radius: float,
        request: coal.DistanceRequest,
        result: coal.DistanceResult,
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
        """
        if key not in self._bounds:
            self._bounds[key] = _Bound(geometry)
        _, i0 = self.tree.query(centre)
        best, p1, p2 = self._measure(int(i0), geometry, tf, request, result)
        reach = best + bound_radius + self.radius
        if reach <= 0:
            return best, p1, p2
        idx = np.asarray(self.tree.query_ball_point(centre, reach), dtype=np.intp)
        idx = idx[idx != i0]
        if not len(idx):
            return best, p1, p2
        pts = self.points[idx]
        lb = np.linalg.norm(pts - centre, axis=1) - bound_radius
        rot, trans = np.asarray(tf.getRotation()), np.asarray(tf.getTranslation())
        tight = self._bounds[key]((pts - trans) @ rot)
        if tight is not None:
            lb = np.maximum(lb, tight)
        lb = lb - self.radius
        keep = lb < best
        idx, lb = idx[keep], lb[keep]
        for j in np.argsort(lb, kind="stable"):
            if lb[j] >= best:
                break
            d, q1, q2 = self._measure(int(idx[j]), geometry, tf, request, result)
            if d < best:
                best, p1, p2 = d, q1, q2
        return best, p1, p2

    def _measure(self, i, geometry, tf, request, result):
        result.clear()
        place = coal.Transform3s(np.eye(3), self.points[i])
        d = float(coal.distance(geometry, tf, self._sphere, place, request, result))
        return d, np.array(result.getNearestPoint1()), np.array(result.getNearestPoint2())

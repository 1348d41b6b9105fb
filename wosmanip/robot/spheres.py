"""Conservative sphere covers of a robot's collision geometry.

A cover of a geometry G is a set of balls B(c_i, r_i) whose union contains G (for primitives) or
the surface of G (for meshes, which Coal also measures as a triangle soup). Then for any set O
with a 1-Lipschitz signed distance sd_O (every convex obstacle, a half-space, another ball),

    min_i (sd_O(c_i) - r_i) <= min_{x in G} sd_O(x),

because each x of G lies in some ball i, so sd_O(x) >= sd_O(c_i) - |x - c_i| >= sd_O(c_i) - r_i.
The cover is therefore never farther from an obstacle than the geometry itself: distances computed
on it are lower bounds (the "fast" distances of ``wosmanip.domains.spheres``).

Covers per Coal geometry class (``COVERS``), all exact in the sense above:

- sphere: itself;
- capsule (radius ρ, half-length h): k + 1 balls of radius R = sqrt(ρ² + (h/k)²) centred at the k + 1
  equally spaced points of the axis segment (ends included). A point of the capsule is within ρ
  of an axis point a; a lies within h/k of a centre c along the axis, and the offset x - a is
  perpendicular to the axis unless x is in an end cap (then a is an end, itself a centre), so
  |x - c| <= sqrt(ρ² + (h/k)²). k = 0: one ball of radius h + ρ;
- cylinder (radius ρ, half-length h): k balls circumscribing the k equal slices (half-length h/k):
  R = sqrt(ρ² + (h/k)²) (the slice's rim circle lies on the ball);
- box: a grid n_x × n_y × n_z of cells, one ball circumscribing each cell (radius = half the
  cell diagonal): the cells tile the solid box;
- mesh (BVH): its triangles are split (longest-edge bisection) into sub-triangles of edge <=
  ``subdivision``, and each sub-triangle is given WHOLE to one ball, whose radius is the largest
  distance from its centre to the vertices of its sub-triangles. A ball is convex, so it contains
  the convex hull of those vertices, hence every sub-triangle given to it; the sub-triangles tile
  the mesh surface, so there is no sampling gap: every surface point lies in a sub-triangle, hence
  in a ball. Radii get a relative pad of 1e-12 plus 1e-12 m against rounding (the cut points of
  the bisection are rounded midpoints). The centres are chosen by a set cover (``_MeshCoverer``:
  grid points deep inside the mesh, each holding the sub-triangles it reaches with little
  excess), which only affects tightness, never containment;
- anything else (convex polytopes, height fields, ...): the box grid of its local AABB.

A shape's swept-sphere radius (Coal's inflation), if any, is added to every radius.

The mesh cover is of the surface, not the solid: an obstacle wholly inside a link's mesh is not
seen, exactly as Coal's mesh distance does not see it. Along a continuous motion from a free
configuration an obstacle can only get inside a link by crossing its surface, so the certified
balls of ``SphereCoverDomain`` stay sound.

How many balls: each geometry's cover is refined step by step (one more capsule/cylinder ball,
one more box-grid slice, one more mesh ball) and a robot's covers are refined together, always the
geometry whose largest *excess* is largest first, until every excess is at most ``tolerance`` or
the next step would exceed ``max_spheres`` balls in all. The excess of a ball B(c, r) is
r - δ(c), δ(c) the depth of its centre (distance to the geometry's surface, c inside): the ball
B(c, δ(c)) lies in the solid, so no point of B(c, r) is farther than r - δ(c) from it. It is a
bound on how far the ball reaches beyond the geometry: R - ρ on a capsule, R - min(half cell,
distance to the faces) on a box or cylinder, and for meshes δ is estimated from the nearest
sub-triangles (an estimate, used only to choose and report balls).

The mesh cover's loops are compiled (``wosmanip.robot._cover_kernels``: the need matrix of every
candidate and sub-triangle, the greedy set cover of each level), and ``balls(n)`` folds in only
the ball added since n - 1 instead of assigning every sub-triangle among all n balls again. Both
compute the numbers the plain numpy code computed, bit for bit (``tests/robot/
test_cover_kernels.py``), so a cover and its cache key are what they were: a UR5 with a Robotiq
gripper (meshes of 40,000 triangles) is covered in 19 s instead of 181 s on the 2-core machine.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import coal
import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from .._validate import positive, positive_int
from ..errors import InvalidInputError
from .cover_cache import cached_covers
from .meshes import mesh_triangle_indices, mesh_triangles

__all__ = ["COVERS", "Coverer", "SphereCover", "cover_geometry", "cover_problem", "coverer",
           "geometry_cover", "robot_sphere_cover",
           "surface_points"]  # fmt: skip

_PAD_REL = 1e-12
_PAD_ABS = 1e-12


@dataclass(frozen=True)
class SphereCover:
    """Balls covering one collision geometry, in the frame of its parent joint.

    Attributes:
        geometry_index: index in ``robot.collision_model.geometryObjects``.
        name: the geometry's name.
        joint_id: Pinocchio id of its parent joint (0: the world).
        centres: (k, 3) ball centres in the parent joint's frame [m].
        radii: (k,) radii [m].
        excess: (k,) how far each ball may reach beyond the geometry [m] (module docstring).
    """

    geometry_index: int
    name: str
    joint_id: int
    centres: NDArray[np.float64]
    radii: NDArray[np.float64]
    excess: NDArray[np.float64]

    def __len__(self) -> int:
        return len(self.radii)

    def distance_lower_bound(self, points: NDArray[np.float64]) -> NDArray[np.float64]:
        """min_i (|p - c_i| - r_i) for points (m, 3) in the joint frame: never above the distance
        from p to the geometry (signed: negative inside a ball)."""
        p = np.asarray(points, dtype=float).reshape(-1, 3)
        d = np.linalg.norm(p[:, None, :] - self.centres[None], axis=2) - self.radii[None]
        return d.min(axis=1)


class Coverer:
    """Refinable cover of one shape, in the shape's own frame.

    ``balls(n)`` -> (centres (k, 3), radii (k,), excess (k,)) [m] with k <= n balls (n >=
    ``min_count``); ``next_count(n)`` is the next ball count that refines the cover, or None.
    """

    inflation: float = 0.0
    min_count: int = 1

    def balls(self, n: int):
        raise NotImplementedError

    def next_count(self, n: int) -> int | None:
        return None

    def final(self, n: int):
        """The cover handed out (``balls`` after any last polishing)."""
        return self.balls(n)


class _SphereCoverer(Coverer):
    def __init__(self, radius: float) -> None:
        self.radius = float(radius)

    def balls(self, n: int):
        return np.zeros((1, 3)), np.array([self.radius]), np.zeros(1)


#: Most balls per capsule/cylinder, cells per box, balls per mesh.
_MAX_BALLS = 64


class _AxisCoverer(Coverer):
    """Capsule (n balls on n equally spaced axis points, ends included) or cylinder (n balls on
    the centres of n equal slices)."""

    def __init__(self, radius: float, half_length: float, capsule: bool) -> None:
        self.rho, self.h, self.capsule = float(radius), float(half_length), capsule

    def balls(self, n: int):
        h, rho = self.h, self.rho
        if self.capsule and n == 1:
            z, r, depth = np.zeros(1), h + rho, np.full(1, rho)
        elif self.capsule:
            k = n - 1
            z, r = np.linspace(-h, h, n), float(np.hypot(rho, h / k))
            depth = np.full(n, rho)
        else:
            z, r = -h + (2 * np.arange(n) + 1) * h / n, float(np.hypot(rho, h / n))
            depth = np.minimum(rho, h - np.abs(z))
        return np.column_stack([np.zeros(n), np.zeros(n), z]), np.full(n, r), r - depth

    def next_count(self, n: int) -> int | None:
        return n + 1 if n < _MAX_BALLS else None


class _BoxCoverer(Coverer):
    """Grid of cells over a box [lo, hi] (axis-aligned in the shape frame), one ball per cell;
    each refinement adds a slice along the axis of the longest cell side."""

    def __init__(self, lo, hi) -> None:
        self.lo = np.asarray(lo, dtype=float)
        self.hi = np.asarray(hi, dtype=float)
        grids = [np.ones(3, dtype=int)]
        while True:
            g = grids[-1].copy()
            g[int(np.argmax((self.hi - self.lo) / g))] += 1
            if np.prod(g) > _MAX_BALLS:
                break
            grids.append(g)
        self.grids = grids

    def _grid(self, n: int):
        return [g for g in self.grids if np.prod(g) <= n][-1]

    def balls(self, n: int):
        g = self._grid(n)
        half = 0.5 * (self.hi - self.lo) / g
        axes = [self.lo[i] + (2 * np.arange(g[i]) + 1) * half[i] for i in range(3)]
        grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
        r = float(np.linalg.norm(half))
        depth = np.min(np.minimum(grid - self.lo, self.hi - grid), axis=1)
        return grid, np.full(len(grid), r), r - depth

    def next_count(self, n: int) -> int | None:
        bigger = [int(np.prod(g)) for g in self.grids if np.prod(g) > n]
        return bigger[0] if bigger else None


def _subdivide(tris: NDArray[np.float64], edge: float) -> NDArray[np.float64]:
    """Split triangles (t, 3, 3) by longest-edge bisection until every edge is <= ``edge``.

    Each split replaces a triangle by the two halves cut through the midpoint of its longest
    edge, which tile it exactly.
    """
    done = []
    cur = np.asarray(tris, dtype=float)
    for _ in range(64):
        if not len(cur):
            break
        el = np.linalg.norm(cur[:, [1, 2, 0]] - cur, axis=2)  # edge k: vertex k -> k + 1
        big = el.max(axis=1) > edge
        done.append(cur[~big])
        cur, el = cur[big], el[big]
        k = np.argmax(el, axis=1)
        # Rotate so the longest edge is v0 -> v1, then cut at its midpoint m.
        order = (k[:, None] + np.arange(3)[None]) % 3
        t = np.take_along_axis(cur, order[:, :, None], axis=1)
        m = 0.5 * (t[:, 0] + t[:, 1])
        cur = np.concatenate([np.stack([t[:, 0], m, t[:, 2]], axis=1),
                              np.stack([m, t[:, 1], t[:, 2]], axis=1)])  # fmt: skip
    done.append(cur)
    return np.concatenate(done, axis=0)


def _min_ball_centre(points: NDArray[np.float64]) -> NDArray[np.float64]:
    """Centre of (nearly) the smallest ball holding the points: SLSQP on the convex hull
    vertices from a Bădoiu-Clarkson start. Any centre is valid, the radius is measured after."""
    from scipy.optimize import minimize
    from scipy.spatial import ConvexHull, QhullError

    pts = np.asarray(points, dtype=float)
    try:
        pts = pts[ConvexHull(pts).vertices]
    except (QhullError, ValueError):
        pass
    c = 0.5 * (pts.min(axis=0) + pts.max(axis=0))
    for it in range(64):
        far = pts[int(np.argmax(np.sum((pts - c) ** 2, axis=1)))]
        c = c + (far - c) / (it + 2.0)
    r2 = float(np.max(np.sum((pts - c) ** 2, axis=1)))
    x0 = np.concatenate([c, [r2]])
    res = minimize(lambda x: x[3], x0, jac=lambda x: np.array([0.0, 0.0, 0.0, 1.0]),
                   constraints=[{"type": "ineq",
                                 "fun": lambda x: x[3] - np.sum((pts - x[:3]) ** 2, axis=1),
                                 "jac": lambda x: np.column_stack([2 * (pts - x[:3]),
                                                                   np.ones(len(pts))])}],
                   method="SLSQP", options={"maxiter": 100, "ftol": 1e-14})  # fmt: skip
    cand = res.x[:3]
    if np.all(np.isfinite(cand)) and np.max(np.sum((pts - cand) ** 2, axis=1)) < r2:
        return cand
    return c


def _point_triangle_distance(p, a, b, c) -> NDArray[np.float64]:
    """Distance from points p (n, 3) to triangles (a, b, c) (each (n, 3)), pairwise (Ericson)."""
    ab, ac, ap = b - a, c - a, p - a
    d1, d2 = np.einsum("ij,ij->i", ab, ap), np.einsum("ij,ij->i", ac, ap)
    bp = p - b
    d3, d4 = np.einsum("ij,ij->i", ab, bp), np.einsum("ij,ij->i", ac, bp)
    cp = p - c
    d5, d6 = np.einsum("ij,ij->i", ab, cp), np.einsum("ij,ij->i", ac, cp)
    va = d3 * d6 - d5 * d4
    vb = d5 * d2 - d1 * d6
    vc = d1 * d4 - d3 * d2
    with np.errstate(divide="ignore", invalid="ignore"):
        denom = va + vb + vc
        v = np.where(denom != 0, vb / denom, 0.0)
        w = np.where(denom != 0, vc / denom, 0.0)
        q = a + ab * v[:, None] + ac * w[:, None]  # interior
        # edges and vertices
        t_ab = np.clip(d1 / np.where(d1 - d3 != 0, d1 - d3, 1.0), 0, 1)
        t_ac = np.clip(d2 / np.where(d2 - d6 != 0, d2 - d6, 1.0), 0, 1)
        e_bc = (d4 - d3) + (d5 - d6)
        t_bc = np.clip((d4 - d3) / np.where(e_bc != 0, e_bc, 1.0), 0, 1)
    cand = [q, a + ab * t_ab[:, None], a + ac * t_ac[:, None], b + (c - b) * t_bc[:, None]]
    inside = (va >= 0) & (vb >= 0) & (vc >= 0) & (denom > 0)
    dists = [np.linalg.norm(p - x, axis=1) for x in cand]
    edge = np.minimum(np.minimum(dists[1], dists[2]), dists[3])
    return np.where(inside, np.minimum(dists[0], edge), edge)


def _inside_grid(tris: NDArray[np.float64], spacing: float):
    """Grid over the mesh's bounding box and which points are inside it (vertical ray parity).

    Returns:
        (points (nx, ny, nz, 3), inside (nx, ny, nz) bool).
    """
    lo, hi = tris.reshape(-1, 3).min(axis=0), tris.reshape(-1, 3).max(axis=0)
    n = np.maximum(np.round((hi - lo) / spacing).astype(int), 1)
    jitter = np.array([0.5 + 1.234567e-4, 0.5 + 2.345678e-4, 0.5])
    axes = [lo[i] + (np.arange(n[i]) + jitter[i]) * (hi[i] - lo[i]) / n[i] for i in range(3)]
    pts = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1)
    inside = np.zeros(tuple(n), dtype=bool)
    a, b, c = tris[:, 0], tris[:, 1], tris[:, 2]
    det = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (c[:, 0] - a[:, 0]) * (b[:, 1] - a[:, 1])
    ok = np.abs(det) > 1e-18
    a, b, c, det = a[ok], b[ok], c[ok], det[ok]
    for ix, x in enumerate(axes[0]):
        for iy, y in enumerate(axes[1]):
            u = ((b[:, 1] - c[:, 1]) * (x - c[:, 0]) + (c[:, 0] - b[:, 0]) * (y - c[:, 1])) / det
            v = ((c[:, 1] - a[:, 1]) * (x - c[:, 0]) + (a[:, 0] - c[:, 0]) * (y - c[:, 1])) / det
            hit = (u >= 0) & (v >= 0) & (u + v <= 1)
            if hit.any():
                z = np.sort(u[hit] * a[hit, 2] + v[hit] * b[hit, 2]
                            + (1 - u[hit] - v[hit]) * c[hit, 2])  # fmt: skip
                inside[ix, iy] = np.searchsorted(z, axes[2]) % 2 == 1
    return pts, inside


class _MeshCoverer(Coverer):
    """Balls centred deep inside a closed mesh covering its surface (module docstring).

    Candidate centres are the points of a grid (``grid`` cells along the longest side, or cells of
    at most ``spacing`` [m] when given) inside the mesh, with their depth δ (distance to the
    surface). At a level e a candidate c *holds* a
    sub-triangle when its three vertices lie within δ(c) + e; for each level of ``LEVELS`` a
    greedy set cover orders the candidates (most newly held sub-triangles first, deeper on ties).
    ``balls(n)`` tries the first n candidates of every level's order, gives each sub-triangle to
    the ball that holds it with the least excess (growing that ball's radius to its farthest
    vertex), and keeps the level whose largest excess is smallest. ``final`` then moves each ball
    to the centre of the smallest ball of its sub-triangles' vertices when that lowers its excess.
    """

    #: Levels e of the greedy orders [m].
    LEVELS = (0.002, 0.003, 0.005, 0.0075, 0.01, 0.015, 0.02, 0.03, 0.05)

    def __init__(self, tris: NDArray[np.float64], subdivision: float, grid: int = 16,
                 spacing: float | None = None) -> None:  # fmt: skip
        from scipy.spatial import cKDTree

        from ._cover_kernels import need_matrix

        tris = np.asarray(tris, dtype=float).reshape(-1, 3, 3)
        if len(tris) == 0:
            raise InvalidInputError("cannot cover a mesh without triangles", name="geometry",
                                    value=None)  # fmt: skip
        sub = _subdivide(tris, subdivision)
        self.sub = sub
        self.centroids = sub.mean(axis=1)
        self.tree = cKDTree(self.centroids)
        verts = tris.reshape(-1, 3)
        extent = float(np.max(verts.max(axis=0) - verts.min(axis=0)))
        step = extent / grid if spacing is None else min(extent / grid, spacing)
        pts, inside = _inside_grid(tris, max(step, 1e-4))
        if inside.any():
            cand = pts[inside]
            cdepth = self.depth(cand)
        else:  # open or degenerate mesh: any grid point, no depth credit
            cand, cdepth = pts.reshape(-1, 3), np.zeros(pts[..., 0].size)
        self.cand, self.cdepth = cand, cdepth
        # need[c, t] = sqrt(max_v |v - c|^2) - depth(c) over sub-triangle t's vertices, where
        # <= max(LEVELS): a CSR matrix (compiled, ``_cover_kernels``).
        self.need = need_matrix(np.ascontiguousarray(sub), np.ascontiguousarray(cand, dtype=float),
                                np.ascontiguousarray(cdepth, dtype=float),
                                float(max(self.LEVELS)))  # fmt: skip
        self._orders: dict[float, list[int]] = {}
        self._balls: dict[int, tuple] = {}
        # Per level: (columns folded, their candidates, least far - depth, owner, its far).
        self._prefix: dict[float, tuple] = {}
        self._columns: dict[int, NDArray[np.float64]] = {}
        self._need_columns = None

    def depth(self, points: NDArray[np.float64], k: int = 12) -> NDArray[np.float64]:
        """Distance from points to the surface (exact over the k sub-triangles of nearest
        centroids: an approximation, used only to choose and rate balls)."""
        points = np.asarray(points, dtype=float).reshape(-1, 3)
        k = min(k, len(self.sub))
        _, nn = self.tree.query(points, k=k)
        nn = np.asarray(nn).reshape(len(points), k)
        t = self.sub[nn.ravel()]
        d = _point_triangle_distance(np.repeat(points, k, axis=0), t[:, 0], t[:, 1], t[:, 2])
        return d.reshape(-1, k).min(axis=1)

    def _order(self, e: float) -> list[int]:
        if e in self._orders:
            return self._orders[e]
        from ._cover_kernels import greedy_order, need_columns

        if self._need_columns is None:
            self._need_columns = need_columns(*self.need, len(self.sub))
        order = greedy_order(*self.need, *self._need_columns, np.float32(e),
                             np.ascontiguousarray(self.cdepth, dtype=float), _MAX_BALLS)  # fmt: skip
        chosen = [int(i) for i in order]
        if not chosen and len(self.cand):
            chosen = [int(np.argmax(self.cdepth))]
        self._orders[e] = chosen
        return chosen

    def _far(self, centres: NDArray[np.float64]) -> NDArray[np.float64]:
        """(n_sub, k): distance from each ball centre to the farthest vertex of each sub-tri."""
        d2 = np.zeros((len(self.sub), len(centres)))
        for v in range(3):
            diff = self.sub[:, v, None, :] - centres[None]
            d2 = np.maximum(d2, np.einsum("ijk,ijk->ij", diff, diff))
        return np.sqrt(d2)

    #: Most bytes of far columns kept per mesh (candidates recur across the levels' orders).
    _COLUMN_BYTES = 64 << 20

    def _far_column(self, i: int) -> NDArray[np.float64]:
        """``_far`` of candidate i alone (n_sub,), memoised within ``_COLUMN_BYTES``."""
        col = self._columns.get(i)
        if col is None:
            col = self._far(self.cand[i : i + 1])[:, 0]
            if (len(self._columns) + 1) * col.nbytes <= self._COLUMN_BYTES:
                self._columns[i] = col
        return col

    def _assign(self, centres, depths):
        far = self._far(centres)
        owner = np.argmin(far - depths[None], axis=1)
        radii = np.zeros(len(centres))
        np.maximum.at(radii, owner, far[np.arange(len(self.sub)), owner])
        used = np.zeros(len(centres), dtype=bool)
        used[owner] = True
        return owner, radii, used

    def _assign_prefix(self, e: float, seq: list[int]):
        """``_assign`` of the candidates ``seq`` (a prefix of level e's order), the same numbers
        bit for bit, folding in only the columns added since the last call of the level.

        The owner of a sub-triangle is the first column of least far - depth, as ``argmin``
        takes it: a later column takes it over only when strictly smaller. Each column is
        ``_far`` of its one centre, which equals that column of ``_far`` of them all (the same
        elementwise operations on the same numbers).
        """
        state = self._prefix.get(e)
        if state is None or state[0] > len(seq) or state[1] != seq[: state[0]]:
            state = (0, [], None, None, None)
        m, _, best, owner, far_own = state
        for j in range(m, len(seq)):
            col = self._far_column(seq[j])
            val = col - self.cdepth[seq[j]]
            if best is None:
                best, owner, far_own = val, np.zeros(len(col), dtype=np.intp), col
                continue
            take = val < best
            best = np.where(take, val, best)
            owner = np.where(take, j, owner)
            far_own = np.where(take, col, far_own)
        self._prefix[e] = (len(seq), list(seq), best, owner, far_own)
        radii = np.zeros(len(seq))
        np.maximum.at(radii, owner, far_own)
        used = np.zeros(len(seq), dtype=bool)
        used[owner] = True
        return owner, radii, used

    def balls(self, n: int):
        if n in self._balls:
            return self._balls[n][:3]
        best = None
        for e in self.LEVELS:
            seq = self._order(e)[:n]
            if not seq:
                continue
            cen, dep = self.cand[seq], self.cdepth[seq]
            _, radii, used = self._assign_prefix(e, seq)
            excess = radii - dep
            score = (float(excess[used].max()), float(excess[used].mean()))
            if best is None or score < best[0]:
                best = (score, cen[used], radii[used], excess[used], dep[used])
        if best is None:  # no candidate at all: one ball around the centroid
            c = self.centroids.mean(axis=0, keepdims=True)
            r = self._far(c).max(axis=0)
            best = (None, c, r, r, np.zeros(1))
        out = (best[1], best[2], best[3], best[4])
        self._balls[n] = out
        return out[:3]

    def next_count(self, n: int) -> int | None:
        longest = max(len(self._order(e)) for e in self.LEVELS)
        return n + 1 if n < min(longest, _MAX_BALLS) else None

    def final(self, n: int):
        self.balls(n)
        cen, _, _, dep = self._balls[n]
        owner, radii, used = self._assign(cen, dep)
        out_c, out_r, out_e = [], [], []
        for b in np.flatnonzero(used):
            verts = self.sub[owner == b].reshape(-1, 3)
            c0, r0, e0 = cen[b], radii[b], radii[b] - dep[b]
            c1 = _min_ball_centre(verts)
            r1 = float(np.sqrt(np.max(np.sum((verts - c1) ** 2, axis=1))))
            e1 = r1 - float(self.depth(c1)[0])
            c, r, x = (c1, r1, e1) if e1 < e0 else (c0, r0, e0)
            out_c.append(c)
            out_r.append(r)
            out_e.append(x)
        return np.array(out_c), np.array(out_r), np.array(out_e)


def _local_aabb(geometry) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    geometry.computeLocalAABB()
    return (np.asarray(geometry.aabb_local.min_, dtype=float),
            np.asarray(geometry.aabb_local.max_, dtype=float))  # fmt: skip


def _cover_box(g: coal.Box, subdivision: float) -> Coverer:
    half = np.asarray(g.halfSide, dtype=float)
    return _BoxCoverer(-half, half)


def _cover_mesh(g, subdivision: float, spacing: float | None = None) -> Coverer:
    return _MeshCoverer(mesh_triangles(g), subdivision, spacing=spacing)


def _cover_aabb(g, subdivision: float) -> Coverer:
    lo, hi = _local_aabb(g)
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
        raise InvalidInputError(f"cannot cover an unbounded geometry ({type(g).__name__})",
                                name="geometry", value=type(g).__name__)  # fmt: skip
    return _BoxCoverer(lo, hi)


#: Coal geometry class -> (geometry, mesh subdivision [m]) -> Coverer in the geometry's frame. A
#: class not listed (nor any base class) is covered by the box grid of its local AABB.
COVERS: dict[type, Callable[[object, float], Coverer]] = {
    coal.Sphere: lambda g, s: _SphereCoverer(g.radius),
    coal.Capsule: lambda g, s: _AxisCoverer(g.radius, g.halfLength, capsule=True),
    coal.Cylinder: lambda g, s: _AxisCoverer(g.radius, g.halfLength, capsule=False),
    coal.Box: _cover_box,
    coal.BVHModelBase: _cover_mesh,
}


def coverer(geometry, subdivision: float = 0.01, spacing: float | None = None) -> Coverer:
    """The ``Coverer`` of a Coal geometry (``COVERS``, by class then base classes); ``spacing``
    caps the candidate grid of a mesh (``_MeshCoverer``), None: its default."""
    for cls in type(geometry).__mro__:
        if cls in COVERS:
            if spacing is not None and COVERS[cls] is _cover_mesh:
                cov = _cover_mesh(geometry, subdivision, spacing)
            else:
                cov = COVERS[cls](geometry, subdivision)
            break
    else:
        cov = _cover_aabb(geometry, subdivision)
    getter = getattr(geometry, "getSweptSphereRadius", None)
    cov.inflation = float(getter()) if getter is not None else 0.0
    return cov


def _finish(cov: Coverer, n: int):
    centres, radii, excess = cov.final(n)
    radii = np.asarray(radii, dtype=float) * (1.0 + _PAD_REL) + _PAD_ABS + cov.inflation
    return (np.array(centres, dtype=float).reshape(-1, 3), radii,
            np.asarray(excess, dtype=float) + cov.inflation)  # fmt: skip


def _allocate(covs: Sequence[Coverer], tolerance: float, max_spheres: int) -> list[int]:
    """Ball counts: refine the cover of largest excess first until every excess is at most
    ``tolerance`` or the next refinement would exceed ``max_spheres`` balls in all."""
    counts = [c.min_count for c in covs]
    frozen = [False] * len(covs)
    worst = [float(np.max(c.balls(n)[2])) for c, n in zip(covs, counts, strict=True)]
    while True:
        live = [i for i in range(len(covs)) if not frozen[i]]
        if not live:
            return counts
        i = max(live, key=lambda j: worst[j])
        if worst[i] <= tolerance:
            return counts
        nxt = covs[i].next_count(counts[i])
        used = sum(len(c.balls(n)[1]) for c, n in zip(covs, counts, strict=True))
        if nxt is None or used - len(covs[i].balls(counts[i])[1]) + len(covs[i].balls(nxt)[1]) \
                > max_spheres:  # fmt: skip
            frozen[i] = True
            continue
        counts[i] = nxt
        worst[i] = float(np.max(covs[i].balls(nxt)[2]))


def cover_geometry(geometry, *, max_spheres: int = 16, tolerance: float = 0.0,
                   subdivision: float = 0.01):  # fmt: skip
    """Cover one Coal geometry, in its own frame.

    Args:
        geometry: a Coal collision geometry.
        max_spheres: most balls.
        tolerance: stop refining once the largest excess is at most this [m].
        subdivision: mesh sub-triangle edge [m].

    Returns:
        (centres (k, 3), radii (k,), excess (k,)) [m].
    """
    cap = positive_int(max_spheres, "max_spheres")
    tol = positive(tolerance, "tolerance", allow_zero=True)
    cov = coverer(geometry, positive(subdivision, "subdivision"))
    return _finish(cov, _allocate([cov], tol, cap)[0])


def _placed(cover, placement: pin.SE3):
    centres, radii, excess = cover
    rot, trans = np.asarray(placement.rotation), np.asarray(placement.translation)
    return centres @ rot.T + trans, radii, excess


def geometry_cover(gobj: pin.GeometryObject, index: int = -1, *, max_spheres: int = 16,
                   tolerance: float = 0.0, subdivision: float = 0.01) -> SphereCover:  # fmt: skip
    """Cover one geometry object of a Pinocchio collision model, in its parent joint's frame.

    Args:
        gobj: the geometry object.
        index: its index in the collision model (recorded only).
        max_spheres, tolerance, subdivision: as in ``cover_geometry``.
    """
    c, r, e = _placed(cover_geometry(gobj.geometry, max_spheres=max_spheres, tolerance=tolerance,
                                     subdivision=subdivision), gobj.placement)  # fmt: skip
    return SphereCover(geometry_index=index, name=gobj.name, joint_id=int(gobj.parentJoint),
                       centres=c, radii=r, excess=e)  # fmt: skip


def robot_sphere_cover(robot, *, max_spheres: int = 64, tolerance: float = 0.0,
                       geometries: Sequence[int] | None = None, subdivision: float = 0.01,
                       spacing: float | None = None,
                       cache: bool = True) -> tuple[SphereCover, ...]:  # fmt: skip
    """Covers of a robot's collision geometries, refined together (module docstring).

    Args:
        robot: a ``wosmanip.robot.Robot`` (or anything with a ``collision_model``).
        max_spheres: balls in all (each geometry has at least one, so there may be more when
            there are more geometries).
        tolerance: stop refining once every excess is at most this [m].
        geometries: indices of the geometry objects to cover (default: all).
        subdivision: mesh sub-triangle edge [m].
        spacing: largest spacing of a mesh's candidate centres [m]; None: 1/16 of the mesh's
            longest side, the covers shipped for the named robots. A long link (the UR5's arm,
            0.55 m: 34 mm) then gets closer candidates, hence tighter balls (``test_mbm_covers``).
        cache: read and write the on-disk cover cache (``wosmanip.robot.cover_cache``), keyed
            by the geometries and these parameters.

    Returns:
        One ``SphereCover`` per covered geometry, in the order of ``geometries``.
    """
    cap = positive_int(max_spheres, "max_spheres")
    tol = positive(tolerance, "tolerance", allow_zero=True)
    sub = positive(subdivision, "subdivision")
    step = None if spacing is None else positive(spacing, "spacing")
    objs = robot.collision_model.geometryObjects
    idx = list(range(len(objs))) if geometries is None else [int(i) for i in geometries]
    for i in idx:
        if not 0 <= i < len(objs):
            raise InvalidInputError(f"geometry index {i} out of range [0, {len(objs)})",
                                    name="geometries", value=i)  # fmt: skip

    def build() -> list[dict[str, NDArray[np.float64]]]:
        covs = [coverer(objs[i].geometry, sub, step) for i in idx]
        counts = _allocate(covs, tol, cap)
        out = []
        for i, cov, n in zip(idx, covs, counts, strict=True):
            c, r, x = _placed(_finish(cov, n), objs[i].placement)
            out.append({"centres": c, "radii": r, "excess": x})
        return out

    params = {"max_spheres": cap, "tolerance": tol, "subdivision": sub}
    if step is not None:  # absent by default: the keys of the default covers are unchanged
        params["spacing"] = step
    # The key and the spot check both read every mesh's triangles: read them once.
    tris = {i: mesh_triangle_indices(objs[i].geometry) for i in idx
            if cache and isinstance(objs[i].geometry, coal.BVHModelBase)}  # fmt: skip
    built = cached_covers(robot, idx, params, build, use_cache=cache, triangles=tris,
                          check=lambda covers: cover_problem(objs, idx, covers, tris))  # fmt: skip
    return tuple(SphereCover(geometry_index=i, name=objs[i].name,
                             joint_id=int(objs[i].parentJoint), centres=b["centres"],
                             radii=b["radii"], excess=b["excess"])
                 for i, b in zip(idx, built, strict=True))  # fmt: skip


#: Points per geometry of the spot check of a loaded cover (``cover_problem``), and its seed.
_CHECK_POINTS = 48
_CHECK_SEED = 20260

#: Containment slack of the spot check [m]: the covers' own padding is 1e-12 m relative + absolute.
_CHECK_SLACK = 1e-9


def surface_points(geometry, n: int, rng: np.random.Generator,
                   triangles: NDArray[np.intp] | None = None) -> NDArray[np.float64]:  # fmt: skip
    """Points on the surface of a Coal geometry, in its own frame [m]: ``n`` random ones, plus
    every vertex of a mesh's triangles and the corners of a box or of the local AABB (any other
    shape).

    A mesh vertex that no triangle uses is not on the surface: Coal measures a mesh as its
    triangles, and so does its cover (MBM's Panda link6.obj, read by assimp, has 597 such
    vertices, up to 8 cm from the triangles). ``triangles``: the mesh's
    ``mesh_triangle_indices``, when the caller has them.
    """
    u = rng.random((n, 3))
    if isinstance(geometry, coal.BVHModelBase):
        idx = mesh_triangle_indices(geometry) if triangles is None else triangles
        verts = np.asarray(geometry.vertices(), dtype=float).reshape(-1, 3)
        tris = verts[idx]
        t = tris[rng.integers(len(tris), size=n)]
        a, b = u[:, :1], u[:, 1:2]
        flip = (a + b) > 1.0
        a, b = np.where(flip, 1.0 - a, a), np.where(flip, 1.0 - b, b)
        inside = t[:, 0] + a * (t[:, 1] - t[:, 0]) + b * (t[:, 2] - t[:, 0])
        return np.vstack([verts[np.unique(idx)], inside])
    direction = rng.normal(size=(n, 3))
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    if isinstance(geometry, coal.Sphere):
        return geometry.radius * direction
    if isinstance(geometry, (coal.Capsule, coal.Cylinder)):
        rho, h = float(geometry.radius), float(geometry.halfLength)
        phi = 2.0 * np.pi * u[:, 0]
        rim = np.column_stack([rho * np.cos(phi), rho * np.sin(phi), h * (2.0 * u[:, 1] - 1.0)])
        if isinstance(geometry, coal.Capsule):
            cap = rho * direction
            cap[:, 2] += np.where(cap[:, 2] >= 0, h, -h)
        else:  # the end discs
            r, z = rho * np.sqrt(u[:, 2]), np.where(u[:, 1] < 0.5, h, -h)
            cap = np.column_stack([r * np.cos(phi), r * np.sin(phi), z])
        return np.vstack([rim, cap])
    if isinstance(geometry, coal.Box):
        half = np.asarray(geometry.halfSide, dtype=float)
        lo, hi = -half, half
    else:
        lo, hi = _local_aabb(geometry)
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                        for z in (lo[2], hi[2])])  # fmt: skip
    face = lo + u * (hi - lo)
    axis = rng.integers(3, size=n)
    face[np.arange(n), axis] = np.where(u[:, 0] < 0.5, lo[axis], hi[axis])
    return np.vstack([corners, face])


def cover_problem(objs, geometries: Sequence[int],
                  covers: Sequence[dict[str, NDArray[np.float64]]],
                  triangles: dict[int, NDArray[np.intp]] | None = None) -> str | None:  # fmt: skip
    """Spot check of covers read from a cache: None when each cover has finite centres (k, 3)
    and radii (k,) > 0 and holds ``surface_points`` of its geometry (placed on its parent
    joint; seeded), else what is wrong, in one line.

    A cover holds its whole geometry (or surface), so a point outside every ball is proof that
    the cached cover is not the cover of this geometry (a scaled, shifted or foreign file).
    ``triangles``: geometry index -> ``mesh_triangle_indices`` of the meshes, when known.
    """
    if len(covers) != len(geometries):
        return f"{len(covers)} covers for {len(geometries)} geometries"
    rng = np.random.default_rng(_CHECK_SEED)
    for i, cov in zip(geometries, covers, strict=True):
        gobj = objs[int(i)]
        c = np.asarray(cov["centres"], dtype=float)
        r = np.asarray(cov["radii"], dtype=float)
        if c.ndim != 2 or c.shape[1] != 3 or r.shape != (len(c),) or not len(c):
            return f"{gobj.name}: centres {c.shape} and radii {r.shape} are not a cover"
        if not (np.all(np.isfinite(c)) and np.all(np.isfinite(r)) and np.all(r > 0)):
            return f"{gobj.name}: a centre or radius is not finite, or a radius is <= 0"
        local = surface_points(gobj.geometry, _CHECK_POINTS, rng,
                               None if triangles is None else triangles.get(int(i)))  # fmt: skip
        rot = np.asarray(gobj.placement.rotation)
        pts = local @ rot.T + np.asarray(gobj.placement.translation)
        gap = np.min(np.linalg.norm(pts[:, None, :] - c[None], axis=2) - r[None], axis=1)
        worst = int(np.argmax(gap))
        if gap[worst] > _CHECK_SLACK * (1.0 + float(np.abs(pts[worst]).max())):
            return (f"{gobj.name}: the point {np.round(pts[worst], 6).tolist()} of the geometry "
                    f"lies {gap[worst]:.3g} m outside every ball")  # fmt: skip
    return None

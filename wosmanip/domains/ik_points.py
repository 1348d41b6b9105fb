"""IK-based C-space distance for the planar RR arm and a point obstacle (paper, "IK-based Distance
Function").

The configurations in collision with a point obstacle p (|p| = r, polar angle θ_p) form curves in
C-space, given in closed form by the RR inverse kinematics:

- link 2 through p at arc length s ∈ [0, l2] from joint 2: |p|² = l1² + s² + 2 l1 s cos q2, so
  q2 = ±acos((r² - l1² - s²) / (2 l1 s)), q1 = θ_p - atan2(s sin q2, l1 + s cos q2), for s in
  [|r - l1|, min(r + l1, l2)]; the two elbow branches meet where q2 = 0 (s = |r - l1|);
- link 1 through p (only if r ≤ l1): q1 = θ_p, any q2.

The curves are clipped to the joint box (and shifted by 2π in q1 where that brings them in): parts
outside the box are never closer to a configuration inside it than the nearest box face, so with
absorbing faces they do not change the safe radius. For the paper's set-up (unit links,
p = (0, 1.3), q2 ∈ [0, π]) only link 2 can hit and the curve runs from (q1, q2) = (π/2, 0)
(s = 0.3, arm straight) to (0.7076, 1.7264) (s = 1, the tip touches).

``IKPointsDomain`` replaces the curve by N nearly equidistant points (equal C-space arc length) and
returns the distance to the nearest one, as the paper does. That overestimates the distance to the
curve by at most half the arc spacing h; ``conservative=True`` subtracts h/2 to make it a certified
lower bound. The module needs numpy and scipy only (no Pinocchio), except
``IKPointsDomain.from_robot``.

The nearest point is found in one of two ways, with the same value bit for bit:

- scan (``cells=0``, the paper's): the minimum of the squared distances to all N points;
- grid (``cells > 0``, the default): a cells × cells grid over the box lists, per cell, the points
  whose Voronoi cell meets it (with slack for ties and rounding), so only they can be nearest to a
  query in the cell. Points along a curve have thin strip-like Voronoi cells, so most grid cells
  list 1 to 4 points even far from the curve, and a query costs one table lookup, a few squared
  distances and a square root (``_cell_list_distance``). Building the grid costs ~cells²·N work
  (0.1-0.2 s for the default 256 cells and 200 points, plus a one-time numba compile of the
  builder, cached on disk).
"""
# numba-stamp: domains/base.py=4cdefd327b8a

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numba
import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._validate import as_point, positive, positive_int
from ..errors import InvalidInputError
from .base import CompiledDistance, batched, distance_function

if TYPE_CHECKING:
    from ..robot.model import Robot
    from ..scene.scene import Scene

__all__ = ["RR_LOWER", "RR_UPPER", "IKPointsDomain", "rr_collision_curve", "rr_collision_pieces"]

#: Joint limits of robots/rr.urdf [rad]; the lower bounds are our reconstruction (see the URDF).
RR_LOWER = (-0.5 * np.pi, 0.0)
RR_UPPER = (1.5 * np.pi, np.pi)

_GRID = 4001  # samples per curve to locate the box crossings
_FINE = 20001  # samples per piece for the arc-length table
_BISECT = 60  # bisection steps for a box crossing (resolves τ to 2^-60)
#: Slack of the grid's candidate test: a point is kept if somewhere in the (padded) cell its squared
#: distance is within _SLACK·U² of the least one (U² bounds that least one there). A float squared
#: distance is within 4.4e-16 of its value, relative, so this keeps every point that can tie with
#: the nearest one or beat it by rounding.
_SLACK = 1e-9
#: Absolute slack of a bisector test [rad], times the bisector's |p_i - p_j| and (1 + the
#: largest coordinate): covers the rounding of the clipping itself.
_CLIP_SLACK = 1e-12
#: Cells are widened by this fraction of their size on each side, so a query whose cell index
#: rounds into a neighbouring cell is still covered by that cell's candidates.
_PAD = 1e-6
#: Candidates a cell word holds (8 bits each, within a float's 53-bit integers).
_SLOTS = 6


@numba.njit(inline="always")
def _nearest_d2(x, data):
    # data = [n_points, dim, margin, p_0 (dim), p_1 (dim), ...]: the least squared distance.
    # Inlined into its callers (a call would increment and decrement the arrays' reference
    # counts, two atomic operations per query).
    n = int(data[0])
    dim = int(data[1])
    best = np.inf
    for i in range(n):
        b = 3 + i * dim
        d2 = 0.0
        for a in range(dim):
            diff = x[a] - data[b + a]
            d2 += diff * diff
        if d2 < best:
            best = d2
    return best


@distance_function
def _point_set_distance(x, data):
    # data = [n_points, dim, margin, p_0 (dim), p_1 (dim), ...]
    return np.sqrt(_nearest_d2(x, data)) - data[2]


@numba.njit(inline="always")
def _slot_d2(x0, x1, data, word, k):
    # Squared distance to the point whose index is byte k of the cell word; the index is
    # unsigned, so no negative-index wrap-around sits on the query's critical path.
    b = numba.uint64(3 + 2 * ((word >> (8 * k)) & 0xFF))
    d0 = x0 - data[b]
    d1 = x1 - data[b + 1]
    return d0 * d0 + d1 * d1


@distance_function
def _cell_list_distance(x, data):
    # data = [n_points, 2, margin, p_0 (2), ..., p_{n-1} (2), nx, ny, x0, y0, 1/hx, 1/hy,
    #         cell words (nx·ny), blocks]: ``_cell_lists``. Inside the grid, the minimum over
    # the cell's candidates, which hold every point that can give the scan's minimum there, so
    # the value is ``_point_set_distance``'s bit for bit (the same squared distances of the same
    # coordinates, and a minimum does not depend on the order); outside the grid, the scan
    # itself. The walk engine waits for each value before its next step, so this is written
    # for latency: one table load, then six independent squared distances, a tree of minima,
    # and no branch that many queries mispredict.
    n = int(data[0])
    g = 3 + 2 * n
    # A product rounds differently from a quotient, but only by ulps: the padded cells cover it.
    fx = (x[0] - data[g + 2]) * data[g + 4]
    fy = (x[1] - data[g + 3]) * data[g + 5]
    if 0.0 <= fx < data[g] and 0.0 <= fy < data[g + 1]:
        word = int(data[numba.uint64(g + 6 + int(fx) * int(data[g + 1]) + int(fy))])
        if word >= 0:  # six 8-bit point indices, unused ones repeating the first
            x0, x1 = x[0], x[1]
            e0 = _slot_d2(x0, x1, data, word, 0)
            e1 = _slot_d2(x0, x1, data, word, 1)
            e2 = _slot_d2(x0, x1, data, word, 2)
            e3 = _slot_d2(x0, x1, data, word, 3)
            e4 = _slot_d2(x0, x1, data, word, 4)
            e5 = _slot_d2(x0, x1, data, word, 5)
            e0 = e1 if e1 < e0 else e0
            e2 = e3 if e3 < e2 else e2
            e4 = e5 if e5 < e4 else e4
            e0 = e2 if e2 < e0 else e0
            e0 = e4 if e4 < e0 else e0
            return np.sqrt(e0) - data[2]
        # Otherwise -word is the offset of a block [count, x_1, y_1, ..., x_count, y_count].
        s = -word
        best = np.inf
        for b in range(s + 1, s + 1 + 2 * int(data[s]), 2):
            d0 = x[0] - data[b]
            d1 = x[1] - data[b + 1]
            d2 = d0 * d0 + d1 * d1
            best = d2 if d2 < best else best
        return np.sqrt(best) - data[2]
    return np.sqrt(_nearest_d2(x, data)) - data[2]


@numba.njit(cache=True)
def _beyond_bisector(pts, j, i, x0, x1, y0, y1, slack2, abs_slack):
    """Whether all of the rectangle [x0, x1] × [y0, y1] lies outside the half-plane
    {q : |q - p_j|² ≤ |q - p_i|² + slack2} (so p_j is never nearest there)."""
    ux, uy = pts[i, 0] - pts[j, 0], pts[i, 1] - pts[j, 1]
    mx, my = 0.5 * (pts[i, 0] + pts[j, 0]), 0.5 * (pts[i, 1] + pts[j, 1])
    lim = 0.5 * slack2 + abs_slack * np.sqrt(ux * ux + uy * uy)
    return (
        (x0 - mx) * ux + (y0 - my) * uy > lim
        and (x1 - mx) * ux + (y0 - my) * uy > lim
        and (x1 - mx) * ux + (y1 - my) * uy > lim
        and (x0 - mx) * ux + (y1 - my) * uy > lim
    )


@numba.njit(cache=True, inline="always")
def _half_plane(pts, i, pjx, pjy, slack2, abs_slack):
    """The half-plane (q - m)·u <= lim where q is no farther from p_j than from p_i (slackened):
    returns (ux, uy, mx, my, lim), u = p_i - p_j and m their midpoint."""
    ux, uy = pts[i, 0] - pjx, pts[i, 1] - pjy
    mx, my = 0.5 * (pts[i, 0] + pjx), 0.5 * (pts[i, 1] + pjy)
    return ux, uy, mx, my, 0.5 * slack2 + abs_slack * np.sqrt(ux * ux + uy * uy)


@numba.njit(cache=True)
def _meets_voronoi(pts, j, nbr_ptr, nbr, x0, x1, y0, y1, slack2, abs_slack, bx, by, cx, cy):
    """Whether the rectangle [x0, x1] × [y0, y1] meets point j's slackened Voronoi cell:
    {q : |q - p_j|² ≤ |q - p_i|² + slack2 for every neighbour i}. Each condition is the
    half-plane (q - (p_i + p_j)/2)·(p_i - p_j) ≤ slack2/2; the rectangle is clipped by each
    (Sutherland-Hodgman) and the answer is whether anything is left. bx, by, cx, cy are
    scratch buffers with room for 4 + (neighbours) vertices."""
    pjx, pjy = pts[j, 0], pts[j, 1]
    # The rectangle's corners decide most pairs: a half-plane that holds all four cannot
    # clip, one that holds none empties the rectangle.
    n_clip = 0
    for t in range(nbr_ptr[j], nbr_ptr[j + 1]):
        i = nbr[t]
        ux, uy, mx, my, lim = _half_plane(pts, i, pjx, pjy, slack2, abs_slack)
        inside = 0
        if (x0 - mx) * ux + (y0 - my) * uy <= lim:
            inside += 1
        if (x1 - mx) * ux + (y0 - my) * uy <= lim:
            inside += 1
        if (x1 - mx) * ux + (y1 - my) * uy <= lim:
            inside += 1
        if (x0 - mx) * ux + (y1 - my) * uy <= lim:
            inside += 1
        if inside == 0:
            return False
        if inside < 4:
            n_clip += 1
    if n_clip <= 1:
        return True  # one half-plane that keeps a corner leaves a nonempty piece
    bx[0], bx[1], bx[2], bx[3] = x0, x1, x1, x0
    by[0], by[1], by[2], by[3] = y0, y0, y1, y1
    m = 4
    for t in range(nbr_ptr[j], nbr_ptr[j + 1]):
        i = nbr[t]
        ux, uy, mx, my, lim = _half_plane(pts, i, pjx, pjy, slack2, abs_slack)
        k = 0
        for a in range(m):
            b = a + 1 if a + 1 < m else 0
            fa = (bx[a] - mx) * ux + (by[a] - my) * uy - lim
            fb = (bx[b] - mx) * ux + (by[b] - my) * uy - lim
            if fa <= 0.0:
                cx[k], cy[k] = bx[a], by[a]
                k += 1
            if (fa <= 0.0) != (fb <= 0.0):
                s = fa / (fa - fb)
                cx[k], cy[k] = bx[a] + s * (bx[b] - bx[a]), by[a] + s * (by[b] - by[a])
                k += 1
        if k == 0:
            return False
        for a in range(k):
            bx[a], by[a] = cx[a], cy[a]
        m = k
    return True


@numba.njit(cache=True)
def _cell_candidates(pts, nbr_ptr, nbr, lower, h, cells):
    """Every point whose slackened Voronoi cell meets each padded grid cell.

    Args:
        pts: (N, 2) the points [rad].
        nbr_ptr, nbr: Delaunay neighbours, CSR (``_neighbours``).
        lower: (2,) lower corner of the grid [rad].
        h: (2,) cell size [rad].
        cells: cells per axis.

    Returns:
        (start (cells² + 1,), indices (m,)): cell i·cells + j lists indices[start[c]:start[c + 1]],
        in increasing order.
    """
    n = pts.shape[0]
    scale = 1.0 + max(np.abs(pts).max(), np.abs(lower).max(), np.abs(lower + cells * h).max())
    abs_slack = _CLIP_SLACK * scale
    room = 4 + 2 * (np.diff(nbr_ptr).max() if n > 0 else 0) + 4
    bx, by, cx, cy = np.empty(room), np.empty(room), np.empty(room), np.empty(room)
    near = np.empty(n, dtype=np.int64)
    start = np.empty(cells * cells + 1, dtype=np.int64)
    out = np.empty(4 * cells * cells + n, dtype=np.int64)
    m = 0
    tol2 = (1.0 + _SLACK) ** 2
    for ix in range(cells):
        x0 = lower[0] + ix * h[0] - _PAD * h[0]
        x1 = x0 + h[0] + 2 * _PAD * h[0]
        for iy in range(cells):
            y0 = lower[1] + iy * h[1] - _PAD * h[1]
            y1 = y0 + h[1] + 2 * _PAD * h[1]
            start[ix * cells + iy] = m
            # Prefilter: the nearest point to any query in the cell is within U (the least
            # distance from a point to the cell's farthest corner), so only points within U of
            # the cell can be nearest.
            reach2 = np.inf
            cx0, cy0 = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
            centre, centre2 = 0, np.inf
            for j in range(n):
                fx = max(abs(pts[j, 0] - x0), abs(pts[j, 0] - x1))
                fy = max(abs(pts[j, 1] - y0), abs(pts[j, 1] - y1))
                reach2 = min(reach2, fx * fx + fy * fy)
                d2 = (pts[j, 0] - cx0) ** 2 + (pts[j, 1] - cy0) ** 2
                if d2 < centre2:
                    centre, centre2 = j, d2
            k = 0
            for j in range(n):
                dx = max(x0 - pts[j, 0], pts[j, 0] - x1, 0.0)
                dy = max(y0 - pts[j, 1], pts[j, 1] - y1, 0.0)
                if dx * dx + dy * dy <= reach2 * tol2:
                    near[k] = j
                    k += 1
            # Exact test: the squared distance to the nearest point is at most U² in the cell.
            slack2 = _SLACK * reach2
            for t in range(k):
                j = near[t]
                keep = k == 1 or j == centre
                # Any other point gives a valid bisector test; the one nearest the cell's
                # centre rules out most candidates at once, before the Delaunay neighbours.
                if not keep and _beyond_bisector(pts, j, centre, x0, x1, y0, y1, slack2, abs_slack):
                    continue
                if keep or _meets_voronoi(
                    pts, j, nbr_ptr, nbr, x0, x1, y0, y1, slack2, abs_slack, bx, by, cx, cy
                ):
                    if m == out.shape[0]:
                        grown = np.empty(2 * m, dtype=np.int64)
                        grown[:m] = out
                        out = grown
                    out[m] = j
                    m += 1
    start[cells * cells] = m
    return start, out[:m]


def _neighbours(points: NDArray[np.float64]) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Delaunay neighbours of each point, CSR (indptr (n + 1,), indices).

    Any subset of the other points gives a correct candidate test (fewer bisectors only keep
    more points); the Delaunay neighbours are the ones whose bisectors bound the Voronoi cells.
    Joggled input ("QJ") covers the degenerate sets Qhull rejects (collinear points); if even
    that fails, no neighbours: every point that passes the distance prefilter is kept.
    """
    from scipy.spatial import Delaunay, QhullError

    n = len(points)
    if n >= 3:
        for options in (None, "QJ"):
            try:
                ptr, idx = Delaunay(points, qhull_options=options).vertex_neighbor_vertices
            except QhullError:
                continue
            return ptr.astype(np.int64), idx.astype(np.int64)
    return np.zeros(n + 1, dtype=np.int64), np.zeros(0, dtype=np.int64)


def _cell_lists(
    points: NDArray[np.float64], lower: NDArray[np.float64], upper: NDArray[np.float64], cells: int
) -> NDArray[np.float64]:
    """The grid part of ``_cell_list_distance``'s data: a cells × cells grid over the box and,
    per cell, every point whose Voronoi cell meets it.

    Only those points can be nearest to a query in the cell, and there are few of them (1 to 4
    for most cells, even far from the curve, since the Voronoi cells of points along a curve are
    thin strips). The test is made with slack, so a point that ties with the nearest one, or
    beats it by rounding, is kept: the cell's minimum is then the scan's minimum, bit for bit.

    Args:
        points: (N, 2) the collision points [rad], stored at data[3:3 + 2N] before this part.
        lower, upper: (2,) the box the grid covers [rad].
        cells: cells per axis.

    Returns:
        float64 array [cells, cells, x0, y0, 1/hx, 1/hy, words (cells²), blocks], with
        h = (upper - lower) / cells the cell size [rad]. Cell (i, j) is word i·cells + j, a
        float with an integer value: ≥ 0, six 8-bit point indices (byte k the k-th; a cell with
        fewer candidates repeats its first); < 0, minus the data offset of a block [count,
        x_1, y_1, ..., x_count, y_count] of its candidates' coordinates (cells with more than
        six candidates, and every cell when N > 256).
    """
    pts = np.ascontiguousarray(points, dtype=np.float64)
    n = pts.shape[0]
    lo = np.asarray(lower, dtype=np.float64)
    h = (np.asarray(upper, dtype=np.float64) - lo) / cells
    ptr, idx = _neighbours(pts)
    start, which = _cell_candidates(pts, ptr, idx, lo, h, cells)
    count = np.diff(start)
    if count.min() < 1:  # the point nearest the cell's centre always passes
        raise RuntimeError("IK-points grid: a cell without candidates (a bug)")
    words = np.zeros(cells * cells, dtype=np.int64)
    small = count <= _SLOTS if n <= 256 else np.zeros(count.shape, dtype=bool)
    for k in range(_SLOTS):
        slot = which[start[:-1] + np.minimum(k, count - 1)]
        words[small] |= slot[small] << (8 * k)
    blocks = []
    at = 3 + 2 * n + 6 + cells * cells  # data offset of the first block
    for c in np.flatnonzero(~small):
        rows = which[start[c] : start[c + 1]]
        words[c] = -at
        blocks.append(np.concatenate([[len(rows)], pts[rows].reshape(-1)]))
        at += 1 + 2 * len(rows)
    header = np.array([cells, cells, lo[0], lo[1], 1.0 / h[0], 1.0 / h[1]])
    return np.concatenate([header, words.astype(np.float64), *blocks])


@dataclass(frozen=True)
class _Piece:
    """A part of a collision curve inside the box: curve(τ) for τ in [ta, tb]."""

    curve: Callable[[NDArray[np.float64]], NDArray[np.float64]]
    ta: float
    tb: float

    def resample(self, n: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """n points equally spaced in arc length, endpoints included.

        Returns:
            (points (n, 2) [rad], arc length between consecutive points (n - 1,) [rad]). The points
            lie exactly on the curve; the arcs are measured on 64 sub-samples per step, so they are
            the spacing actually achieved rather than the target L / (n - 1).
        """
        tau = np.linspace(self.ta, self.tb, max(_FINE, 20 * n))
        pts = self.curve(tau)
        arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
        if n == 1 or arc[-1] == 0.0:
            return pts[:1].repeat(n, axis=0), np.zeros(n - 1)
        # Invert the arc-length table, then evaluate the exact curve: the points lie on the curve.
        knots = np.interp(np.linspace(0.0, arc[-1], n), arc, tau)
        sub = knots[:-1, None] + np.linspace(0.0, 1.0, 65)[None, :] * np.diff(knots)[:, None]
        fine = self.curve(sub.reshape(-1)).reshape(n - 1, 65, 2)
        steps = np.sum(np.linalg.norm(np.diff(fine, axis=1), axis=2), axis=1)
        return self.curve(knots), steps

    def length(self) -> float:
        pts = self.curve(np.linspace(self.ta, self.tb, _FINE))
        return float(np.sum(np.linalg.norm(np.diff(pts, axis=0), axis=1)))


def _check_setup(obstacle: ArrayLike, lengths: ArrayLike, lower: ArrayLike, upper: ArrayLike):
    p = as_point(obstacle, "obstacle", 2)
    ls = as_point(lengths, "lengths", 2)
    for k in range(2):
        positive(ls[k], f"lengths[{k}]")
    lo = as_point(lower, "lower", 2)
    hi = as_point(upper, "upper", 2)
    if np.any(lo >= hi):
        raise InvalidInputError(
            f"need lower < upper, got {lo.tolist()} and {hi.tolist()}", name="lower", value=lower
        )
    r = float(np.hypot(*p))
    l1, l2 = float(ls[0]), float(ls[1])
    if r < 1e-9:
        raise InvalidInputError(
            "obstacle at the base: every configuration is in collision; move it off the origin",
            name="obstacle",
            value=obstacle,
        )
    if abs(r - l1) < 1e-9:
        raise InvalidInputError(
            f"obstacle at distance |p| = l1 = {l1} from the base is degenerate "
            "(joint 2 passes through it); move it off that circle",
            name="obstacle",
            value=obstacle,
        )
    if abs(r - l1) > l2:
        raise InvalidInputError(
            f"obstacle at distance {r} [m] is out of reach of link 2 "
            f"(reachable: |p| in [{max(l1 - l2, 0.0)}, {l1 + l2}] with l1 = "
            f"{l1}, l2 = {l2}); no configuration collides",
            name="obstacle",
            value=obstacle,
        )
    return p, l1, l2, lo, hi


def _link2_curve(p: NDArray[np.float64], l1: float, l2: float):
    """Both elbow branches as one curve of τ ∈ [-1, 1] (τ = 0: the q2 = 0 turning point)."""
    r2 = float(p @ p)
    r = np.sqrt(r2)
    theta = float(np.arctan2(p[1], p[0]))
    s_lo, s_hi = abs(r - l1), min(r + l1, l2)

    def curve(tau: NDArray[np.float64]) -> NDArray[np.float64]:
        tau = np.asarray(tau, dtype=float)
        # s - s_lo ∝ τ² near τ = 0 undoes the sqrt singularity of acos at the turning point.
        s = s_lo + (s_hi - s_lo) * 0.5 * (1.0 - np.cos(np.pi * np.abs(tau)))
        c = np.clip((r2 - l1 * l1 - s * s) / (2.0 * l1 * s), -1.0, 1.0)
        q2 = np.where(tau < 0, -1.0, 1.0) * np.arccos(c)
        q1 = theta - np.arctan2(s * np.sin(q2), l1 + s * np.cos(q2))
        return np.column_stack([q1, q2])

    return curve


def _link1_curve(p: NDArray[np.float64], lo: NDArray[np.float64], hi: NDArray[np.float64]):
    theta = float(np.arctan2(p[1], p[0]))

    def curve(tau: NDArray[np.float64]) -> NDArray[np.float64]:
        tau = np.asarray(tau, dtype=float)
        return np.column_stack([np.full(tau.shape, theta), lo[1] + tau * (hi[1] - lo[1])])

    return curve


def _shifted(curve, k: int):
    return lambda tau: curve(tau) + np.array([2.0 * np.pi * k, 0.0])


def _clip(curve, t0: float, t1: float, lo, hi) -> list[_Piece]:
    """The parts of curve([t0, t1]) inside the closed box, with bisected end points."""

    def inside(tau):
        q = curve(np.atleast_1d(tau))
        return np.all((q >= lo - 1e-12) & (q <= hi + 1e-12), axis=1)

    def crossing(a: float, b: float) -> float:  # inside(a) != inside(b); returns the inside end
        ia = bool(inside(a)[0])
        for _ in range(_BISECT):
            m = 0.5 * (a + b)
            if bool(inside(m)[0]) == ia:
                a = m
            else:
                b = m
        return a if ia else b

    tau = np.linspace(t0, t1, _GRID)
    mask = inside(tau)
    pieces = []
    k = 0
    while k < len(tau):
        if not mask[k]:
            k += 1
            continue
        start = k
        while k + 1 < len(tau) and mask[k + 1]:
            k += 1
        ta = tau[start] if start == 0 else crossing(tau[start - 1], tau[start])
        tb = tau[k] if k == len(tau) - 1 else crossing(tau[k + 1], tau[k])
        pieces.append(_Piece(curve, float(ta), float(tb)))
        k += 1
    return pieces


def _pieces(obstacle, lengths, lower, upper) -> list[_Piece]:
    p, l1, l2, lo, hi = _check_setup(obstacle, lengths, lower, upper)
    base = [(_link2_curve(p, l1, l2), -1.0, 1.0)]
    if np.hypot(*p) < l1:
        base.append((_link1_curve(p, lo, hi), 0.0, 1.0))
    # q1 of the raw curves lies in [θ_p - π, θ_p + π]; shifts by 2πk cover any finite box.
    kmax = int(np.ceil((max(abs(lo[0]), abs(hi[0])) + 2 * np.pi) / (2 * np.pi)))
    pieces = []
    for curve, t0, t1 in base:
        for k in range(-kmax, kmax + 1):
            pieces += _clip(_shifted(curve, k), t0, t1, lo, hi)
    if not pieces:
        raise InvalidInputError(
            f"no configuration inside the joint box [{lo.tolist()}, "
            f"{hi.tolist()}] collides with the obstacle {p.tolist()}",
            name="obstacle",
            value=obstacle,
        )
    return pieces


def _allocate(lengths: list[float], n: int) -> list[int]:
    """Split n points over pieces in proportion to their length, at least 2 each (1 if length 0)."""
    least = [1 if L == 0.0 else 2 for L in lengths]
    extra = n - sum(least)
    if extra < 0:
        raise InvalidInputError(
            f"n_points = {n} is too few for {len(lengths)} curve pieces "
            f"(need at least {sum(least)})",
            name="n_points",
            value=n,
        )
    total = sum(lengths)
    share = np.array([extra * L / total if total > 0 else 0.0 for L in lengths])
    counts = np.array(least) + np.floor(share).astype(int)
    # Largest remainders take the points that flooring left over.
    for j in np.argsort(np.floor(share) - share)[: n - int(counts.sum())]:
        counts[j] += 1
    return [int(c) for c in counts]


def _sampled(obstacle, n_points, lengths, lower, upper):
    """(point sets, largest arc spacing per piece) of the clipped curve."""
    n = positive_int(n_points, "n_points", minimum=1)
    pieces = _pieces(obstacle, lengths, lower, upper)
    arcs = [pc.length() for pc in pieces]
    counts = _allocate(arcs, n)
    out = [pc.resample(c) for pc, c in zip(pieces, counts, strict=True)]
    return [o[0] for o in out], [float(o[1].max()) if o[1].size else 0.0 for o in out]


def rr_collision_pieces(
    obstacle: ArrayLike = (0.0, 1.3),
    n_points: int = 20000,
    *,
    lengths: ArrayLike = (1.0, 1.0),
    lower: ArrayLike = RR_LOWER,
    upper: ArrayLike = RR_UPPER,
) -> list[NDArray[np.float64]]:
    """The RR collision curve inside the joint box, as equal-arc-length point sets per piece.

    Args:
        obstacle: (2,) point obstacle in the arm's plane [m].
        n_points: total number of points, split over the pieces by length.
        lengths: (2,) link lengths l1, l2 [m].
        lower, upper: (2,) joint box [rad].

    Returns:
        One (k_i, 2) array per connected piece [rad], endpoints included, points exactly on the
        curve and equally spaced in arc length along it.
    """
    return _sampled(obstacle, n_points, lengths, lower, upper)[0]


def rr_collision_curve(
    obstacle: ArrayLike = (0.0, 1.3),
    n_points: int = 20000,
    *,
    lengths: ArrayLike = (1.0, 1.0),
    lower: ArrayLike = RR_LOWER,
    upper: ArrayLike = RR_UPPER,
) -> NDArray[np.float64]:
    """``rr_collision_pieces`` stacked into one (n_points, 2) array [rad]."""
    return np.vstack(
        rr_collision_pieces(obstacle, n_points, lengths=lengths, lower=lower, upper=upper)
    )


@dataclass(frozen=True, eq=False)
class IKPointsDomain:
    """Distance to N nearly equidistant points of the RR arm's C-space collision curve.

    Attributes:
        obstacle: (2,) point obstacle [m].
        lengths: (2,) link lengths [m].
        lower, upper: (2,) joint box the curve is clipped to [rad].
        n_points: N.
        conservative: whether half the largest arc spacing is subtracted (certified bound).
        points: (N, 2) the collision points [rad].
        piece_sizes: number of points in each connected piece, in order.
        margin: subtracted from every distance [rad] (0 unless conservative).
        arc_step: largest arc-length spacing of consecutive points [rad].
        cells: grid cells per axis of the nearest-point search (0: a scan of every point; both
            give the same value bit for bit).
    """

    obstacle: NDArray[np.float64]
    lengths: NDArray[np.float64]
    lower: NDArray[np.float64]
    upper: NDArray[np.float64]
    n_points: int
    conservative: bool
    points: NDArray[np.float64] = field(repr=False)
    piece_sizes: tuple[int, ...]
    margin: float
    arc_step: float
    cells: int
    compiled: CompiledDistance = field(repr=False, compare=False)

    def __init__(
        self,
        obstacle: ArrayLike = (0.0, 1.3),
        *,
        n_points: int = 200,
        lengths: ArrayLike = (1.0, 1.0),
        lower: ArrayLike = RR_LOWER,
        upper: ArrayLike = RR_UPPER,
        conservative: bool = False,
        cells: int = 256,
    ) -> None:
        """Build the point set.

        Args:
            obstacle: (2,) point obstacle in the arm's plane [m]; the paper uses (0, 1.3).
            n_points: N_col, the paper uses 200.
            lengths: (2,) link lengths [m].
            lower, upper: (2,) joint box [rad] (default: robots/rr.urdf's limits).
            conservative: subtract half the largest arc spacing so the clearance never exceeds
                the distance to the curve (the paper does not).
            cells: the nearest point is searched among the candidates of a cells × cells grid
                over the box (module docstring): the same value as a scan of every point, bit
                for bit, 9-13 times faster per query; 0 scans every point, as the paper does.
                The default 256 is among the fastest in the walk engine (measured: 192 to 384
                alike, 128 and 512 slower); the build time grows with cells².
        """
        n = positive_int(n_points, "n_points", minimum=2)
        cells = positive_int(cells, "cells", minimum=0)
        pieces, steps = _sampled(obstacle, n, lengths, lower, upper)
        pts = np.vstack(pieces)
        # Every curve point is within half an arc step of a sample. The sub-sampled polyline
        # underestimates each arc by ~(h/64)²κ²/24 relative, far below the 1e-6 added.
        margin = 0.5 * max(steps) * (1 + 1e-6) if conservative else 0.0
        values = {
            "obstacle": as_point(obstacle, "obstacle", 2),
            "lengths": as_point(lengths, "lengths", 2),
            "lower": as_point(lower, "lower", 2),
            "upper": as_point(upper, "upper", 2),
            "n_points": n,
            "conservative": bool(conservative),
            "points": pts,
            "piece_sizes": tuple(len(pc) for pc in pieces),
            "margin": margin,
            "arc_step": max(steps),
        }
        for key, v in values.items():
            if isinstance(v, np.ndarray):
                v.flags.writeable = False
            object.__setattr__(self, key, v)
        object.__setattr__(self, "cells", cells)
        data = np.concatenate([[len(pts), 2, margin], pts.reshape(-1)])
        if cells:
            lo, hi = values["lower"], values["upper"]
            data = np.concatenate([data, _cell_lists(pts, lo, hi, cells)])
            compiled = CompiledDistance(_cell_list_distance, data)
        else:
            compiled = CompiledDistance(_point_set_distance, data)
        object.__setattr__(self, "compiled", compiled)

    @classmethod
    def from_robot(cls, robot: Robot, scene: Scene, **kwargs) -> IKPointsDomain:
        """The domain of a planar RR robot and a one-point scene (e.g. robots/rr.urdf and
        robots/rr_scene.yaml): link lengths from the model, box from the joint limits.

        Args:
            robot: a 2-joint robot whose chain is planar (``planar_chain``) with the end-effector
                frame at the tip of link 2.
            scene: exactly one sphere obstacle of radius 0 in the arm's plane.
            **kwargs: ``n_points``, ``conservative``, ``cells``.
        """
        point, lengths = _rr_setup(robot, scene)
        return cls(point, lengths=lengths, lower=robot.lower, upper=robot.upper, **kwargs)

    @staticmethod
    def applies(robot: Robot, scene: Scene) -> bool:
        """Whether ``from_robot`` can build the domain of ``robot`` in ``scene``."""
        try:
            _rr_setup(robot, scene)
        except InvalidInputError:
            return False
        return True

    @property
    def dim(self) -> int:
        return 2

    @property
    def lower_bound(self) -> bool:
        """True when ``conservative``: only then is the clearance a proven lower bound."""
        return self.conservative

    @property
    def spacing(self) -> NDArray[np.float64]:
        """Euclidean distances between consecutive points within each piece, (N - pieces,) [rad]."""
        out, start = [], 0
        for size in self.piece_sizes:
            pc = self.points[start : start + size]
            out.append(np.linalg.norm(np.diff(pc, axis=0), axis=1))
            start += size
        return np.concatenate(out)

    def collision_curve(self, n_points: int = 20000) -> NDArray[np.float64]:
        """A dense version of the same curve, (n_points, 2) [rad], for checks and plots."""
        return rr_collision_curve(
            self.obstacle, n_points, lengths=self.lengths, lower=self.lower, upper=self.upper
        )

    def clearance(self, points: ArrayLike) -> NDArray[np.float64]:
        """Distance to the nearest collision point minus ``margin``; (m, 2) -> (m,) [rad]."""
        return batched(self.compiled)(points)


def _rr_setup(robot: Robot, scene: Scene) -> tuple[tuple[float, float], tuple[float, float]]:
    """(point obstacle (x, y) [m], link lengths (l1, l2) [m]) of a planar RR arm in a one-point
    scene; raises ``InvalidInputError`` saying why it is not one."""
    from .lipschitz import planar_chain

    chain = planar_chain(robot) if robot.dim == 2 else None
    if chain is None or len(chain.parents) != 2 or robot.ee_frame is None:
        raise InvalidInputError(
            f"robot {robot.name!r} is not a planar RR arm with an end-effector frame",
            name="robot",
            value=robot.name,
        )
    l1 = float(np.linalg.norm(chain.offsets[1, :3]))
    tip = robot.model.frames[robot.frame_id(robot.ee_frame)].placement.translation
    l2 = float(np.linalg.norm(tip))
    obs = scene.obstacles
    if len(obs) != 1 or obs[0].type != "sphere" or obs[0].radius != 0.0:
        raise InvalidInputError(
            f"scene {scene.name!r}: the IK-points domain needs exactly one "
            "point obstacle (a sphere of radius 0)",
            name="scene",
            value=scene.name,
        )
    x, y, z = obs[0].position
    if abs(z) > 1e-12:
        raise InvalidInputError(
            f"scene {scene.name!r}: the point obstacle must lie in the "
            f"arm's plane z = 0, got z = {z}",
            name="scene",
            value=z,
        )
    return (float(x), float(y)), (l1, l2)

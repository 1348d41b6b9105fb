"""An exact nearest-point distance to a point cloud for compiled code: an implicit k-d tree.

``pack_cloud(points)`` sorts the points into a balanced binary tree of index ranges (the root
holds [0, N); a node [lo, hi) splits at mid = (lo + hi) // 2 along the longest side of its
points' box, after a partition on that axis) down to leaves of at most ``LEAF`` points, and
packs it into one float64 block. ``cloud_distance(data, c, x, y, z, cap)`` (numba) returns the
exact min_p |x - p| when it is below ``cap``, else +inf: a depth-first search, nearer child
first, that drops every node whose box is at least the best distance found (or ``cap``) away.
A dropped node holds no point nearer than the best, so the result is the exact minimum over
all points (the same float as a brute-force scan: each candidate's distance is the same
sqrt(dx² + dy² + dz²)); ``cap`` only prunes more.

Why a tree and not a grid: the sphere-cover kernel asks for distances at every scale (balls
touching the cloud, and enclosing balls of whole links metres away), and a tree answers both in
about log2(N / LEAF) levels, exactly. Exact everywhere keeps the distance to the cloud
1-Lipschitz, which the kernel's skips and the walks' memo rest on (``domains.spheres``).

Block layout (float64, offsets from the block's start c)::

    [0] N   [1] depth D (leaves are the nodes 2^D - 1 .. 2^(D+1) - 2)   [2] nodes 2^(D+1) - 1
    [3] offset of the points   [4..7] unused
    boxes:  6 per node, node i at 8 + 6 i: [lo x, lo y, lo z, hi x, hi y, hi z] [m]
    points: 3 per point, in tree order [m]
"""

from __future__ import annotations

import numba
import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["LEAF", "cloud_distance", "pack_cloud", "packed_cloud_distances"]

#: Most points of a leaf.
LEAF = 8
_HEAD = 8


def _depth(n: int) -> int:
    """The smallest D with ceil(n / 2^D) <= LEAF (every leaf then holds >= 1 point)."""
    d = 0
    while -(-n // (1 << d)) > LEAF:
        d += 1
    return d


def pack_cloud(points: ArrayLike) -> NDArray[np.float64]:
    """The packed tree of points (N, 3) [m], N >= 1, finite (layout: module docstring)."""
    pts = np.ascontiguousarray(points, dtype=np.float64).reshape(-1, 3)
    n = pts.shape[0]
    depth = _depth(n)
    order = np.arange(n)
    ranges = [(0, n)]
    for _level in range(depth):
        nxt = []
        for lo, hi in ranges:
            mid = (lo + hi) // 2
            if hi - lo > 1:
                idx = order[lo:hi]
                sub = pts[idx]
                axis = int(np.argmax(sub.max(axis=0) - sub.min(axis=0)))
                part = np.argpartition(sub[:, axis], mid - lo)
                order[lo:hi] = idx[part]
            nxt += [(lo, mid), (mid, hi)]
        ranges = nxt
    sorted_pts = pts[order]
    n_nodes = (1 << (depth + 1)) - 1
    boxes = np.empty((n_nodes, 6))
    first_leaf = (1 << depth) - 1
    starts = np.array([lo for lo, _ in ranges], dtype=np.intp)
    ends = np.array([hi for _, hi in ranges], dtype=np.intp)
    nonempty = ends > starts
    leaf_lo = np.full((len(ranges), 3), np.inf)
    leaf_hi = np.full((len(ranges), 3), -np.inf)
    if np.any(nonempty):
        s = starts[nonempty]
        leaf_lo[nonempty] = np.minimum.reduceat(sorted_pts, s, axis=0)
        leaf_hi[nonempty] = np.maximum.reduceat(sorted_pts, s, axis=0)
    boxes[first_leaf:, :3], boxes[first_leaf:, 3:] = leaf_lo, leaf_hi
    for level in range(depth - 1, -1, -1):
        a, b = (1 << level) - 1, (1 << (level + 1)) - 1
        left = np.arange(a, b) * 2 + 1
        boxes[a:b, :3] = np.minimum(boxes[left, :3], boxes[left + 1, :3])
        boxes[a:b, 3:] = np.maximum(boxes[left, 3:], boxes[left + 1, 3:])
    head = np.zeros(_HEAD)
    head[:4] = [n, depth, n_nodes, _HEAD + 6 * n_nodes]
    return np.concatenate([head, boxes.reshape(-1), sorted_pts.reshape(-1)])


@numba.njit(inline="always")
def _box_d2(data, b, x, y, z):  # pragma: no cover - compiled
    """Squared distance from (x, y, z) to the box at data[b] (0 inside)."""
    dx = max(data[b] - x, 0.0, x - data[b + 3])
    dy = max(data[b + 1] - y, 0.0, y - data[b + 4])
    dz = max(data[b + 2] - z, 0.0, z - data[b + 5])
    return dx * dx + dy * dy + dz * dz


@numba.njit(cache=True)
def cloud_distance(data, c, x, y, z, cap):  # pragma: no cover - compiled
    """min_p |(x, y, z) - p| over the cloud packed at data[c] if below ``cap``, else +inf."""
    n = int(data[c])
    depth = int(data[c + 1])
    ob = c + _HEAD
    op = c + int(data[c + 3])
    first_leaf = (1 << depth) - 1
    best2 = cap * cap if cap < np.inf else np.inf
    # One far child per level waits on the stack: D + 1 entries of (node, lo, hi).
    stack = np.empty(3 * (depth + 2), dtype=np.int64)
    stack[0], stack[1], stack[2] = 0, 0, n
    sp = 1
    while sp > 0:
        sp -= 1
        node, lo, hi = stack[3 * sp], stack[3 * sp + 1], stack[3 * sp + 2]
        if _box_d2(data, ob + 6 * node, x, y, z) >= best2:
            continue
        if node >= first_leaf:
            for k in range(lo, hi):
                p = op + 3 * k
                dx, dy, dz = x - data[p], y - data[p + 1], z - data[p + 2]
                d2 = dx * dx + dy * dy + dz * dz
                if d2 < best2:
                    best2 = d2
            continue
        mid = (lo + hi) // 2
        left = 2 * node + 1
        dl = _box_d2(data, ob + 6 * left, x, y, z)
        dr = _box_d2(data, ob + 6 * (left + 1), x, y, z)
        # The nearer child goes on top, so it is searched first.
        if dl <= dr:
            if dr < best2:
                stack[3 * sp], stack[3 * sp + 1], stack[3 * sp + 2] = left + 1, mid, hi
                sp += 1
            if dl < best2:
                stack[3 * sp], stack[3 * sp + 1], stack[3 * sp + 2] = left, lo, mid
                sp += 1
        else:
            if dl < best2:
                stack[3 * sp], stack[3 * sp + 1], stack[3 * sp + 2] = left, lo, mid
                sp += 1
            if dr < best2:
                stack[3 * sp], stack[3 * sp + 1], stack[3 * sp + 2] = left + 1, mid, hi
                sp += 1
    if cap < np.inf and not best2 < cap * cap:
        return np.inf
    return np.sqrt(best2)


@numba.njit(cache=True)
def _many(block, queries, cap):  # pragma: no cover - compiled
    out = np.empty(queries.shape[0])
    for i in range(queries.shape[0]):
        out[i] = cloud_distance(block, 0, queries[i, 0], queries[i, 1], queries[i, 2], cap)
    return out


def packed_cloud_distances(
    block: ArrayLike, queries: ArrayLike, cap: float = np.inf
) -> NDArray[np.float64]:
    """``cloud_distance`` of the packed block at queries (m, 3) [m] -> (m,) [m]."""
    b = np.ascontiguousarray(block, dtype=np.float64)
    q = np.ascontiguousarray(queries, dtype=np.float64).reshape(-1, 3)
    return _many(b, q, float(cap))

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

Cheaper bounds, for culling (``cloud_bound``, ``cloud_bounds``): the exact distances D(n) at the
nodes n of a grid over the cloud's box grown by ``GRID_MARGIN`` (at most ``GRID_NODES`` nodes,
measured once at packing with the tree itself), and, at x, the largest D(n) - |x - n| over the
eight corners n of x's grid cell (clamped into the grid). The distance is 1-Lipschitz, so this
never exceeds it (a relative 1e-9 and 1e-12 m are also taken off, for rounding), and the least
D(n) + |x - n| (raised a little) is never below it; both are O(1), and at most √3 grid steps
loose inside the grid. The best of eight corners, not the nearest node alone: a fresh query of
MBM's box scene as a 5 mm cloud took 2.7-3.6 µs against 6.8, the tree searched less.

Block layout (float64, offsets from the block's start c)::

    [0] N   [1] depth D (leaves are the nodes 2^D - 1 .. 2^(D+1) - 2)   [2] nodes 2^(D+1) - 1
    [3] offset of the points   [4] offset of the grid   [5..7] unused
    boxes:  6 per node, node i at 8 + 6 i: [lo x, lo y, lo z, hi x, hi y, hi z] [m]
    points: 3 per point, in tree order [m]
    grid:   [origin x, y, z, step h, nx, ny, nz, 0], then nx·ny·nz lower bounds of D at the
            nodes origin + (i, j, k)·h, index (i·ny + j)·nz + k [m]
"""

from __future__ import annotations

import numba
import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["GRID_MARGIN", "GRID_NODES", "LEAF", "cloud_bound", "cloud_bounds", "cloud_distance",
           "cloud_nearest", "cloud_search", "cloud_stack", "pack_cloud", "packed_cloud_bounds",
           "packed_cloud_distances"]  # fmt: skip

#: Most points of a leaf.
LEAF = 8
_HEAD = 8
#: The culling grid: its box is the cloud's grown by this [m], with at most this many nodes
#: (and steps of at least 1 cm).
GRID_MARGIN = 0.3
GRID_NODES = 400_000
_GRID_MIN_STEP = 0.01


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
    order = _build_order(pts, depth)
    ranges = [(0, n)]
    for _level in range(depth):
        ranges = [r for lo, hi in ranges for r in ((lo, (lo + hi) // 2), ((lo + hi) // 2, hi))]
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
    head[:5] = [n, depth, n_nodes, _HEAD + 6 * n_nodes, _HEAD + 6 * n_nodes + 3 * n]
    tree = np.concatenate([head, boxes.reshape(-1), sorted_pts.reshape(-1)])
    return np.concatenate([tree, _grid(pts, tree)])


def _grid(pts: NDArray[np.float64], tree: NDArray[np.float64]) -> NDArray[np.float64]:
    """The culling grid's block (layout: module docstring), its distances from ``tree`` (the
    block so far: header, boxes and points)."""
    lo = pts.min(axis=0) - GRID_MARGIN
    hi = pts.max(axis=0) + GRID_MARGIN
    volume = float(np.prod(hi - lo))
    h = max(_GRID_MIN_STEP, (volume / GRID_NODES) ** (1.0 / 3.0))
    dims = np.ceil((hi - lo) / h).astype(int) + 1
    while np.prod(dims) > GRID_NODES:
        h *= 1.05
        dims = np.ceil((hi - lo) / h).astype(int) + 1
    dims = np.maximum(dims, 2)  # a cell has two corners a side
    axes = [lo[a] + np.arange(dims[a]) * h for a in range(3)]  # the kernel's origin + i·h
    nodes = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    # This tree, not cKDTree: for a node far from a surface cloud cKDTree took about 200 µs
    # (3 µs here), and a grid of 400,000 such nodes minutes.
    d = _many(tree, nodes, np.inf)
    d = d - 1e-9 * d - 1e-12  # below the rounding of the true distance
    head = np.array([*lo, h, *dims, 0.0])
    return np.concatenate([head, d])


@numba.njit(cache=True)
def _build_order(pts, depth):  # pragma: no cover - compiled
    """The tree order of the points: level by level, each node's range [lo, hi) partitioned
    at mid = (lo + hi) // 2 along the longest side of its points' box (quickselect)."""
    n = pts.shape[0]
    order = np.arange(n)
    key = np.empty(n)
    for level in range(depth):
        for j in range(1 << level):
            # The range of node j of this level, from halving [0, n) level times.
            lo, hi = 0, n
            for bit in range(level - 1, -1, -1):
                mid = (lo + hi) // 2
                if (j >> bit) & 1:
                    lo = mid
                else:
                    hi = mid
            if hi - lo < 2:
                continue
            mid = (lo + hi) // 2
            axis, width = 0, -1.0
            for a in range(3):
                vmin, vmax = np.inf, -np.inf
                for k in range(lo, hi):
                    v = pts[order[k], a]
                    vmin = min(vmin, v)
                    vmax = max(vmax, v)
                if vmax - vmin > width:
                    axis, width = a, vmax - vmin
            for k in range(lo, hi):
                key[k] = pts[order[k], axis]
            _select(order, key, lo, hi - 1, mid)
    return order


@numba.njit(cache=True)
def _select(order, key, left, right, kth):  # pragma: no cover - compiled
    """Quickselect on order[left..right] by key (moved along): after it, key[kth] is the
    kth smallest, none before is larger and none after is smaller."""
    while right > left:
        pivot = key[(left + right) // 2]
        i, j = left, right
        while i <= j:
            while key[i] < pivot:
                i += 1
            while key[j] > pivot:
                j -= 1
            if i <= j:
                key[i], key[j] = key[j], key[i]
                order[i], order[j] = order[j], order[i]
                i += 1
                j -= 1
        if kth <= j:
            right = j
        elif kth >= i:
            left = i
        else:
            return


@numba.njit(inline="always")
def _box_d2(data, b, x, y, z):  # pragma: no cover - compiled
    """Squared distance from (x, y, z) to the box at data[b] (0 inside)."""
    dx = max(data[b] - x, 0.0, x - data[b + 3])
    dy = max(data[b + 1] - y, 0.0, y - data[b + 4])
    dz = max(data[b + 2] - z, 0.0, z - data[b + 5])
    return dx * dx + dy * dy + dz * dz


@numba.njit(cache=True)
def cloud_stack(data, c):  # pragma: no cover - compiled
    """Scratch for ``cloud_search`` on the cloud at data[c]: one far child per level waits on
    the stack, D + 1 entries of (node, lo, hi)."""
    return np.empty(3 * (int(data[c + 1]) + 2), dtype=np.int64)


@numba.njit(cache=True)
def cloud_distance(data, c, x, y, z, cap):  # pragma: no cover - compiled
    """min_p |(x, y, z) - p| over the cloud packed at data[c] if below ``cap``, else +inf."""
    return cloud_search(data, c, x, y, z, cap, cloud_stack(data, c))


@numba.njit(cache=True)
def cloud_search(data, c, x, y, z, cap, stack):  # pragma: no cover - compiled
    """``cloud_distance`` with its scratch (``cloud_stack``) given: a loop over many queries
    allocates it once."""
    return cloud_nearest(data, c, x, y, z, cap, stack)[0]


@numba.njit(cache=True)
def cloud_nearest(data, c, x, y, z, cap, stack):  # pragma: no cover - compiled
    """(``cloud_search``'s distance, the index in tree order of a point at that distance, -1
    when none is below ``cap``): the one search of the module docstring."""
    n = int(data[c])
    depth = int(data[c + 1])
    ob = c + _HEAD
    op = c + int(data[c + 3])
    first_leaf = (1 << depth) - 1
    best2 = cap * cap if cap < np.inf else np.inf
    arg = -1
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
                    best2, arg = d2, k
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
        return np.inf, -1
    return np.sqrt(best2), arg


@numba.njit(cache=True)
def cloud_bound(data, c, x, y, z):  # pragma: no cover - compiled
    """A lower bound of min_p |(x, y, z) - p| from the cloud's grid (module docstring)."""
    return cloud_bounds(data, c, x, y, z)[0]


#: Relative and absolute slack [m] that puts ``cloud_bounds``' upper bound above cKDTree's
#: rounding and the lowering of the stored node distances.
_UP_REL, _UP_ABS = 1e-8, 1e-10


@numba.njit(cache=True)
def cloud_bounds(data, c, x, y, z):  # pragma: no cover - compiled
    """(lower, upper) bounds of min_p |(x, y, z) - p| from the cloud's grid: the best of
    D(n) ∓ |x - n| over the corners n of x's cell, the upper one raised by a relative 1e-8 and
    1e-10 m (the distance is 1-Lipschitz)."""
    g = c + int(data[c + 4])
    h = data[g + 3]
    nx, ny, nz = int(data[g + 4]), int(data[g + 5]), int(data[g + 6])
    # The corners of x's cell (clamped into the grid): each bounds it; the best of them.
    i0 = min(max(int(np.floor((x - data[g]) / h)), 0), nx - 2)
    j0 = min(max(int(np.floor((y - data[g + 1]) / h)), 0), ny - 2)
    k0 = min(max(int(np.floor((z - data[g + 2]) / h)), 0), nz - 2)
    lo, hi = -np.inf, np.inf
    for i in range(i0, i0 + 2):
        dx = x - (data[g] + i * h)
        for j in range(j0, j0 + 2):
            dy = y - (data[g + 1] + j * h)
            for k in range(k0, k0 + 2):
                dz = z - (data[g + 2] + k * h)
                node = data[g + 8 + (i * ny + j) * nz + k]
                off = np.sqrt(dx * dx + dy * dy + dz * dz)
                lo = max(lo, node - off)
                hi = min(hi, node + off)
    return lo, hi * (1.0 + _UP_REL) + _UP_ABS


@numba.njit(cache=True)
def _bounds(block, queries):  # pragma: no cover - compiled
    out = np.empty(queries.shape[0])
    for i in range(queries.shape[0]):
        out[i] = cloud_bound(block, 0, queries[i, 0], queries[i, 1], queries[i, 2])
    return out


def packed_cloud_bounds(block: ArrayLike, queries: ArrayLike) -> NDArray[np.float64]:
    """``cloud_bound`` of the packed block at queries (m, 3) [m] -> (m,) [m]."""
    b = np.ascontiguousarray(block, dtype=np.float64)
    return _bounds(b, np.ascontiguousarray(queries, dtype=np.float64).reshape(-1, 3))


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

"""Compiled candidate search of ``CloudDistance``: the points of a cloud that may be nearer to a
robot geometry than a given distance.

``cloud_candidates`` walks the cloud's k-d tree (``wosmanip.scene.cloud_tree``), dropping every
node whose box is at least ``reach`` from the geometry's bounding-sphere centre, and keeps the
points p with |p - c| < reach and sd_box(p) < cap, sd_box being the exact signed distance to a
box that holds the geometry (``wosmanip.scene.sdf`` row): both are lower bounds of the
geometry's distance to p (plus the sphere's radius for the first), so a point left out is at
least that far. In numpy the same filter took most of an exact query against a cloud.
"""
# numba-stamp: scene/cloud_tree.py=36500bdf365e scene/sdf.py=814f626b7044

from __future__ import annotations

import numba
import numpy as np

from ..scene.cloud_tree import cloud_nearest, cloud_stack
from ..scene.sdf import _sd

__all__ = ["cloud_candidates", "hull_bounds", "nearest_points"]

_HEAD = 8  # cloud_tree's block header


@numba.njit(cache=True)
def cloud_candidates(block, cx, cy, cz, reach, row, cap, glo, ghi):  # pragma: no cover
    """(indices (m,) into the block's points in tree order, sd_box (m,)) of the points with
    |p - c| < reach and sd_row(p) < cap (module docstring). A node is also dropped when its box
    is at least ``cap`` from the world box [glo, ghi] (3,) that holds the row's shape: every
    point of the node is then at least that far from the shape."""
    n = int(block[0])
    depth = int(block[1])
    ob = _HEAD
    op = int(block[3])
    first_leaf = (1 << depth) - 1
    reach2 = reach * reach
    # A point with sd < cap <= 0 lies inside the shape, inside its box: gap 0.
    gap2 = cap * cap if cap > 0.0 else 0.0
    stack = np.empty(3 * (depth + 2), dtype=np.int64)
    stack[0], stack[1], stack[2] = 0, 0, n
    sp = 1
    idx = np.empty(64, dtype=np.int64)
    val = np.empty(64)
    m = 0
    while sp > 0:
        sp -= 1
        node, lo, hi = stack[3 * sp], stack[3 * sp + 1], stack[3 * sp + 2]
        b = ob + 6 * node
        dx = max(block[b] - cx, 0.0, cx - block[b + 3])
        dy = max(block[b + 1] - cy, 0.0, cy - block[b + 4])
        dz = max(block[b + 2] - cz, 0.0, cz - block[b + 5])
        if dx * dx + dy * dy + dz * dz >= reach2:
            continue
        gx = max(block[b] - ghi[0], 0.0, glo[0] - block[b + 3])
        gy = max(block[b + 1] - ghi[1], 0.0, glo[1] - block[b + 4])
        gz = max(block[b + 2] - ghi[2], 0.0, glo[2] - block[b + 5])
        g2 = gx * gx + gy * gy + gz * gz
        if g2 >= gap2 and (cap > 0.0 or g2 > 0.0):
            continue
        if node >= first_leaf:
            for k in range(lo, hi):
                p = op + 3 * k
                x, y, z = block[p], block[p + 1], block[p + 2]
                ex, ey, ez = x - cx, y - cy, z - cz
                if ex * ex + ey * ey + ez * ez >= reach2:
                    continue
                s = _sd(row, 0, x, y, z)
                if s < cap:
                    if m == idx.shape[0]:
                        idx = np.concatenate((idx, np.empty(m, dtype=np.int64)))
                        val = np.concatenate((val, np.empty(m)))
                    idx[m] = k
                    val[m] = s
                    m += 1
            continue
        mid = (lo + hi) // 2
        left = 2 * node + 1
        stack[3 * sp], stack[3 * sp + 1], stack[3 * sp + 2] = left + 1, mid, hi
        stack[3 * sp + 3], stack[3 * sp + 4], stack[3 * sp + 5] = left, lo, mid
        sp += 2
    return idx[:m], val[:m]


@numba.njit(cache=True)
def hull_bounds(block, idx, rot, trans, normals, offsets, stop):  # pragma: no cover - compiled
    """Per point block[idx] (world), max over the hull's faces of n·p_local + offset (a lower
    bound of its distance to the hull, hence to the shape it holds), p_local = rotᵀ(p - trans);
    the scan of a point's faces stops once the bound reaches ``stop`` (it is then dropped)."""
    op = int(block[3])
    out = np.empty(idx.shape[0])
    for i in range(idx.shape[0]):
        p = op + 3 * idx[i]
        dx, dy, dz = block[p] - trans[0], block[p + 1] - trans[1], block[p + 2] - trans[2]
        lx = rot[0, 0] * dx + rot[1, 0] * dy + rot[2, 0] * dz
        ly = rot[0, 1] * dx + rot[1, 1] * dy + rot[2, 1] * dz
        lz = rot[0, 2] * dx + rot[1, 2] * dy + rot[2, 2] * dz
        best = -np.inf
        for f in range(normals.shape[0]):
            v = normals[f, 0] * lx + normals[f, 1] * ly + normals[f, 2] * lz + offsets[f]
            if v > best:
                best = v
                if best >= stop:
                    break
        out[i] = best
    return out


@numba.njit(cache=True)
def nearest_points(block, queries):  # pragma: no cover - compiled
    """(distances (m,), indices (m,) into the block's points in tree order) of the point
    nearest to each of queries (m, 3) (``cloud_tree.cloud_nearest``)."""
    stack = cloud_stack(block, 0)
    dist = np.empty(queries.shape[0])
    index = np.empty(queries.shape[0], dtype=np.int64)
    for q in range(queries.shape[0]):
        dist[q], index[q] = cloud_nearest(block, 0, queries[q, 0], queries[q, 1], queries[q, 2],
                                          np.inf, stack)  # fmt: skip
    return dist, index

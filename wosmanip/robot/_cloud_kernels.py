"""Compiled candidate search of ``CloudDistance``: the points of a cloud that may be nearer to a
robot geometry than a given distance.

``cloud_survivors`` walks the cloud's k-d tree (``wosmanip.scene.cloud_tree``), dropping every
node whose box is at least ``reach`` from the geometry's bounding-sphere centre, and keeps the
points p with |p - c| < reach and sd_box(p) < cap, sd_box being the exact signed distance to a
box that holds the geometry (``wosmanip.scene.sdf`` row), and, for a mesh or convex shape, with
max_k (u_k·p - s_k) < cap too: the distance to the half-spaces u_k·x <= s_k of its 26-DOP (the
support planes in 26 fixed directions, which hold it). Each is a lower bound of the geometry's
distance to p (plus the sphere's radius for the first), so a point left out is at least that
far; the DOP drops nodes as well (a box's least u·x is u·centre - |u|·half). In numpy the same
filter took most of an exact query against a cloud. The DOP cuts the box's corners: on MBM's box
problem as a 5 mm cloud it left 329 candidates a query on average where the box left 729. A
mesh's candidates then get its convex hull's plane bound (``hull_bound``) in the same pass, and
come back sorted by their bound: one compiled call where the walk, the hull scan, the filter
and the sort were five, with numpy between them.
"""
# numba-stamp: scene/cloud_tree.py=3b7bac92b3a6 scene/sdf.py=b841ca01af2a

from __future__ import annotations

import numba
import numpy as np

from ..scene.cloud_tree import cloud_bounds, cloud_nearest, cloud_stack
from ..scene.sdf import BOX, _sd

__all__ = ["cloud_survivors", "hull_bound", "nearest_point", "nearest_points", "placed_bounds"]

_HEAD = 8  # cloud_tree's block header


@numba.njit(cache=True)
def cloud_survivors(block, cx, cy, cz, reach, row, glo, ghi, dirs, offs, normals, offsets, rot,
                    trans, best, radius, skip):  # pragma: no cover - compiled  # fmt: skip
    """(indices (m,) into the block's points in tree order, lower bounds (m,) of their balls'
    distances [m]), in increasing order of the bound (stable), of the points other than
    ``skip`` whose ball may be nearer to the geometry than ``best``: those left by the tree
    walk below whose bound is below ``best``.

    The walk keeps the points p with |p - c| < reach, sd_row(p) < cap and max_k (dirs_k·p -
    offs_k) < cap, cap = best + radius (module docstring), the bound of each the larger of
    the last two. A node is also dropped when its box is at least ``cap`` from the world box
    [glo, ghi] (3,) that holds the row's shape, or from one of the half-spaces dirs_k·x <=
    offs_k (unit dirs (k, 3), world) that hold it: every point of the node is then at least
    that far from the shape. With hull faces (``normals`` (f, 3), ``offsets`` (f,), in the
    geometry's frame at (rot, trans)) a point's bound is raised to max_f (n_f·p_local +
    offset_f) as well (``hull_bound``). Each bound, minus ``radius``, bounds the ball's
    distance from below.
    """
    n = int(block[0])
    depth = int(block[1])
    ob = _HEAD
    op = int(block[3])
    first_leaf = (1 << depth) - 1
    reach2 = reach * reach
    cap = best + radius
    # A point with sd < cap <= 0 lies inside the shape, inside its box: gap 0.
    gap2 = cap * cap if cap > 0.0 else 0.0
    stack = np.empty(3 * (depth + 2), dtype=np.int64)
    stack[0], stack[1], stack[2] = 0, 0, n
    sp = 1
    idx = np.empty(64, dtype=np.int64)
    val = np.empty(64)
    m = 0
    hint = np.zeros(1, dtype=np.int64)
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
        if dirs.shape[0] > 0:
            # The node's box at its nearest to each half-space: u·centre - |u|·half - offset.
            mx = 0.5 * (block[b] + block[b + 3])
            my = 0.5 * (block[b + 1] + block[b + 4])
            mz = 0.5 * (block[b + 2] + block[b + 5])
            hx = 0.5 * (block[b + 3] - block[b])
            hy = 0.5 * (block[b + 4] - block[b + 1])
            hz = 0.5 * (block[b + 5] - block[b + 2])
            far = False
            for f in range(dirs.shape[0]):
                ux, uy, uz = dirs[f, 0], dirs[f, 1], dirs[f, 2]
                v = ux * mx + uy * my + uz * mz - abs(ux) * hx - abs(uy) * hy - abs(uz) * hz
                if v - offs[f] >= cap:
                    far = True
                    break
            if far:
                continue
        if node >= first_leaf:
            for k in range(lo, hi):
                p = op + 3 * k
                x, y, z = block[p], block[p + 1], block[p + 2]
                ex, ey, ez = x - cx, y - cy, z - cz
                if ex * ex + ey * ey + ez * ez >= reach2 or k == skip:
                    continue
                s = _sd(row, 0, x, y, z)
                for f in range(dirs.shape[0]):
                    if s >= cap:
                        break
                    v = dirs[f, 0] * x + dirs[f, 1] * y + dirs[f, 2] * z - offs[f]
                    if v > s:
                        s = v
                if s >= cap:
                    continue
                if normals.shape[0] > 0:
                    s = max(s, hull_bound(x, y, z, rot, trans, normals, offsets, cap, hint))
                s -= radius
                if s < best:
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
    order = np.argsort(val[:m], kind="mergesort")
    return idx[:m][order], val[:m][order]


@numba.njit(cache=True)
def hull_bound(x, y, z, rot, trans, normals, offsets, stop, hint):  # pragma: no cover
    """max over a hull's faces of n·p_local + offset for the world point p = (x, y, z), p_local
    = rotᵀ(p - trans): a lower bound of its distance to the hull, hence to the shape it holds.
    The scan stops once the bound reaches ``stop`` (the point is then dropped).

    A dropped point's scan starts at the face that dropped the point before it (``hint`` (1,),
    updated): points next in the tree's order lie close together, and one face often drops a
    run of them. Its value is then that face's, also at least ``stop``; a point kept is
    scanned in full."""
    dx, dy, dz = x - trans[0], y - trans[1], z - trans[2]
    lx = rot[0, 0] * dx + rot[1, 0] * dy + rot[2, 0] * dz
    ly = rot[0, 1] * dx + rot[1, 1] * dy + rot[2, 1] * dz
    lz = rot[0, 2] * dx + rot[1, 2] * dy + rot[2, 2] * dz
    h = hint[0]
    v = normals[h, 0] * lx + normals[h, 1] * ly + normals[h, 2] * lz + offsets[h]
    if v >= stop:
        return v
    best = -np.inf
    for f in range(normals.shape[0]):
        v = normals[f, 0] * lx + normals[f, 1] * ly + normals[f, 2] * lz + offsets[f]
        if v > best:
            best = v
            if best >= stop:
                hint[0] = f
                break
    return best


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


@numba.njit(cache=True)
def nearest_point(block, queries):  # pragma: no cover - compiled
    """(distance, index into the block's points in tree order) of the point nearest to any of
    queries (m, 3): the least of ``nearest_points``' distances. The queries are searched in
    the order of their grid lower bounds (``cloud_tree.cloud_bounds``), each only for points
    nearer than the best so far, and none once its bound reaches the best: of a link's 16
    hull probes, a few are searched."""
    m = queries.shape[0]
    lower = np.empty(m)
    for q in range(m):
        lower[q] = cloud_bounds(block, 0, queries[q, 0], queries[q, 1], queries[q, 2])[0]
    stack = cloud_stack(block, 0)
    best, arg = np.inf, -1
    for q in np.argsort(lower, kind="mergesort"):
        if lower[q] >= best:
            break
        d, k = cloud_nearest(block, 0, queries[q, 0], queries[q, 1], queries[q, 2], best, stack)
        if k >= 0:
            best, arg = d, k
    return best, arg


@numba.njit(cache=True)
def placed_bounds(rot, trans, mid, half, inflation, dirs, support):  # pragma: no cover
    """The shapes that hold a mesh or convex geometry, placed at (rot (3, 3), trans (3,)):
    its local box (centre ``mid``, half sides ``half`` (3,), grown by ``inflation`` [m]) as a
    packed obstacle row (17,) (``scene.sdf``'s layout), that box's world AABB (lo (3,), hi
    (3,)), and its k-DOP's half-spaces u·x <= offset in the world (directions (k, 3),
    offsets (k,)) from the local ones (``dirs`` (k, 3), ``support`` (k,)): what
    ``cloud_candidates`` takes, in one call where numpy took a dozen."""
    row = np.empty(17)
    lo = np.empty(3)
    hi = np.empty(3)
    row[0] = BOX
    for i in range(3):
        c = trans[i] + rot[i, 0] * mid[0] + rot[i, 1] * mid[1] + rot[i, 2] * mid[2]
        e = (abs(rot[i, 0]) * half[0] + abs(rot[i, 1]) * half[1] + abs(rot[i, 2]) * half[2]
             + inflation)  # fmt: skip
        row[1 + i] = c
        lo[i] = c - e
        hi[i] = c + e
        for j in range(3):
            row[4 + 3 * i + j] = rot[i, j]
        row[13 + i] = half[i]
    row[16] = inflation
    k = dirs.shape[0]
    world = np.empty((k, 3))
    offsets = np.empty(k)
    for f in range(k):
        for i in range(3):
            world[f, i] = dirs[f, 0] * rot[i, 0] + dirs[f, 1] * rot[i, 1] + dirs[f, 2] * rot[i, 2]
        offsets[f] = (support[f] + world[f, 0] * trans[0] + world[f, 1] * trans[1]
                      + world[f, 2] * trans[2])  # fmt: skip
    return row, lo, hi, world, offsets

"""Compiled loops of the mesh cover (``wosmanip.robot.spheres._MeshCoverer``).

They compute what the plain numpy code computed, with the same floating-point operations in the
same order, so a cover comes out bit for bit the same (the shipped covers and every cached cover
key stay valid); only the loops are compiled:

- ``need_matrix``: for every candidate centre c (depth δ) and sub-triangle t, need(c, t) =
  sqrt(max_v |v - c|²) - δ over t's three vertices, kept where need <= e_max, as a CSR matrix
  with sorted columns. |v - c|² is summed as (dx² + dy²) + dz², as ``np.sum(x ** 2, axis=-1)``
  does over three numbers. The numpy code first narrowed the sub-triangles to those whose
  centroid lies within δ + e_max + (largest centroid-vertex spread) of c, a superset of the kept
  ones (a kept triangle's centroid is within δ + e_max of c), so scanning all of them keeps the
  same entries.
- ``greedy_order``: the greedy set cover of one level (most newly held sub-triangles first,
  deeper on ties, the first of equals), with integer counts where numpy kept float32 counts of
  ones: both are exact below 2²⁴, so every comparison is the same. The level is compared in
  float32, as numpy compared the float32 matrix with the Python float. The columns of the
  matrix (``need_columns``) are built once for all levels.
"""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True)
def need_matrix(sub, cand, cdepth, e_max):  # pragma: no cover - compiled
    """(indptr, indices, data float32) of the need matrix (candidates x sub-triangles).

    A sub-triangle with a vertex farther than (δ + e_max)(1 + 1e-9) from c is skipped without
    its square root: its need exceeds e_max by far more than the rounding of the test.
    """
    n_cand, n_sub = cand.shape[0], sub.shape[0]
    indptr = np.zeros(n_cand + 1, dtype=np.int64)
    cap = max(1024, 4 * n_sub)
    indices = np.empty(cap, dtype=np.int64)
    data = np.empty(cap, dtype=np.float32)
    k = 0
    for i in range(n_cand):
        cx, cy, cz, d = cand[i, 0], cand[i, 1], cand[i, 2], cdepth[i]
        reach = (d + e_max) * (d + e_max) * (1.0 + 1e-9)
        if k + n_sub > cap:
            cap = max(2 * cap, k + n_sub)
            grown_i = np.empty(cap, dtype=np.int64)
            grown_d = np.empty(cap, dtype=np.float32)
            grown_i[:k] = indices[:k]
            grown_d[:k] = data[:k]
            indices, data = grown_i, grown_d
        for t in range(n_sub):
            m = 0.0
            far = False
            for v in range(3):
                dx = sub[t, v, 0] - cx
                dy = sub[t, v, 1] - cy
                dz = sub[t, v, 2] - cz
                s = dx * dx + dy * dy + dz * dz
                if s > reach:
                    far = True
                    break
                if s > m:
                    m = s
            if far:
                continue
            need = np.sqrt(m) - d
            if need <= e_max:
                indices[k] = t
                data[k] = np.float32(need)
                k += 1
        indptr[i + 1] = k
    return indptr, indices[:k].copy(), data[:k].copy()


@numba.njit(cache=True)
def need_columns(indptr, indices, data, n_sub):  # pragma: no cover - compiled
    """The need matrix by columns: (col_ptr, rows, data), rows ascending in each column."""
    n_cand = len(indptr) - 1
    col_ptr = np.zeros(n_sub + 1, dtype=np.int64)
    for k in range(len(indices)):
        col_ptr[indices[k] + 1] += 1
    for t in range(n_sub):
        col_ptr[t + 1] += col_ptr[t]
    fill = col_ptr[:-1].copy()
    rows = np.empty(len(indices), dtype=np.int64)
    col_data = np.empty(len(indices), dtype=np.float32)
    for i in range(n_cand):
        for k in range(indptr[i], indptr[i + 1]):
            t = indices[k]
            rows[fill[t]] = i
            col_data[fill[t]] = data[k]
            fill[t] += 1
    return col_ptr, rows, col_data


@numba.njit(cache=True)
def greedy_order(indptr, indices, data, col_ptr, col_rows, col_data, level, cdepth,
                 max_balls):  # pragma: no cover - compiled  # fmt: skip
    """Candidates in greedy set-cover order over the entries with need <= ``level`` (float32,
    as numpy compares a float32 array with a Python float)."""
    n_cand, n_sub = len(indptr) - 1, len(col_ptr) - 1
    gains = np.zeros(n_cand, dtype=np.int64)
    for i in range(n_cand):
        for k in range(indptr[i], indptr[i + 1]):
            if data[k] <= level:
                gains[i] += 1
    uncovered = np.ones(n_sub, dtype=np.bool_)
    chosen = np.empty(max_balls, dtype=np.int64)
    n_chosen = 0
    while n_cand > 0 and n_chosen < max_balls:
        top = gains.max()
        if top <= 0:
            break
        best = -1
        for i in range(n_cand):  # deepest of the largest gains, the first of equals
            if gains[i] == top and (best < 0 or cdepth[i] > cdepth[best]):
                best = i
        chosen[n_chosen] = best
        n_chosen += 1
        for k in range(indptr[best], indptr[best + 1]):
            t = indices[k]
            if data[k] <= level and uncovered[t]:
                uncovered[t] = False
                for r in range(col_ptr[t], col_ptr[t + 1]):
                    if col_data[r] <= level:
                        gains[col_rows[r]] -= 1
    return chosen[:n_chosen]

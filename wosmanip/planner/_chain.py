"""The certified chain's bisection, compiled: ``certify.certified_chain`` with a compiled distance.

The shortcut passes try a chain for each of their attempts, and in Python each bisection round
was one batched call with its array checks: about two thirds of a shortcut pass on the shared
MBM problems went to that overhead, not to the distance. Here one call does every round. It
makes the same floating-point operations in the same order as the Python loop (the midpoints
0.5·(t_i + t_{i+1}), the points a + t·(b - a) clipped to the box a and b span, the same
distance function), so it returns the same chain, bit for bit
(``test_the_compiled_chain_is_the_python_chain``).
"""
# numba-stamp: domains/base.py=4cdefd327b8a

from __future__ import annotations

import numba
import numpy as np

from ..domains.base import DISTANCE_SIGNATURE

_F8 = numba.types.float64[::1]

#: (distance, data, a, b, r_a, r_b, |b - a|, most points, points out (max, n), radii out (max,))
#: -> points in the chain (> 0), -1 (refuted or over budget); queries are added to counts[0].
CHAIN_SIGNATURE = numba.types.int64(
    numba.types.FunctionType(DISTANCE_SIGNATURE),
    _F8,
    _F8,
    _F8,
    numba.types.float64,
    numba.types.float64,
    numba.types.float64,
    numba.types.int64,
    numba.types.float64[:, ::1],
    _F8,
    numba.types.int64[::1],
)


@numba.njit(CHAIN_SIGNATURE, cache=True)
def chain_compiled(dist_fn, dist_data, a, b, r_a, r_b, length, max_points, points, radii,
                   counts):  # fmt: skip
    """Bisect a -> b until consecutive balls overlap (``certify`` module docstring).

    ``points`` and ``radii`` must hold ``max_points`` rows; the chain fills the first ones.
    """
    n = a.shape[0]
    cap = max(max_points, 2)
    ts = np.empty(cap)
    rs = np.empty(cap)
    new_t = np.empty(cap)
    new_r = np.empty(cap)
    gap = np.zeros(cap, dtype=np.bool_)
    lo = np.empty(n)
    hi = np.empty(n)
    diff = np.empty(n)
    x = np.empty(n)
    for k in range(n):
        lo[k] = min(a[k], b[k])
        hi[k] = max(a[k], b[k])
        diff[k] = b[k] - a[k]
    ts[0], ts[1], rs[0], rs[1] = 0.0, 1.0, r_a, r_b
    m = 2
    while True:
        n_gaps = 0
        for i in range(m - 1):
            gap[i] = (ts[i + 1] - ts[i]) * length >= rs[i] + rs[i + 1]
            n_gaps += gap[i]
        if n_gaps == 0:
            break
        if m + n_gaps > max_points:
            return -1
        # Every midpoint of a round is measured, then any that is not > 0 refutes the segment,
        # as in the Python rounds (the same query count).
        refuted = False
        j = 0
        for i in range(m):
            new_t[j], new_r[j] = ts[i], rs[i]
            j += 1
            if i < m - 1 and gap[i]:
                t = 0.5 * (ts[i] + ts[i + 1])
                for k in range(n):
                    x[k] = min(max(a[k] + t * diff[k], lo[k]), hi[k])
                r = dist_fn(x, dist_data)
                counts[0] += 1
                if not r > 0.0:
                    refuted = True
                new_t[j], new_r[j] = t, r
                j += 1
        if refuted:
            return -1
        m = j
        for i in range(m):
            ts[i], rs[i] = new_t[i], new_r[i]
    for i in range(m):
        t = ts[i]
        for k in range(n):
            if t == 0.0:
                points[i, k] = a[k]
            elif t == 1.0:
                points[i, k] = b[k]
            else:
                points[i, k] = min(max(a[k] + t * diff[k], lo[k]), hi[k])
        radii[i] = rs[i]
    return m

"""Counter-based random streams for compiled code: splitmix64, uniform numbers and directions.

Every walk (and every planner stream) owns a 64-bit state seeded from (seed, index) by
``stream_seed``, so results never depend on threads, batch sizes or the order of calls.
"""

from __future__ import annotations

import numba
import numpy as np

_U64_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_U64_M1 = np.uint64(0xBF58476D1CE4E5B9)
_U64_M2 = np.uint64(0x94D049BB133111EB)
_S30, _S27, _S31, _S11 = np.uint64(30), np.uint64(27), np.uint64(31), np.uint64(11)
_INV_2_53 = 1.0 / 9007199254740992.0


@numba.njit(cache=True, inline="always")
def _mix(z):
    z = (z ^ (z >> _S30)) * _U64_M1
    z = (z ^ (z >> _S27)) * _U64_M2
    return z ^ (z >> _S31)


@numba.njit(cache=True)
def stream_seed(seed, walk_index):
    """Initial state of walk ``walk_index``'s random stream: independent of threads and batches."""
    return _mix(_mix(np.uint64(seed) + _U64_GOLDEN) + np.uint64(walk_index) * _U64_GOLDEN)


@numba.njit(cache=True, inline="always")
def next_uniform(state):
    state = state + _U64_GOLDEN
    return state, np.float64(_mix(state) >> _S11) * _INV_2_53


@numba.njit(cache=True, inline="always")
def polar_pair(state):
    """A point uniform in the unit disk by rejection from the square (π/4 acceptance), no trig.

    Returns (state, x, y, r²). After 64 rejections (probability 1e-43) it falls back to (1, 0).
    """
    for _ in range(64):
        state, u1 = next_uniform(state)
        state, u2 = next_uniform(state)
        a = 2.0 * u1 - 1.0
        b = 2.0 * u2 - 1.0
        r2 = a * a + b * b
        if 0.0 < r2 <= 1.0:
            return state, a, b, r2
    return state, 1.0, 0.0, 1.0


@numba.njit(cache=True, inline="always")
def uniform_direction_2d(state):
    """A uniform unit vector in the plane: returns (state, x, y)."""
    state, a, b, r2 = polar_pair(state)
    inv = 1.0 / np.sqrt(r2)
    return state, a * inv, b * inv


@numba.njit(cache=True, inline="always")
def uniform_direction(state, out):
    """Fill ``out`` (shape (n,)) with a uniform unit vector; returns the new stream state."""
    n = out.shape[0]
    if n == 2:
        state, out[0], out[1] = uniform_direction_2d(state)
        return state
    if n == 3:
        # Marsaglia (1972): (2a√(1-r²), 2b√(1-r²), 1-2r²) is uniform on the sphere.
        state, a, b, r2 = polar_pair(state)
        f = 2.0 * np.sqrt(1.0 - r2)
        out[0] = a * f
        out[1] = b * f
        out[2] = 1.0 - 2.0 * r2
        return state
    # Normal pairs by Marsaglia's polar method, then normalise.
    norm2 = 0.0
    k = 0
    while k < n:
        state, a, b, r2 = polar_pair(state)
        f = np.sqrt(-2.0 * np.log(r2) / r2)
        out[k] = a * f
        norm2 += out[k] * out[k]
        if k + 1 < n:
            out[k + 1] = b * f
            norm2 += out[k + 1] * out[k + 1]
        k += 2
    inv = 1.0 / np.sqrt(norm2)
    for k in range(n):
        out[k] *= inv
    return state

"""Compiled inner loop of the escape chains (``wosmanip.planner.escape``): the witnessed pairs'
distance gradients, one loop over the pairs instead of a dozen numpy calls on small arrays (the
former loop over witnesses and joints cost about 3x as much, for the same values to 3e-16).
"""

from __future__ import annotations

import math

import numba
import numpy as np

__all__ = ["pair_gradients"]


@numba.njit(cache=True)
def pair_gradients(jac, p1, p2, joint1, joint2, masks):  # pragma: no cover - compiled
    """∂d/∂q (m, n) of m pairs with closest points p1, p2 (m, 3) in the world [m], carried by
    Pinocchio joints joint1, joint2 (m,) (0: the world, which does not move): n·(J_p1 - J_p2)
    with n the unit vector p2 -> p1 and J_p = J_lin - [p]x J_ang, ``jac`` (6, n) the world-frame
    Jacobian (velocity at the origin, then ω) over the planning joints and ``masks`` (njoints,
    n) which planning joints move each joint (1.0) or not (0.0). Zero for a zero-length pair."""
    m, n = p1.shape[0], jac.shape[1]
    out = np.zeros((m, n))
    for k in range(m):
        dx, dy, dz = p1[k, 0] - p2[k, 0], p1[k, 1] - p2[k, 1], p1[k, 2] - p2[k, 2]
        norm = math.sqrt(dx * dx + dy * dy + dz * dz)
        if norm <= 1e-12:
            continue
        nx, ny, nz = dx / norm, dy / norm, dz / norm
        for side in range(2):
            joint = joint1[k] if side == 0 else joint2[k]
            if joint == 0:
                continue
            px, py, pz = (p1[k, 0], p1[k, 1], p1[k, 2]) if side == 0 else (p2[k, 0], p2[k, 1],
                                                                           p2[k, 2])  # fmt: skip
            # n·(J_lin - [p]x ω) = n·J_lin - (n x p)·ω, per planning column
            cx, cy, cz = ny * pz - nz * py, nz * px - nx * pz, nx * py - ny * px
            sign = 1.0 if side == 0 else -1.0
            for c in range(n):
                if masks[joint, c] == 0.0:
                    continue
                lin = nx * jac[0, c] + ny * jac[1, c] + nz * jac[2, c]
                ang = cx * jac[3, c] + cy * jac[4, c] + cz * jac[5, c]
                out[k, c] += sign * (lin - ang)
    return out

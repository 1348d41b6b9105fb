"""Compiled per-configuration bookkeeping of ``ExactDistance``: pair bounds and speed bounds.

A query of ``ExactDistance`` at one configuration first bounds every pair's distance from below
(bounding spheres; ``_gaps``) and, for ``clearance``, every geometry's speed at q (``_speeds``).
In numpy they took about 80 and 115 µs a configuration under cProfile (small arrays, a dozen
calls each), more than the Coal distances of a typical escape step; here they are one loop
each. They can differ from numpy's in the last bits (numpy's ``einsum`` sums in its own
order): a gap only orders the pairs, and a speed bound moves a clearance by an ulp or two.
"""
# numba-stamp: scene/sdf.py=b841ca01af2a

from __future__ import annotations

import math

import numba
import numpy as np

from ..scene.sdf import _sd_many

__all__ = [
    "geometry_centres",
    "geometry_speeds",
    "local_clearances",
    "local_radius",
    "pair_gaps",
]


@numba.njit(cache=True)
def _apply(placements, local, translate):  # pragma: no cover - compiled
    """Row g of ``local`` (g, 3) under homogeneous ``placements[g]`` (g, 4, 4): rotated, and
    translated when ``translate`` (a point; else a direction)."""
    n = placements.shape[0]
    out = np.empty((n, 3))
    for g in range(n):
        for i in range(3):
            s = placements[g, i, 0] * local[g, 0]
            s += placements[g, i, 1] * local[g, 1]
            s += placements[g, i, 2] * local[g, 2]
            out[g, i] = s + placements[g, i, 3] if translate else s
    return out


@numba.njit(cache=True)
def geometry_centres(placements, local):  # pragma: no cover - compiled
    """World centres (g, 3) of points ``local`` (g, 3), each in its geometry's frame, under
    homogeneous ``placements`` (g, 4, 4)."""
    return _apply(placements, local, True)


@numba.njit(cache=True)
def pair_gaps(centres, radius, obstacle_rows, pairs, obstacle_pair, self_pair):  # pragma: no cover
    """Per pair, a lower bound on its distance [m] (``ExactDistance._gaps``): for an obstacle
    pair (g, o), the signed distance from g's bounding-sphere centre to o minus its radius; for
    a self pair, the gap between the two bounding spheres."""
    gap = np.empty(pairs.shape[0])
    if obstacle_pair.shape[0]:
        sd = _sd_many(obstacle_rows, centres)
        for k in range(obstacle_pair.shape[0]):
            p = obstacle_pair[k]
            a, b = pairs[p, 0], pairs[p, 1]
            gap[p] = sd[a, b] - radius[a]
    for k in range(self_pair.shape[0]):
        p = self_pair[k]
        a, b = pairs[p, 0], pairs[p, 1]
        dx = centres[a, 0] - centres[b, 0]
        dy = centres[a, 1] - centres[b, 1]
        dz = centres[a, 2] - centres[b, 2]
        gap[p] = math.sqrt(dx * dx + dy * dy + dz * dz) - radius[a] - radius[b]
    return gap


@numba.njit(cache=True)
def geometry_speeds(
    centres, frames, axis_local, radius, geom_r, revolute_moves
):  # pragma: no cover
    """K_g(q) (g,) [m/rad] (``ExactDistance._speeds``): ‖ρ_g(q)‖ with ρ_gj = min(r_gj, distance
    from joint j's axis to g's bounding-sphere centre + its radius) where revolute joint j moves
    g, else r_gj. ``frames`` (n, 4, 4) are the planning joints' world placements."""
    n_g, n = geom_r.shape
    axis = _apply(frames, axis_local, False)
    out = np.empty(n_g)
    for g in range(n_g):
        total = 0.0
        for j in range(n):
            if revolute_moves[g, j]:
                dx = centres[g, 0] - frames[j, 0, 3]
                dy = centres[g, 1] - frames[j, 1, 3]
                dz = centres[g, 2] - frames[j, 2, 3]
                ax, ay, az = axis[j, 0], axis[j, 1], axis[j, 2]
                arm = math.sqrt((dy * az - dz * ay) ** 2 + (dz * ax - dx * az) ** 2
                                + (dx * ay - dy * ax) ** 2)  # fmt: skip
                rho = min(arm + radius[g], geom_r[g, j])
            else:
                rho = geom_r[g, j]
            total += rho * rho
        out[g] = math.sqrt(total)
    return out


@numba.njit(cache=True)
def local_radius(d, k0, growth):  # pragma: no cover - compiled
    """The largest R with k0·R + growth·R²/2 <= d (``ExactDistance``'s local bound), or -inf
    where d <= 0 and +inf where the geometry does not move (k0 = growth = 0)."""
    if not d > 0:
        return -np.inf
    denominator = k0 + math.sqrt(k0 * k0 + 2.0 * growth * d)
    return 2.0 * d / denominator if denominator > 0 else np.inf


@numba.njit(cache=True)
def local_clearances(d, speed, growth, pairs, obstacle_pair):  # pragma: no cover - compiled
    """``local_radius`` of every obstacle pair (g, o) at distances d (n_pairs,), with g's speed
    bound and growth; -inf for the self pairs (the global bound decides them)."""
    out = np.full(d.shape[0], -np.inf)
    for k in range(obstacle_pair.shape[0]):
        p = obstacle_pair[k]
        g = pairs[p, 0]
        out[p] = local_radius(d[p], speed[g], growth[g])
    return out

"""Points on the surface of an obstacle, every ``spacing`` metres: a scene as a depth camera
would give it (``wosmanip bench mbm --point-cloud``, and the tests of the cloud distance).

``surface_points(obstacle, spacing)`` covers the surface so that every surface point is within
``spacing`` of a sample (boxes: within spacing / √2, each face being a grid whose steps are at
most ``spacing``). The samples lie on the surface, so for a point x outside the obstacle the
distance to the samples is at least the distance to the obstacle and at most that plus the gap.
Sphere, box, capsule, cylinder and mesh obstacles are sampled; a cone, a half-space (unbounded)
or a point cloud are refused.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from .._validate import positive
from ..errors import InvalidInputError
from .scene import Obstacle, Scene

__all__ = ["scene_as_points", "surface_points"]


def _grid(a: float, b: float, spacing: float) -> NDArray[np.float64]:
    """Values from a to b (both included) at steps of at most ``spacing``."""
    n = max(2, math.ceil((b - a) / spacing) + 1)
    return np.linspace(a, b, n)


def _box(h: NDArray[np.float64], spacing: float) -> NDArray[np.float64]:
    faces = []
    for axis in range(3):
        u, v = [i for i in range(3) if i != axis]
        gu, gv = _grid(-h[u], h[u], spacing), _grid(-h[v], h[v], spacing)
        uu, vv = np.meshgrid(gu, gv, indexing="ij")
        for sign in (-1.0, 1.0):
            f = np.empty((uu.size, 3))
            f[:, axis] = sign * h[axis]
            f[:, u], f[:, v] = uu.ravel(), vv.ravel()
            faces.append(f)
    return np.unique(np.vstack(faces), axis=0)


def _ring(r: float, z: float, spacing: float) -> NDArray[np.float64]:
    n = max(3, math.ceil(2 * math.pi * r / spacing))
    t = np.arange(n) * (2 * math.pi / n)
    return np.column_stack([r * np.cos(t), r * np.sin(t), np.full(n, z)])


def _disk(r: float, z: float, spacing: float) -> NDArray[np.float64]:
    g = _grid(-r, r, spacing)
    xx, yy = np.meshgrid(g, g, indexing="ij")
    inside = xx**2 + yy**2 < r * r
    grid = np.column_stack([xx[inside], yy[inside], np.full(int(inside.sum()), z)])
    return np.vstack([grid, _ring(r, z, spacing)])


def _cylinder(r: float, half: float, spacing: float) -> NDArray[np.float64]:
    side = [_ring(r, z, spacing) for z in _grid(-half, half, spacing)]
    return np.vstack([*side, _disk(r, -half, spacing), _disk(r, half, spacing)])


def _sphere_cap(r: float, spacing: float, z0: float, sign: float) -> NDArray[np.float64]:
    """Rings of latitude on the hemisphere z0 + sign·[0, r] (sign 0: the whole sphere)."""
    lo, hi = (
        (0.0, math.pi)
        if sign == 0
        else ((0.0, math.pi / 2) if sign > 0 else (math.pi / 2, math.pi))
    )
    out = []
    for polar in _grid(lo, hi, spacing / max(r, 1e-12)):
        rr = r * math.sin(polar)
        z = z0 + r * math.cos(polar)
        out.append(_ring(rr, z, spacing) if rr > spacing / 4 else np.array([[0.0, 0.0, z]]))
    return np.vstack(out)


def _mesh(o: Obstacle, spacing: float) -> NDArray[np.float64]:
    v, t = o.vertices(), o.triangles()
    out = [v]
    for a, b, c in v[t]:
        n = max(1, math.ceil(max(np.linalg.norm(b - a), np.linalg.norm(c - a),
                                 np.linalg.norm(c - b)) / spacing))  # fmt: skip
        i, j = np.meshgrid(np.arange(n + 1), np.arange(n + 1), indexing="ij")
        keep = i + j <= n
        wi, wj = i[keep] / n, j[keep] / n
        out.append(a + wi[:, None] * (b - a) + wj[:, None] * (c - a))
    return np.vstack(out)


def surface_points(obstacle: Obstacle, spacing: float) -> NDArray[np.float64]:
    """World points (N, 3) on the obstacle's surface, at most ``spacing`` apart [m].

    Raises:
        InvalidInputError: ``spacing`` not a finite number > 0, or a type that is not sampled
            (cone, halfspace, points).
    """
    s = positive(spacing, "spacing")
    o = obstacle
    if o.type == "box":
        local = _box(np.asarray(o.half_extents), s)
    elif o.type == "cylinder":
        local = _cylinder(o.radius, 0.5 * o.length, s)
    elif o.type == "sphere":
        local = _sphere_cap(o.radius, s, 0.0, 0.0) if o.radius > 0 else np.zeros((1, 3))
    elif o.type == "capsule":
        half = 0.5 * o.length
        if o.radius > 0:
            side = [_ring(o.radius, z, s) for z in _grid(-half, half, s)]
            local = np.vstack([*side, _sphere_cap(o.radius, s, half, 1.0),
                               _sphere_cap(o.radius, s, -half, -1.0)])  # fmt: skip
        else:
            local = np.column_stack([np.zeros((2, len(_grid(-half, half, s)))).T,
                                     _grid(-half, half, s)])  # fmt: skip
    elif o.type == "mesh":
        local = _mesh(o, s)
    else:
        raise InvalidInputError(
            f"obstacle {o.name!r}: type {o.type!r} has no surface sampling; sampled types are "
            "sphere, box, capsule, cylinder and mesh",
            name="type",
            value=o.type,
        )
    return local @ o.rotation.T + np.asarray(o.position)


def scene_as_points(
    scene: Scene, spacing: float, *, point_radius: float = 0.0, keep: tuple[str, ...] = ()
) -> Scene:
    """The scene with its obstacles replaced by their surface samples (``surface_points``) as
    ``points`` obstacles with ``point_radius`` [m]: one cloud named "cloud" for all of them,
    as a camera sees them, except that an obstacle named in the scene's allowed collisions
    becomes a cloud of its own, under its own name, so that the allowed pairs still apply.

    A halfspace cannot be sampled and is kept as it is, as are the obstacles in ``keep``.
    """
    named = {n for pair in scene.allowed_collisions for n in pair}
    kept, pts = [], []
    for o in scene.obstacles:
        if o.name in keep or o.type == "halfspace":
            kept.append(o)
        elif o.name in named:
            kept.append(Obstacle(name=o.name, type="points", cloud=surface_points(o, spacing),
                                 point_radius=point_radius))  # fmt: skip
        else:
            pts.append(surface_points(o, spacing))
    obstacles = list(kept)
    if pts:
        obstacles.append(Obstacle(name=_unique("cloud", {o.name for o in kept}), type="points",
                                  cloud=np.vstack(pts), point_radius=point_radius))  # fmt: skip
    return Scene(obstacles=tuple(obstacles), name=f"{scene.name}_points",
                 source=scene.source, allowed_collisions=scene.allowed_collisions)  # fmt: skip


def _unique(name: str, taken: set[str]) -> str:
    k, out = 0, name
    while out in taken:
        k += 1
        out = f"{name}_{k}"
    return out

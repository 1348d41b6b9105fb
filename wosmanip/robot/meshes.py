"""Coal BVH meshes as numpy arrays: the triangle indices and the triangles of a robot's mesh.

Both the sphere covers (``wosmanip.robot.spheres``) and their disk cache's keys
(``wosmanip.robot.cover_cache``) read meshes this way; the module imports neither.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["mesh_triangle_indices", "mesh_triangles"]


def mesh_triangle_indices(geometry) -> NDArray[np.intp]:
    """(t, 3) vertex indices of a Coal BVH mesh's triangles.

    Coal hands them out one triangle at a time (0.1 s for a 40,000-triangle mesh), and each
    access to ``GeometryObject.geometry`` is a new Python object, so callers that need them
    twice (a cached cover's key and its spot check) pass them along (``robot_sphere_cover``).
    """
    return np.array([[t[0], t[1], t[2]] for t in (geometry.tri_indices(i)
                                                  for i in range(geometry.num_tris))],
                    dtype=np.intp).reshape(-1, 3)  # fmt: skip


def mesh_triangles(geometry) -> NDArray[np.float64]:
    """Triangles of a Coal BVH mesh as an array (t, 3, 3) in the geometry frame [m]."""
    verts = np.asarray(geometry.vertices(), dtype=float).reshape(-1, 3)
    return verts[mesh_triangle_indices(geometry)]

"""Lipschitz constant of the forward kinematics over a robot's collision geometry.

For a point p of the robot, column j of its Jacobian is a_j × (p - o_j) for a revolute joint j
(axis a_j through o_j), of norm ≤ r_j, the largest distance from joint j's axis to any collision
point distal to it (and 1 for a prismatic joint). Hence ‖J‖₂ ≤ ‖J‖_F ≤ K = ‖r‖₂ for every point
and configuration, and the task-space distance changes by at most K‖Δq‖ [m per rad]: the paper's
K = sqrt(Σ_n (Σ_{i≤n} l_i)²) for planar chains, √5 for the RR arm with unit links.

r_j is bounded from the Pinocchio model, for any tree of revolute/prismatic joints: along the path
j = a_0 → a_1 → ... → a_m = k to the joint k carrying a geometry g,

    r_j ≤ |P_j t_{a_1}| + δ_{a_1} + Σ_{i≥2} (|t_{a_i}| + δ_{a_i}) + max_{x ∈ g} |x|,

where t_a is the placement of joint a in its parent, P_j projects out joint j's axis (only the
first offset can be measured from the axis rather than the origin, since later joints turn), δ_a
is the largest travel of a prismatic joint a (0 for revolute), and max |x| is taken about joint
k's origin over a hull of g (vertices plus an inflation radius: exact for segments, capsules,
spheres, boxes and meshes, a capsule bound for cylinders). For g on joint j itself the bound is
the exact max over the hull of the distance to the axis.
"""

from __future__ import annotations

from collections.abc import Callable

import coal
import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from ..errors import InvalidInputError
from .model import Robot

#: Vertices per geometry used by ``sampled_jacobian_norm`` (meshes are subsampled to this).
_MAX_VERTICES = 64

__all__ = [
    "HULLS",
    "fk_lipschitz_constant",
    "geometry_hull",
    "geometry_lipschitz_radii",
    "joint_lipschitz_radii",
    "sampled_jacobian_norm",
]


def _hull_sphere(g: coal.Sphere) -> tuple[NDArray[np.float64], float]:
    return np.zeros((1, 3)), float(g.radius)


def _hull_axis(g) -> tuple[NDArray[np.float64], float]:
    # Capsule exactly; a cylinder lies inside the capsule of the same radius (a tight bound for the
    # thin links where radius << length; exact for radius 0, the RR arm's segments).
    h = float(g.halfLength)
    return np.array([[0.0, 0.0, -h], [0.0, 0.0, h]]), float(g.radius)


def _hull_box(g: coal.Box) -> tuple[NDArray[np.float64], float]:
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    return signs * np.asarray(g.halfSide, dtype=float), 0.0


def _hull_mesh(g) -> tuple[NDArray[np.float64], float]:
    verts = np.asarray(g.vertices(), dtype=float).reshape(-1, 3)
    return (verts, 0.0) if verts.size else _hull_aabb(g)


def _hull_aabb(g) -> tuple[NDArray[np.float64], float]:
    g.computeLocalAABB()
    lo, hi = np.asarray(g.aabb_local.min_), np.asarray(g.aabb_local.max_)
    return np.array(
        [[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]
    ), 0.0


#: Coal geometry class -> (vertices (k, 3) in the geometry frame [m], inflation radius [m]) such
#: that the geometry lies in conv(vertices) ⊕ ball(radius). Unlisted classes use their local AABB.
HULLS: dict[type, Callable] = {
    coal.Sphere: _hull_sphere,
    coal.Capsule: _hull_axis,
    coal.Cylinder: _hull_axis,
    coal.Box: _hull_box,
    coal.BVHModelBase: _hull_mesh,
}


def geometry_hull(gobj: pin.GeometryObject) -> tuple[NDArray[np.float64], float]:
    """Hull of a collision geometry in its parent joint's frame.

    Args:
        gobj: a geometry object of ``robot.collision_model``.

    Returns:
        (vertices (k, 3) [m], radius [m]): the geometry lies in conv(vertices) ⊕ ball(radius).
        A convex function (distance to a point or a line) is largest over it at a vertex, plus at
        most the radius.
    """
    g = gobj.geometry
    for cls in type(g).__mro__:
        if cls in HULLS:
            verts, rho = HULLS[cls](g)
            break
    else:
        verts, rho = _hull_aabb(g)
    pl = gobj.placement
    return verts @ np.asarray(pl.rotation).T + np.asarray(pl.translation), rho


def joint_axes(robot: Robot) -> dict[int, tuple[str, NDArray[np.float64]]]:
    """Kind ("revolute" | "prismatic" | "other") and unit axis in the joint frame, for every
    model joint id."""
    model, data = robot.model, robot.model.createData()
    pin.computeJointJacobians(model, data, robot.q_neutral)
    out: dict[int, tuple[str, NDArray[np.float64]]] = {}
    for jid in range(1, model.njoints):
        if model.nvs[jid] != 1:
            out[jid] = ("other", np.zeros(3))
            continue
        col = pin.getJointJacobian(model, data, jid, pin.LOCAL)[:, model.idx_vs[jid]]
        lin, ang = col[:3], col[3:]
        if abs(np.linalg.norm(ang) - 1) < 1e-9 and np.linalg.norm(lin) < 1e-9:
            out[jid] = ("revolute", ang / np.linalg.norm(ang))
        elif np.linalg.norm(ang) < 1e-9 and abs(np.linalg.norm(lin) - 1) < 1e-9:
            out[jid] = ("prismatic", lin / np.linalg.norm(lin))
        else:
            out[jid] = ("other", ang)
    return out


def geometry_lipschitz_radii(robot: Robot) -> NDArray[np.float64]:
    """Per collision geometry and planning joint, a bound on the geometry's speed per joint speed.

    Args:
        robot: the robot.

    Returns:
        (n_geometries, n) r_gj: the largest distance from joint j's axis to geometry g, if g is
        distal to joint j [m/rad]; 1 for a prismatic joint above g [m/m]; 0 if joint j does not
        move g. Row g bounds g's point Jacobians: ‖∂p/∂q‖₂ ≤ ‖r_g‖₂ for every p of g.

    Raises:
        InvalidInputError: a planning joint, or a joint between a planning joint and a geometry,
            is neither revolute nor prismatic (e.g. helical, spherical).
    """
    # The robot's geometry and kinematics alone decide them; many domains of one robot ask.
    radii = robot.derived("geometry_lipschitz_radii", lambda: _geometry_lipschitz_radii(robot))
    return radii.copy()


def _geometry_lipschitz_radii(robot: Robot) -> NDArray[np.float64]:
    model = robot.model
    axes = joint_axes(robot)
    planning = set(robot.joint_ids)
    hulls = [(int(g.parentJoint), *geometry_hull(g)) for g in robot.collision_model.geometryObjects]

    def travel(jid: int) -> float:
        # How far joint jid moves its child frame's origin over the allowed values.
        kind = axes[jid][0]
        if kind == "revolute":
            return 0.0
        if kind == "prismatic":
            iq = model.idx_qs[jid]
            if jid in planning:
                return float(
                    max(abs(model.lowerPositionLimit[iq]), abs(model.upperPositionLimit[iq]))
                )
            return float(abs(robot.q_neutral[iq]))
        raise InvalidInputError(
            f"joint {model.names[jid]!r} ({model.joints[jid].shortname()}) "
            "is neither revolute nor prismatic; no Lipschitz bound for it",
            name="robot",
            value=model.names[jid],
        )

    radii = np.zeros((len(hulls), robot.dim))
    for col, jid in enumerate(robot.joint_ids):
        kind, axis = axes[jid]
        subtree = set(model.subtrees[jid])
        if kind == "prismatic":
            for g, (k, _, _) in enumerate(hulls):
                radii[g, col] = 1.0 if k in subtree else 0.0
            continue
        if kind != "revolute":
            travel(jid)  # raises
        proj = np.eye(3) - np.outer(axis, axis)
        for g, (k, verts, rho) in enumerate(hulls):
            if k not in subtree:
                continue
            if k == jid:
                r = float(np.max(np.linalg.norm(verts @ proj.T, axis=1))) + rho
            else:
                path = [k]  # joints from k up to (excluding) jid
                while model.parents[path[-1]] != jid:
                    path.append(int(model.parents[path[-1]]))
                path.reverse()  # a_1, ..., a_m = k
                t1 = np.asarray(model.jointPlacements[path[0]].translation)
                r = float(np.linalg.norm(proj @ t1)) + travel(path[0])
                for a in path[1:]:
                    r += float(np.linalg.norm(model.jointPlacements[a].translation)) + travel(a)
                r += float(np.max(np.linalg.norm(verts, axis=1))) + rho
            radii[g, col] = r
    return radii


def joint_lipschitz_radii(robot: Robot) -> NDArray[np.float64]:
    """Per planning joint, a bound r_j on the speed of any collision point per unit joint speed.

    Args:
        robot: the robot.

    Returns:
        (n,) r_j: the largest distance from joint j's axis to the collision geometry distal to it
        [m/rad]; 1 for a prismatic joint [m/m]; 0 if nothing that collides moves with joint j.
        It is the column maximum of ``geometry_lipschitz_radii``.

    Raises:
        InvalidInputError: as ``geometry_lipschitz_radii``.
    """
    radii = geometry_lipschitz_radii(robot)
    return radii.max(axis=0) if len(radii) else np.zeros(robot.dim)


def fk_lipschitz_constant(robot: Robot) -> float:
    """K = ‖r‖₂ (``joint_lipschitz_radii``): |d_τ(q) - d_τ(q')| ≤ K ‖q - q'‖ [m/rad].

    Args:
        robot: the robot.

    Returns:
        K [m/rad]; √5 for the RR arm with unit segment links.
    """
    return float(np.linalg.norm(joint_lipschitz_radii(robot)))


def sampled_jacobian_norm(
    robot: Robot, n_configurations: int = 200, points_per_geometry: int = 8, seed: int = 0
) -> float:
    """Largest point-Jacobian singular value found by sampling (an empirical check of K).

    Samples configurations uniformly in the joint box and, on each collision geometry, its hull
    vertices plus random points of the hull (random convex combinations of two vertices, pushed
    out by the inflation radius in a random direction).

    Args:
        robot: the robot.
        n_configurations: number of random configurations.
        points_per_geometry: random hull points per geometry and configuration, besides vertices.
        seed: random seed.

    Returns:
        max σ_max(∂p/∂q) over the samples [m/rad]; never above ``fk_lipschitz_constant``.
    """
    rng = np.random.default_rng(seed)
    model, data = robot.model, robot.model.createData()
    lo = np.where(np.isfinite(robot.lower), robot.lower, -np.pi)
    hi = np.where(np.isfinite(robot.upper), robot.upper, np.pi)
    hulls = []
    for g in robot.collision_model.geometryObjects:
        if g.parentJoint == 0:
            continue  # fixed to the world: never moves
        verts, rho = geometry_hull(g)
        if len(verts) > _MAX_VERTICES:
            # Meshes have thousands of vertices: keep the farthest from the joint origin (where
            # the speed peaks) plus a random spread.
            far = np.argsort(-np.linalg.norm(verts, axis=1))[: _MAX_VERTICES // 2]
            spread = rng.choice(len(verts), _MAX_VERTICES // 2, replace=False)
            verts = verts[np.union1d(far, spread)]
        hulls.append((int(g.parentJoint), verts, rho))
    best = 0.0
    for _ in range(n_configurations):
        qf = robot.configuration(rng.uniform(lo, hi))
        pin.computeJointJacobians(model, data, qf)
        for k, verts, rho in hulls:
            jac = pin.getJointJacobian(model, data, k, pin.LOCAL_WORLD_ALIGNED)[:, robot.v_index]
            rot = np.asarray(data.oMi[k].rotation)
            i, j = rng.integers(len(verts), size=(2, points_per_geometry))
            t = rng.uniform(size=(points_per_geometry, 1))
            dirs = rng.normal(size=(points_per_geometry, 3))
            dirs *= rho / np.maximum(np.linalg.norm(dirs, axis=1, keepdims=True), 1e-300)
            pts = np.vstack([verts, t * verts[i] + (1 - t) * verts[j] + dirs]) @ rot.T  # (p, 3)
            # v_p = v_o + w x r = v_o - [r]x w, for each point r (world axes) and each column.
            lin = jac[None, :3, :] - np.cross(pts[:, :, None], jac[None, 3:, :], axis=1)
            best = max(best, float(np.max(np.linalg.norm(lin, 2, axis=(1, 2)))))
    return best

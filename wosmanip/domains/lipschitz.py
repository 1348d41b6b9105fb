"""Lipschitz-based C-space clearance: d̃(q) = d_τ(q) / K ≤ d_Q(q) (paper, "Distance-to-Boundary for
Manipulators").

d_τ is the task-space distance from the robot's collision geometry to the obstacles and to itself
(its allowed self pairs, ``collision_model.collisionPairs``: two links close their gap no faster
than K either, since a joint that moves both moves them rigidly together), and K the Lipschitz
constant of the forward kinematics (``wosmanip.robot.fk_lipschitz_constant``). Leaving the self
pairs out would certify balls that reach into self collision on a 7-joint arm. Two paths compute
it:

- exact: Coal distances on the placed Pinocchio geometry (``wosmanip.robot.ExactDistance``), a
  Python loop (~1-3 ms per configuration on a 7-joint arm), used for checks and for any robot;
- fast: for planar chains (every joint revolute about the world z axis, links that are segments,
  capsules, cylinders or spheres) against sphere/point obstacles, a numba forward kinematics of the
  chain plus point-to-segment distances, packed in one flat array and exposed as ``compiled`` so
  the walk engine runs it inside its loop; it measures no self pair, so it is used only for a
  robot without any (the RR arm). A cylinder link is measured as its enclosing capsule,
  so the fast distance never exceeds the exact one; for segments they agree to rounding. A
  serial chain (each joint's parent the joint before it or the world, as for the RR arm) gets
  ``_serial_chain_distance``: one running frame, each joint's cos and sin taken once, no array
  allocated and no reference count touched per call, and the general kernel's values bit for bit.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._validate import positive
from ..errors import InvalidInputError
from ..robot.distance import ExactDistance
from ..robot.lipschitz import fk_lipschitz_constant
from ..robot.model import Robot
from ..scene.scene import Scene
from .base import CompiledDistance, batched, distance_function

__all__ = ["LipschitzDomain", "PlanarChain", "planar_chain"]

_HEADER = 4  # [n_joints, n_segments, n_obstacles, 1/K]
_JOINT = 7  # [parent, q index, tx, ty, tz, theta0, axis sign]
_SEGMENT = 8  # [joint, ax, ay, az, bx, by, bz, radius]
_OBSTACLE = 4  # [cx, cy, cz, radius]
_TOL = 1e-12


@distance_function
def _planar_chain_distance(x, data):
    # Layout: see PlanarChain.pack. Frames are computed in model order (parents come first).
    nj = int(data[0])
    ns = int(data[1])
    no = int(data[2])
    inv_k = data[3]
    fx = np.empty(nj)
    fy = np.empty(nj)
    fz = np.empty(nj)
    fth = np.empty(nj)
    for i in range(nj):
        b = _HEADER + _JOINT * i
        p = int(data[b])
        qi = int(data[b + 1])
        px, py, pz, pth = 0.0, 0.0, 0.0, 0.0
        if p >= 0:
            px, py, pz, pth = fx[p], fy[p], fz[p], fth[p]
        c, s = np.cos(pth), np.sin(pth)
        fx[i] = px + c * data[b + 2] - s * data[b + 3]
        fy[i] = py + s * data[b + 2] + c * data[b + 3]
        fz[i] = pz + data[b + 4]
        th = pth + data[b + 5]
        if qi >= 0:
            th += data[b + 6] * x[qi]
        fth[i] = th
    best = np.inf
    so = _HEADER + _JOINT * nj
    oo = so + _SEGMENT * ns
    for k in range(ns):
        b = so + _SEGMENT * k
        j = int(data[b])
        ox, oy, oz, c, s = 0.0, 0.0, 0.0, 1.0, 0.0
        if j >= 0:
            ox, oy, oz, c, s = fx[j], fy[j], fz[j], np.cos(fth[j]), np.sin(fth[j])
        ax = ox + c * data[b + 1] - s * data[b + 2]
        ay = oy + s * data[b + 1] + c * data[b + 2]
        az = oz + data[b + 3]
        ux = ox + c * data[b + 4] - s * data[b + 5] - ax
        uy = oy + s * data[b + 4] + c * data[b + 5] - ay
        uz = oz + data[b + 6] - az
        uu = ux * ux + uy * uy + uz * uz
        for o in range(no):
            e = oo + _OBSTACLE * o
            wx = data[e] - ax
            wy = data[e + 1] - ay
            wz = data[e + 2] - az
            t = 0.0
            if uu > 0.0:
                t = min(max((wx * ux + wy * uy + wz * uz) / uu, 0.0), 1.0)
            dx = wx - t * ux
            dy = wy - t * uy
            dz = wz - t * uz
            d = np.sqrt(dx * dx + dy * dy + dz * dz) - data[b + 7] - data[e + 3]
            if d < best:
                best = d
    return best * inv_k


@distance_function
def _serial_chain_distance(x, data):
    # ``_planar_chain_distance`` for a serial chain (``PlanarChain.serial``) whose segments are
    # sorted by joint, as ``PlanarChain.pack`` writes them: the frames are carried along the
    # chain instead of stored per joint, so nothing is allocated; the same operations in the
    # same order give the same values bit for bit (cos 0 = 1 and sin 0 = 0 exactly for the world
    # frame). The segment code is written out here, not shared: passing ``data`` to a helper
    # in this loop made numba count references to it, an atomic operation per call on a
    # counter every walk thread shares.
    nj = int(data[0])
    ns = int(data[1])
    no = int(data[2])
    inv_k = data[3]
    so = _HEADER + _JOINT * nj
    oo = so + _SEGMENT * ns
    best = np.inf
    fx, fy, fz, fth, c, s = 0.0, 0.0, 0.0, 0.0, 1.0, 0.0  # frame of joint i
    i = -1
    for k in range(ns):
        b = so + _SEGMENT * k
        j = int(data[b])
        while i < j:  # carry the frame on to the segment's joint
            i += 1
            bj = _HEADER + _JOINT * i
            if data[bj] < 0:  # a root: its parent frame is the world's
                fx, fy, fz, fth, c, s = 0.0, 0.0, 0.0, 0.0, 1.0, 0.0
            fx, fy = (
                fx + c * data[bj + 2] - s * data[bj + 3],
                fy + s * data[bj + 2] + c * data[bj + 3],
            )
            fz = fz + data[bj + 4]
            fth = fth + data[bj + 5]
            qi = int(data[bj + 1])
            if qi >= 0:
                fth += data[bj + 6] * x[qi]
            c, s = np.cos(fth), np.sin(fth)
        # World-fixed segments (joint -1) come first, while the frame is still the world's.
        ax = fx + c * data[b + 1] - s * data[b + 2]
        ay = fy + s * data[b + 1] + c * data[b + 2]
        az = fz + data[b + 3]
        ux = fx + c * data[b + 4] - s * data[b + 5] - ax
        uy = fy + s * data[b + 4] + c * data[b + 5] - ay
        uz = fz + data[b + 6] - az
        uu = ux * ux + uy * uy + uz * uz
        for o in range(no):
            e = oo + _OBSTACLE * o
            wx = data[e] - ax
            wy = data[e + 1] - ay
            wz = data[e + 2] - az
            t = 0.0
            if uu > 0.0:
                t = min(max((wx * ux + wy * uy + wz * uz) / uu, 0.0), 1.0)
            dx = wx - t * ux
            dy = wy - t * uy
            dz = wz - t * uz
            d = np.sqrt(dx * dx + dy * dy + dz * dz) - data[b + 7] - data[e + 3]
            if d < best:
                best = d
    return best * inv_k


@dataclass(frozen=True)
class PlanarChain:
    """A kinematic tree whose joints all turn about the world z axis, with segment-like links.

    Attributes:
        parents: (nj,) parent joint index per joint (-1: the world), parents before children.
        q_index: (nj,) index of the joint's value in the planning vector q, or -1 if locked.
        offsets: (nj, 4) placement in the parent frame: [tx, ty, tz [m], theta0 [rad]]; a locked
            joint's value is folded into theta0.
        signs: (nj,) +1 or -1: the joint axis is ±z.
        segments: (ns, 7) per collision geometry: [ax, ay, az, bx, by, bz, radius] in its joint's
            frame [m] (a sphere is a segment with a = b).
        segment_joint: (ns,) joint index of each segment (-1: fixed to the world).
    """

    parents: NDArray[np.int64]
    q_index: NDArray[np.int64]
    offsets: NDArray[np.float64]
    signs: NDArray[np.float64]
    segments: NDArray[np.float64]
    segment_joint: NDArray[np.int64]

    @property
    def serial(self) -> bool:
        """Whether each joint's parent is the joint before it or the world (a chain without
        branches): then ``_serial_chain_distance`` applies."""
        return all(p in (-1, i - 1) for i, p in enumerate(self.parents.tolist()))

    def pack(self, spheres: NDArray[np.float64], lipschitz: float) -> NDArray[np.float64]:
        """Flat data of the compiled distance.

        Args:
            spheres: (k, 4) obstacle centres and radii [x, y, z, r] [m].
            lipschitz: K [m/rad]; the compiled function returns d_τ / K.

        Returns:
            float64 array: header [nj, ns, k, 1/K], then nj joint rows [parent, q index, tx, ty,
            tz, theta0, sign], ns segment rows [joint, a (3), b (3), radius] sorted by joint
            (world-fixed ones, joint -1, first; ``_serial_chain_distance`` needs the order, and
            the distance, a minimum over segments, does not depend on it), k obstacle rows.
        """
        nj, ns = len(self.parents), len(self.segment_joint)
        joints = np.column_stack([self.parents, self.q_index, self.offsets, self.signs])
        order = np.argsort(self.segment_joint, kind="stable")
        segs = np.column_stack([self.segment_joint, self.segments])[order]
        head = [nj, ns, len(spheres), 1.0 / lipschitz]
        obs = np.asarray(spheres, dtype=float).reshape(-1)
        return np.concatenate([head, joints.reshape(-1), segs.reshape(-1), obs])


def _z_angle(rot: NDArray[np.float64]) -> float | None:
    """Angle of a rotation about z, or None if it is not one."""
    if abs(rot[2, 2] - 1.0) > 1e-9 or np.abs(rot[:2, 2]).max() > 1e-9:
        return None
    return float(np.arctan2(rot[1, 0], rot[0, 0]))


def planar_chain(robot: Robot) -> PlanarChain | None:
    """The planar-chain form of a robot, or None if it has none (then only Coal applies).

    Requires every joint to be revolute about ±z of its frame, every joint placement to be a
    rotation about z (so all axes stay parallel to the world z), and every collision geometry to
    be a sphere, capsule or cylinder (measured as its capsule) whose axis is a segment.

    Args:
        robot: the robot.

    Returns:
        The chain, or None.
    """
    import coal
    import pinocchio as pin

    model = robot.model
    data = model.createData()
    pin.computeJointJacobians(model, data, robot.q_neutral)
    planning = {jid: col for col, jid in enumerate(robot.joint_ids)}
    nj = model.njoints - 1
    parents = np.empty(nj, dtype=np.int64)
    q_index = np.empty(nj, dtype=np.int64)
    offsets = np.empty((nj, 4))
    signs = np.empty(nj)
    for jid in range(1, model.njoints):
        if model.nvs[jid] != 1:
            return None
        col = pin.getJointJacobian(model, data, jid, pin.LOCAL)[:, model.idx_vs[jid]]
        if (
            np.abs(col[:3]).max() > 1e-9
            or np.abs(col[3:5]).max() > 1e-9
            or abs(abs(col[5]) - 1) > 1e-9
        ):
            return None  # not a revolute joint about the joint frame's ±z through its origin
        pl = model.jointPlacements[jid]
        theta0 = _z_angle(np.asarray(pl.rotation))
        if theta0 is None:
            return None
        sign = float(np.sign(col[5]))
        i = jid - 1
        parents[i] = model.parents[jid] - 1
        q_index[i] = planning.get(jid, -1)
        if q_index[i] < 0:
            theta0 += sign * float(robot.q_neutral[model.idx_qs[jid]])
        offsets[i] = [*np.asarray(pl.translation), theta0]
        signs[i] = sign
    segments, seg_joint = [], []
    for g in robot.collision_model.geometryObjects:
        geom = g.geometry
        rot, trans = np.asarray(g.placement.rotation), np.asarray(g.placement.translation)
        if isinstance(geom, coal.Sphere):
            a = b = trans
        elif isinstance(geom, (coal.Capsule, coal.Cylinder)):
            half = float(geom.halfLength) * rot[:, 2]
            a, b = trans - half, trans + half
        else:
            return None
        segments.append([*a, *b, float(geom.radius)])
        seg_joint.append(int(g.parentJoint) - 1)
    return PlanarChain(
        parents=parents,
        q_index=q_index,
        offsets=offsets,
        signs=signs,
        segments=np.array(segments, dtype=float).reshape(-1, 7),
        segment_joint=np.array(seg_joint, dtype=np.int64),
    )


@dataclass(frozen=True, eq=False)
class LipschitzDomain:
    """Clearance d_τ(q)/K in the planning joint space of a robot among static obstacles.

    Joint limits are not part of it: give the engine ``robot.joint_box()`` as its box.

    Attributes:
        robot: the robot.
        scene: the obstacles.
        lipschitz: K [m/rad], by default ``fk_lipschitz_constant(robot)``.
        compiled: the fast compiled distance, or None when the robot is not a planar chain, has
            self-collision pairs, or an obstacle is not a sphere (then ``clearance`` runs Coal).
    """

    robot: Robot
    scene: Scene
    lipschitz: float
    compiled: CompiledDistance | None = field(repr=False)
    _exact: ExactDistance = field(init=False, repr=False)

    def __init__(
        self, robot: Robot, scene: Scene, *, lipschitz: float | None = None, fast: bool = True
    ) -> None:
        """Build the domain.

        Args:
            robot: the robot.
            scene: the obstacles.
            lipschitz: override of K [m/rad]; it must bound the FK Lipschitz constant, or the
                clearance is no longer a certified lower bound.
            fast: use the compiled planar-chain path when the robot and scene allow it.
        """
        k = fk_lipschitz_constant(robot) if lipschitz is None else positive(lipschitz, "lipschitz")
        if not k > 0:
            raise InvalidInputError(
                f"robot {robot.name!r}: no collision geometry moves with "
                "the planning joints (K = 0)",
                name="robot",
                value=robot.name,
            )
        object.__setattr__(self, "robot", robot)
        object.__setattr__(self, "scene", scene)
        object.__setattr__(self, "lipschitz", float(k))
        # One pair table for every query (building it costs more than a query).
        exact = ExactDistance(robot, scene)
        object.__setattr__(self, "_exact", exact)
        compiled = None
        if fast and not exact.self_pairs and all(o.type == "sphere" for o in scene.obstacles):
            chain = planar_chain(robot)
            if chain is not None:
                fn = _serial_chain_distance if chain.serial else _planar_chain_distance
                compiled = CompiledDistance(fn, chain.pack(scene.spheres(), k))
        object.__setattr__(self, "compiled", compiled)

    @property
    def dim(self) -> int:
        return self.robot.dim

    @property
    def lower_bound(self) -> bool:
        """The clearance is a proven lower bound (d_τ/K with K bounding the FK Lipschitz constant)."""
        return True

    def clearance(self, points: ArrayLike) -> NDArray[np.float64]:
        """Certified clearance d_τ/K; points (m, n) [rad] -> (m,) [rad]."""
        if self.compiled is not None:
            return batched(self.compiled)(points)
        return self.exact_clearance(points)

    def exact_clearance(self, points: ArrayLike) -> NDArray[np.float64]:
        """d_τ/K with Coal's distances; points (m, n) [rad] -> (m,) [rad]."""
        return self.task_distance(points) / self.lipschitz

    def task_distance(self, points: ArrayLike) -> NDArray[np.float64]:
        """Coal task-space distance d_τ to the obstacles and the allowed self pairs; points
        (m, n) [rad] -> (m,) [m]."""
        return self._exact.task_distances(points)

    def fast_task_distance(self, points: ArrayLike) -> NDArray[np.float64]:
        """Task-space distance from the compiled planar path; points (m, n) [rad] -> (m,) [m].

        Raises:
            InvalidInputError: if there is no compiled path.
        """
        if self.compiled is None:
            raise InvalidInputError(
                f"robot {self.robot.name!r} with scene {self.scene.name!r} has "
                "no fast path (needs a planar chain and sphere obstacles)",
                name="compiled",
                value=None,
            )
        return batched(self.compiled)(points) * self.lipschitz

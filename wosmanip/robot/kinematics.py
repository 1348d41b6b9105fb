"""Forward kinematics of a Pinocchio kinematic tree, packed into a flat array for numba.

The tree is restricted to the planning joints: every other joint (a locked finger, a fixed joint
already merged by the URDF parser, ...) is folded into the fixed placement between two planning
joints at its locked value, so the packed tree has exactly one row per planning joint and the
numba FK does no work for the locked ones.

Supported planning joints: revolute about any axis (Pinocchio's RX, RY, RZ, RevoluteUnaligned),
prismatic along any axis (PX, PY, PZ, PrismaticUnaligned) and continuous joints (RUBX, RUBY, RUBZ,
RevoluteUnboundedUnaligned: nq = 2, stored by Pinocchio as (cos θ, sin θ); here their planning
value is the angle θ itself). Any other planning joint raises ``InvalidInputError``. Locked joints
may be of any type: their placement is taken from Pinocchio at the locked configuration.

Packed layout (``PackedKinematics.pack()``), one float64 array::

    [0]                     nj: number of packed joints
    [1 + 33 i : 1 + 33 (i + 1)]  joint i (parents come before children):
        [0]      parent packed index, -1 for the world
        [1]      kind: 0 revolute (continuous joints too), 1 prismatic
        [2]      column of the joint's value in the planning vector q
        [3:6]    t: the joint frame's origin in the parent's frame [m] (fixed)
        [6:15]   A = R_fix, row-major          (the joint frame's rotation at value 0)
        [15:24]  B = R_fix [u]x  (revolute) or b = R_fix u in [15:18] (prismatic)
        [24:33]  C = R_fix [u]x^2 (revolute), unused (prismatic)

With Rodrigues' formula the joint's placement in its parent's frame is, for a value θ,
revolute: (A + sin θ B + (1 - cos θ) C, t); prismatic: (A, t + θ b), and the world placement is
R_i = R_p R_local, t_i = t_p + R_p t_local (R_p = I, t_p = 0 for the world).

``fk_into`` is the inlinable numba kernel (``inline="always"``: a call with array arguments that is
not inlined costs ~50 ns in numba, as much as a joint's whole FK); it writes, for packed joint i,
the world rotation (row-major, 9) and translation (3) at ``out[12 i : 12 i + 12]``.

Note: numba's on-disk cache of a function that inlines ``fk_into`` does not notice edits of this
file; clear the ``__pycache__`` ``.nbi/.nbc`` files of the caller after changing the kernel.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import dataclass

import numba
import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from ..errors import InvalidInputError

__all__ = ["FRAME_SIZE", "JOINT_ROW", "PackedKinematics", "axis_distance_bounds", "fk_into",
           "forward_kinematics", "pack_kinematics"]  # fmt: skip

#: Floats per packed joint row.
JOINT_ROW = 33
#: Floats per joint in the FK output: rotation (9, row-major) then translation (3).
FRAME_SIZE = 12

REVOLUTE = 0
PRISMATIC = 1

_REVOLUTE_AXES = {"JointModelRX": (1.0, 0.0, 0.0), "JointModelRY": (0.0, 1.0, 0.0),
                  "JointModelRZ": (0.0, 0.0, 1.0)}  # fmt: skip
_CONTINUOUS_AXES = {"JointModelRUBX": (1.0, 0.0, 0.0), "JointModelRUBY": (0.0, 1.0, 0.0),
                    "JointModelRUBZ": (0.0, 0.0, 1.0)}  # fmt: skip
_PRISMATIC_AXES = {"JointModelPX": (1.0, 0.0, 0.0), "JointModelPY": (0.0, 1.0, 0.0),
                   "JointModelPZ": (0.0, 0.0, 1.0)}  # fmt: skip


def joint_kind_axis(model: pin.Model, jid: int) -> tuple[int, NDArray[np.float64], int]:
    """Kind (REVOLUTE | PRISMATIC), unit axis in the joint frame and nq of a model joint.

    Raises:
        InvalidInputError: the joint is not revolute, continuous or prismatic.
    """
    joint = model.joints[jid]
    name = joint.shortname()
    if name in _REVOLUTE_AXES:
        return REVOLUTE, np.array(_REVOLUTE_AXES[name]), 1
    if name in _CONTINUOUS_AXES:
        return REVOLUTE, np.array(_CONTINUOUS_AXES[name]), 2
    if name in _PRISMATIC_AXES:
        return PRISMATIC, np.array(_PRISMATIC_AXES[name]), 1
    if name in ("JointModelRevoluteUnaligned", "JointModelRevoluteUnboundedUnaligned",
                "JointModelPrismaticUnaligned"):  # fmt: skip
        # The axis from the motion subspace S (6 x 1, [linear; angular] in the joint frame):
        # not every unaligned joint exposes its axis to Python.
        jdata = joint.createData()
        joint.calc(jdata, pin.neutral(model)[joint.idx_q : joint.idx_q + joint.nq])
        motion = np.asarray(jdata.S, dtype=float).reshape(6)
        kind = PRISMATIC if "Prismatic" in name else REVOLUTE
        axis = motion[:3] if kind == PRISMATIC else motion[3:]
        axis = axis / np.linalg.norm(axis)
        return kind, axis, 2 if "Unbounded" in name else 1
    raise InvalidInputError(f"joint {model.names[jid]!r} ({name}) is not revolute, continuous or "
                            "prismatic; the packed FK cannot plan with it (lock it)",
                            name="joint", value=model.names[jid])  # fmt: skip


def _skew(u: NDArray[np.float64]) -> NDArray[np.float64]:
    return np.array([[0.0, -u[2], u[1]], [u[2], 0.0, -u[0]], [-u[1], u[0], 0.0]])


@dataclass(frozen=True)
class PackedKinematics:
    """A kinematic tree of planning joints with the locked joints folded in.

    Attributes:
        joint_ids: (nj,) Pinocchio ids of the packed joints (the planning joints, model order).
        parents: (nj,) packed parent index, -1 for the world.
        kinds: (nj,) REVOLUTE (0) or PRISMATIC (1).
        q_index: (nj,) column of each joint's value in the planning vector q.
        axes: (nj, 3) unit joint axes in the joint frame.
        rotations: (nj, 3, 3) R_fix: rotation of the joint frame in its packed parent's frame at
            joint value 0 (locked joints in between at their locked values).
        translations: (nj, 3) t: origin of the joint frame in its packed parent's frame [m].
        lower: (nj,) lower limits of the joint values (-inf if none) [rad] or [m].
        upper: (nj,) upper limits.
        body_of_joint: model joint id -> packed index of the planning joint whose frame it moves
            with (-1: the world), for every model joint.
        frame_of_joint: model joint id -> placement of that joint's frame in its packed body's
            frame (identity for planning joints), as a pin.SE3.
    """

    joint_ids: tuple[int, ...]
    parents: NDArray[np.int64]
    kinds: NDArray[np.int64]
    q_index: NDArray[np.int64]
    axes: NDArray[np.float64]
    rotations: NDArray[np.float64]
    translations: NDArray[np.float64]
    lower: NDArray[np.float64]
    upper: NDArray[np.float64]
    body_of_joint: dict[int, int]
    frame_of_joint: dict[int, pin.SE3]

    @property
    def n_joints(self) -> int:
        return len(self.joint_ids)

    def attach(self, joint_id: int, placement: pin.SE3) -> tuple[int, pin.SE3]:
        """The packed body and placement of something fixed to a model joint.

        Args:
            joint_id: Pinocchio joint id (0: the world).
            placement: its placement in that joint's frame.

        Returns:
            (packed body index or -1 for the world, placement in that body's frame).
        """
        return self.body_of_joint[joint_id], self.frame_of_joint[joint_id] * placement

    def ancestors(self, body: int) -> list[int]:
        """Packed joints that move ``body`` (itself included), root first; [] for the world."""
        out: list[int] = []
        while body >= 0:
            out.append(body)
            body = int(self.parents[body])
        return out[::-1]

    def pack(self) -> NDArray[np.float64]:
        """The flat float64 array read by ``fk_into`` (layout: module docstring)."""
        rows = np.zeros((self.n_joints, JOINT_ROW))
        for i in range(self.n_joints):
            rot, u = self.rotations[i], self.axes[i]
            rows[i, 0:3] = (self.parents[i], self.kinds[i], self.q_index[i])
            rows[i, 3:6] = self.translations[i]
            rows[i, 6:15] = rot.reshape(-1)
            if self.kinds[i] == REVOLUTE:
                k = _skew(u)
                rows[i, 15:24] = (rot @ k).reshape(-1)
                rows[i, 24:33] = (rot @ k @ k).reshape(-1)
            else:
                rows[i, 15:18] = rot @ u
        return np.concatenate([[float(self.n_joints)], rows.reshape(-1)])


def _skew_free(u: NDArray[np.float64], x: NDArray[np.float64]) -> tuple[float, float]:
    """Axial and radial parts (u·x, |x - (u·x) u|) of x about the unit axis u."""
    a = float(u @ x)
    return a, float(np.linalg.norm(x - a * u))


#: Samples of the joint angle in the one bound that is not closed-form (``axis_distance_bounds``).
_ANGLE_SAMPLES = 2048


def axis_distance_bounds(packed: PackedKinematics, body: int,
                         point: ArrayLike) -> NDArray[np.float64]:  # fmt: skip
    """Per packed joint j, a bound ρ_j on the speed of a point per unit speed of joint j.

    For a revolute joint j moving the point, ρ_j bounds the distance from j's axis to the point
    over ALL values of the joints between them (so over any configuration, inside the joint limits
    or not); for a prismatic joint, ρ_j = 1; for a joint that does not move it, 0. Then the point's
    Jacobian has column norms <= ρ_j and ‖J‖₂ <= ‖J‖_F <= ‖ρ‖₂.

    The bound follows the path j -> a_1 -> ... -> a_m = body: the point's offset from j's origin is
    the sum of the link offsets T_1 = t_{a_1} (in j's frame), T_i = t_{a_i} (in a_{i-1}'s frame,
    turned by a_{i-1}), ..., T_{m+1} = the point (in the body's frame); a prismatic a_i adds its
    largest travel δ_i = max(|lower|, |upper|) to T_i. By the triangle inequality the distance
    from j's axis is at most |P_j T_1| + Σ |T_i| (P_j projects out j's axis; T_1 is fixed in j's
    frame). Two consecutive terms separated by a revolute joint a_i (both without travel) are
    also bounded together, exactly: the set {T_i + R_i Rot(u_i, θ) T_{i+1}} is a circle, of largest
    norm sqrt((w·T_i + α)² + (|T_i - (w·T_i) w| + β)²) with w = R_i u_i the axis, α and β the axial
    and radial parts of T_{i+1} about u_i; for i = 1 the norm after P_j is maximised over 2048
    angles plus β·π/2048, the most it can change between samples. A dynamic programme over the
    terms keeps, for each, the cheaper of "alone" and "paired with the next".

    Args:
        packed: the packed tree.
        body: the packed joint whose frame the point is fixed in (-1: the world).
        point: (3,) the point in that frame [m].

    Returns:
        (nj,) ρ [m/rad] (revolute) or 1 (prismatic), 0 for joints that do not move the point.

    Raises:
        InvalidInputError: a prismatic joint on the path has no finite limits.
    """
    c = np.asarray(point, dtype=float).reshape(3)
    rho = np.zeros(packed.n_joints)
    path = packed.ancestors(body)

    def travel(a: int) -> float:
        if packed.kinds[a] != PRISMATIC:
            return 0.0
        d = float(max(abs(packed.lower[a]), abs(packed.upper[a])))
        if not np.isfinite(d):
            raise InvalidInputError(f"prismatic joint {packed.joint_ids[a]} has no finite limits: "
                                    "no Lipschitz bound", name="packed",
                                    value=packed.joint_ids[a])  # fmt: skip
        return d

    for pos, j in enumerate(path):
        if packed.kinds[j] == PRISMATIC:
            rho[j] = 1.0
            continue
        after = path[pos + 1 :]
        terms = [packed.translations[a] for a in after] + [c]
        trav = [travel(a) for a in after] + [0.0]
        rho[j] = _chain_bound(packed, packed.axes[j], after, terms, trav) * (1.0 + 1e-12)
    return rho


def _chain_bound(packed: PackedKinematics, axis: NDArray[np.float64], after: list[int],
                 terms: list[NDArray[np.float64]], trav: list[float]) -> float:  # fmt: skip
    """Dynamic programme of ``axis_distance_bounds`` for one joint (axis) and one point."""
    proj = np.eye(3) - np.outer(axis, axis)
    m = len(after)

    def alone(i: int) -> float:  # i: 0-based term index
        v = proj @ terms[0] if i == 0 else terms[i]
        return float(np.linalg.norm(v)) + trav[i]

    def paired(i: int) -> float | None:
        # Terms i and i + 1 across joint a = after[i]: needs a revolute, no travel on either.
        if i >= m or packed.kinds[after[i]] != REVOLUTE or trav[i] or trav[i + 1]:
            return None
        a = after[i]
        u, rot = packed.axes[a], packed.rotations[a]
        t = terms[i]
        if i == 0:
            # Every ball of a body shares this sampled term unless the point itself is terms[1],
            # so it is memoised on its inputs (a domain build asks for each ball and joint).
            return _ring_bound(*(tuple(np.ravel(v).tolist()) for v in (axis, u, rot, t, terms[1])))
        # Exact largest norm over the circle.
        alpha, beta = _skew_free(u, terms[i + 1])
        w = rot @ u
        wt = float(w @ t)
        return float(np.hypot(wt + alpha, np.linalg.norm(t - wt * w) + beta))

    best = [0.0] * (m + 3)
    for i in range(m, -1, -1):
        b = alone(i) + best[i + 1]
        pr = paired(i)
        if pr is not None:
            b = min(b, pr + best[i + 2])
        best[i] = b
    return best[0]


@functools.lru_cache(maxsize=16_384)
def _ring_bound(axis: tuple, u: tuple, rot: tuple, t: tuple, nxt: tuple) -> float:
    """Largest distance from ``axis`` (through the origin) of t + R Rot(u, θ) nxt over θ: the
    first paired term of ``_chain_bound``, sampled at ``_ANGLE_SAMPLES`` angles (tuples, so that
    it can be memoised; rot is row-major)."""
    axis_v, u_v, t_v, nxt_v = (np.array(v) for v in (axis, u, t, nxt))
    rot_m = np.array(rot).reshape(3, 3)
    proj = np.eye(3) - np.outer(axis_v, axis_v)
    theta = np.linspace(0.0, 2 * np.pi, _ANGLE_SAMPLES, endpoint=False)
    alpha, beta = _skew_free(u_v, nxt_v)
    w = rot_m @ u_v
    e1 = nxt_v - alpha * u_v
    e2 = np.cross(u_v, e1)
    ring = np.outer(np.cos(theta), rot_m @ e1) + np.outer(np.sin(theta), rot_m @ e2)
    pts = (t_v + alpha * w)[None] + ring
    # Between samples (π/N apart at most) the norm changes by at most β π / N.
    return float(np.max(np.linalg.norm(pts @ proj.T, axis=1))) + beta * np.pi / len(theta)


def pack_kinematics(model: pin.Model, planning_joints: Sequence[int | str],
                    q_locked: ArrayLike) -> PackedKinematics:  # fmt: skip
    """Pack a Pinocchio model restricted to planning joints.

    Args:
        model: the Pinocchio model.
        planning_joints: the planning joints (ids or names) in the order of the planning vector
            q; they must appear in model order (parents before children), as ``Robot`` has them.
        q_locked: (nq,) a full configuration giving the values of every other joint.

    Returns:
        The packed tree.

    Raises:
        InvalidInputError: a planning joint is unknown, repeated, out of model order, or of an
            unsupported type; q_locked has the wrong shape.
    """
    ids: list[int] = []
    for j in planning_joints:
        if isinstance(j, str):
            if not model.existJointName(j):
                raise InvalidInputError(f"unknown joint {j!r}", name="planning_joints", value=j)
            j = int(model.getJointId(j))
        if not 0 < int(j) < model.njoints:
            raise InvalidInputError(f"joint id {j} is not a joint of the model",
                                    name="planning_joints", value=j)  # fmt: skip
        ids.append(int(j))
    if len(set(ids)) != len(ids) or ids != sorted(ids):
        raise InvalidInputError(f"planning joints must be distinct and in model order, got {ids}",
                                name="planning_joints", value=ids)  # fmt: skip
    q0 = np.asarray(q_locked, dtype=float).reshape(-1)
    if q0.shape != (model.nq,):
        raise InvalidInputError(f"q_locked must have shape ({model.nq},), got {q0.shape}",
                                name="q_locked", value=q_locked)  # fmt: skip
    data = model.createData()
    pin.forwardKinematics(model, data, q0)
    column = {jid: c for c, jid in enumerate(ids)}
    body: dict[int, int] = {0: -1}
    frame: dict[int, pin.SE3] = {0: pin.SE3.Identity()}
    n = len(ids)
    parents = np.empty(n, dtype=np.int64)
    kinds = np.empty(n, dtype=np.int64)
    axes = np.empty((n, 3))
    rotations = np.empty((n, 3, 3))
    translations = np.empty((n, 3))
    lower = np.full(n, -np.inf)
    upper = np.full(n, np.inf)
    for jid in range(1, model.njoints):
        p = int(model.parents[jid])
        if jid not in column:  # locked: folded into its packed body at the locked value
            body[jid] = body[p]
            frame[jid] = frame[p] * data.liMi[jid]
            continue
        i = column[jid]
        kind, axis, nq = joint_kind_axis(model, jid)
        fix = frame[p] * model.jointPlacements[jid]
        parents[i], kinds[i], axes[i] = body[p], kind, axis
        rotations[i] = np.asarray(fix.rotation)
        translations[i] = np.asarray(fix.translation)
        if nq == 1:
            iq = model.idx_qs[jid]
            lower[i], upper[i] = model.lowerPositionLimit[iq], model.upperPositionLimit[iq]
        body[jid] = i
        frame[jid] = pin.SE3.Identity()
    return PackedKinematics(joint_ids=tuple(ids), parents=parents, kinds=kinds,
                            q_index=np.arange(n, dtype=np.int64), axes=axes, rotations=rotations,
                            translations=translations, lower=lower, upper=upper,
                            body_of_joint=body, frame_of_joint=frame)  # fmt: skip


@numba.njit(inline="always")
def fk_into(q, kin, base, out):  # pragma: no cover - compiled
    """World (rotation, translation) of each packed joint into out[12 i : 12 i + 12].

    Args:
        q: (n,) planning values.
        kin: array holding the packed kinematics at offset ``base``.
        base: offset of the packed kinematics (its nj entry) in ``kin``.
        out: float64 array of at least 12 nj entries.
    """
    nj = int(kin[base])
    for i in range(nj):
        b = base + 1 + JOINT_ROW * i
        p = int(kin[b])
        x = q[int(kin[b + 2])]
        tx, ty, tz = kin[b + 3], kin[b + 4], kin[b + 5]
        if int(kin[b + 1]) == REVOLUTE:
            s = np.sin(x)
            c = 1.0 - np.cos(x)
            l0 = kin[b + 6] + s * kin[b + 15] + c * kin[b + 24]
            l1 = kin[b + 7] + s * kin[b + 16] + c * kin[b + 25]
            l2 = kin[b + 8] + s * kin[b + 17] + c * kin[b + 26]
            l3 = kin[b + 9] + s * kin[b + 18] + c * kin[b + 27]
            l4 = kin[b + 10] + s * kin[b + 19] + c * kin[b + 28]
            l5 = kin[b + 11] + s * kin[b + 20] + c * kin[b + 29]
            l6 = kin[b + 12] + s * kin[b + 21] + c * kin[b + 30]
            l7 = kin[b + 13] + s * kin[b + 22] + c * kin[b + 31]
            l8 = kin[b + 14] + s * kin[b + 23] + c * kin[b + 32]
        else:
            l0, l1, l2 = kin[b + 6], kin[b + 7], kin[b + 8]
            l3, l4, l5 = kin[b + 9], kin[b + 10], kin[b + 11]
            l6, l7, l8 = kin[b + 12], kin[b + 13], kin[b + 14]
            tx += x * kin[b + 15]
            ty += x * kin[b + 16]
            tz += x * kin[b + 17]
        o = FRAME_SIZE * i
        if p < 0:
            out[o], out[o + 1], out[o + 2] = l0, l1, l2
            out[o + 3], out[o + 4], out[o + 5] = l3, l4, l5
            out[o + 6], out[o + 7], out[o + 8] = l6, l7, l8
            out[o + 9], out[o + 10], out[o + 11] = tx, ty, tz
        else:
            po = FRAME_SIZE * p
            p0, p1, p2 = out[po], out[po + 1], out[po + 2]
            p3, p4, p5 = out[po + 3], out[po + 4], out[po + 5]
            p6, p7, p8 = out[po + 6], out[po + 7], out[po + 8]
            out[o] = p0 * l0 + p1 * l3 + p2 * l6
            out[o + 1] = p0 * l1 + p1 * l4 + p2 * l7
            out[o + 2] = p0 * l2 + p1 * l5 + p2 * l8
            out[o + 3] = p3 * l0 + p4 * l3 + p5 * l6
            out[o + 4] = p3 * l1 + p4 * l4 + p5 * l7
            out[o + 5] = p3 * l2 + p4 * l5 + p5 * l8
            out[o + 6] = p6 * l0 + p7 * l3 + p8 * l6
            out[o + 7] = p6 * l1 + p7 * l4 + p8 * l7
            out[o + 8] = p6 * l2 + p7 * l5 + p8 * l8
            out[o + 9] = out[po + 9] + p0 * tx + p1 * ty + p2 * tz
            out[o + 10] = out[po + 10] + p3 * tx + p4 * ty + p5 * tz
            out[o + 11] = out[po + 11] + p6 * tx + p7 * ty + p8 * tz


@numba.njit(cache=True)
def _fk(q, kin):  # pragma: no cover - compiled
    out = np.empty(FRAME_SIZE * int(kin[0]))
    fk_into(q, kin, 0, out)
    return out


def forward_kinematics(packed: PackedKinematics | NDArray[np.float64],
                       q: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:  # fmt: skip
    """World placements of the packed joints at one planning configuration (numba).

    Args:
        packed: the tree, or its ``pack()`` array.
        q: (n,) planning values [rad] or [m].

    Returns:
        (nj, 3, 3) rotations and (nj, 3) translations [m], in packed (model) order.
    """
    kin = packed.pack() if isinstance(packed, PackedKinematics) else np.ascontiguousarray(
        packed, dtype=float)  # fmt: skip
    nj = int(kin[0])
    x = np.ascontiguousarray(q, dtype=float).reshape(-1)
    if x.shape != (nj,) or not np.all(np.isfinite(x)):
        raise InvalidInputError(f"q must be {nj} finite numbers, got {np.shape(q)}", name="q",
                                value=q)  # fmt: skip
    out = _fk(x, kin).reshape(nj, FRAME_SIZE)
    return out[:, :9].reshape(nj, 3, 3), out[:, 9:].copy()

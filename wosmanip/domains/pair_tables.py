"""Self pairs that one or two revolute joints move, as certified clearance tables.

A self pair (a, b) of collision geometries changes its distance only through the joints R that
move one of them and not the other (the symmetric difference of the joints above a and above
b: a joint moving both moves them rigidly together). When R is one or two revolute joints, the
pair's collision set is a set of θ = q_R alone, 2π-periodic in each angle, so the C-space
distance from q to it is at least the distance on the torus from θ to it. This module
tabulates a lower bound of that distance once per robot, from Coal on the robot's own meshes,
and the clearance reads it with at most four lookups instead of measuring ball pairs.

Why. A UR5's upper arm passes 16 mm from its base and its wrist 2 link 14 mm from its
forearm over most of the joint box. Ball covers coarser than 1 cm read every configuration in
self collision there, and an 881-ball cover costs 41-49 µs a query, three quarters of it in
self pairs; the same pairs from tables cost a few lookups.

Construction (``pair_table``). Cells of a grid on the torus [0, 2π)^m (m = |R|) are split
quadtree-wise. A cell with centre θ_c and half side e is certified free when

    d(θ_c) > Σ_j ρ_j e + tolerance,

d being the distance between the two geometries at θ_c [m] and ρ_j a bound on how fast joint
j moves any point of the geometry it moves relative to the other [m/rad] (the largest distance
from j's axis to that geometry, ``geometry_lipschitz_radii``): |d(θ) - d(θ_c)| <= Σ_j ρ_j
|θ_j - θ_{c,j}|, so d > 0 over the whole cell. The test is Coal's distance of the two convex
hulls (a lower bound of d, a few µs) and, where that fails, Coal's collision test of the meshes
with the right side as security margin (exact). A cell that is not certified is split until
its side is the finest (2π / 2**levels); one whose centre is in contact is split only down to
8 finest cells a side, then kept whole. The cells left, U, hold every θ in contact. Each
cell is decided from its own centre and size, so a table of many first cells splits them
between forked processes, one per core (``_split_cells``): the same cells and table, in about
half the time on two cores (the UR5's base / upper arm table, 38 s alone, most of its first
build).

The table holds, at nodes θ_i = i·h of a grid of ``size`` nodes a side (h = 2π / size, 256
by default), a lower bound E_i on the torus distance from θ_i to U [rad]: a Euclidean
distance transform of the finest cells, less half a cell's diagonal (it measures centre to
centre), read at every node of the coarser grid. The distance to U is 1-Lipschitz, so at any θ

    clearance(θ) = max over the corners c of θ's grid cell of  E_c - |θ - θ_c|

is a lower bound on the C-space distance from q to the pair's collision set. Negative (or
zero) values mean "maybe in contact". A pair whose U is empty never collides: it needs no table.
With a margin m > 0 (a domain's required clearance), contact means "nearer than m": the cells
are certified against Σ_j ρ_j e + m, and the table is another one, cached under its own key.

Packed rows (``pack_tables``, read by ``table_clearance``)::

    row (6): [column of joint 1, column of joint 2 (-1: none), size, h, offset of E, 0]
    then E of each row, size^m floats, row-major (joint 1 first).
"""
# numba-stamp: robot/kinematics.py=041e10d9d248

from __future__ import annotations

import hashlib
import multiprocessing as mp
import os
from collections.abc import Sequence
from dataclasses import dataclass

import coal
import numba
import numpy as np
import pinocchio as pin
from numpy.typing import NDArray
from scipy import ndimage

from ..robot.cover_cache import cached_arrays, geometry_bytes
from ..robot.distance import _hull
from ..robot.kinematics import REVOLUTE, PackedKinematics
from ..robot.lipschitz import geometry_lipschitz_radii
from ..robot.model import Robot

__all__ = [
    "TABLE_ROW",
    "PairTable",
    "cached_pair_table",
    "pack_tables",
    "pair_table",
    "table_clearance",
    "table_joints",
    "table_problem",
]  # fmt: skip

#: Floats per packed table row.
TABLE_ROW = 6
#: Coal's distances are trusted to this much [m]: GJK stops within ~1e-6 m.
COAL_TOLERANCE = 1e-5
_TWO_PI = 2.0 * np.pi
#: Slack of a lookup's arithmetic [rad] (the reduction of θ modulo 2π and the corner distance).
_LOOKUP_SLACK = 1e-12


@dataclass(frozen=True)
class PairTable:
    """The clearance table of one self pair (module docstring).

    Attributes:
        geometries: (a, b) indices into ``robot.collision_model.geometryObjects``.
        columns: columns of the joints of R in the planning vector q (1 or 2).
        rho: (m,) ρ_j: the most joint j moves either geometry relative to the other [m/rad].
        size: nodes a side of the stored grid (h = 2π / size).
        values: (size,)*m E_i [rad]: lower bounds on the torus distance from node i to U.
        evaluations: Coal distances the construction took.
        margin: what counts as contact: the geometries nearer than this [m] (a domain's
            required clearance).
    """

    geometries: tuple[int, int]
    columns: tuple[int, ...]
    rho: NDArray[np.float64]
    size: int
    values: NDArray[np.float64]
    evaluations: int
    margin: float = 0.0

    @property
    def step(self) -> float:
        """h = 2π / size [rad]."""
        return _TWO_PI / self.size

    def clearance(self, theta: NDArray[np.float64]) -> NDArray[np.float64]:
        """The table's lower bound at angles θ (k, m) [rad] (the compiled lookup's values)."""
        rows = pack_tables([self], offset=0)
        theta = np.atleast_2d(np.asarray(theta, dtype=float))
        q = np.zeros((len(theta), max(self.columns) + 1))
        q[:, list(self.columns)] = theta
        return _lookups(q, rows)


def table_joints(kin: PackedKinematics, body_a: int, body_b: int) -> tuple[int, ...] | None:
    """The packed joints R of a pair of bodies (module docstring) when they are one or two
    revolute joints, else None (none, three or more, or a prismatic one)."""
    rel = sorted(set(kin.ancestors(body_a)) ^ set(kin.ancestors(body_b)))
    if not 1 <= len(rel) <= 2 or any(int(kin.kinds[j]) != REVOLUTE for j in rel):
        return None
    return tuple(rel)


def pair_table(robot: Robot, kin: PackedKinematics, a: int, b: int, joints: Sequence[int], *,
               levels: int = 10, coarse: int = 4, stored: int = 8,
               margin: float = 0.0) -> PairTable | None:  # fmt: skip
    """Build the table of self pair (a, b), whose relative pose the packed ``joints`` move.

    Args:
        robot: the robot.
        kin: its packed kinematics (``pack_kinematics``).
        a, b: geometry indices of the pair.
        joints: the packed joints R (``table_joints``).
        levels: the finest cells are 2π / 2**levels a side.
        coarse: the first split is into 2**coarse cells a side.
        stored: the stored grid has 2**stored nodes a side (at most 2**levels).
        margin: contact is the geometries nearer than this [m] (0: touching).

    Returns:
        The table, or None when no θ can bring the pair into contact (U is empty).
    """
    m = len(joints)
    cols = tuple(int(kin.q_index[j]) for j in joints)
    radii = geometry_lipschitz_radii(robot)
    moves_a = radii[a] > 0
    moves_b = radii[b] > 0
    rho = np.array([radii[a, c] if moves_a[c] and not moves_b[c] else radii[b, c] for c in cols])
    n_fine = 2**levels
    h = _TWO_PI / n_fine
    job = _Job(robot, a, b, cols, rho, levels, margin)
    cells = [(coarse, idx) for idx in np.ndindex(*(2**coarse,) * m)]
    found, evaluations = _split_cells(job, cells)
    blocked = np.zeros((n_fine,) * m, dtype=bool)
    for level, idx in found:
        s = 2 ** (levels - level)
        blocked[tuple(slice(i * s, (i + 1) * s) for i in idx)] = True
    if not blocked.any():
        return None
    # Torus distance transform: pad by half a period each side so that the nearest blocked
    # cell of every node is in the padded grid (no torus distance exceeds half a period a side).
    pad = n_fine // 2
    wrapped = np.pad(~blocked, pad, mode="wrap")
    dist = ndimage.distance_transform_edt(wrapped)[(slice(pad, pad + n_fine),) * m] * h
    # The transform measures centre to centre; a blocked cell reaches half its diagonal nearer.
    values = np.maximum(dist - 0.5 * h * np.sqrt(m), 0.0)
    step = 2 ** (levels - min(stored, levels))
    values = np.ascontiguousarray(values[(slice(None, None, step),) * m])
    return PairTable(geometries=(a, b), columns=cols, rho=rho, size=n_fine // step,
                     values=values, evaluations=evaluations, margin=margin)  # fmt: skip


@dataclass(frozen=True)
class _Job:
    """One table's quadtree: the pair, its joints' columns and speeds, the finest level and the
    contact margin (``pair_table``)."""

    robot: Robot
    a: int
    b: int
    cols: tuple[int, ...]
    rho: NDArray[np.float64]
    levels: int
    margin: float


def _quadtree(job: _Job, cells: list[tuple[int, tuple[int, ...]]]) -> tuple[list, int]:
    """The cells of U under ``cells`` (module docstring), as (level, index) pairs, and the
    Coal calls it took. Each cell is decided from its own centre and size alone, so the cells
    can be split in any order and between processes: the same cells come out."""
    distance = _PairDistance(job.robot, job.a, job.b)
    q = np.zeros(job.robot.dim)
    h = _TWO_PI / 2**job.levels
    speed = float(np.sum(job.rho))
    found = []
    todo = list(cells)
    while todo:
        level, idx = todo.pop()
        s = 2 ** (job.levels - level)
        q[list(job.cols)] = (np.asarray(idx) * s + 0.5 * (s - 1)) * h
        need = speed * 0.5 * s * h + COAL_TOLERANCE + job.margin
        finest = level == job.levels
        distance.place(q)
        # The hulls certify most cells for a few µs; the meshes are tested where they do not.
        if distance.hulls() > need or distance.apart(need):
            continue
        if finest or (level >= job.levels - 3 and not distance.apart(job.margin)):
            found.append((level, idx))
            continue
        todo.extend((level + 1, tuple(2 * np.asarray(idx) + np.asarray(off)))
                    for off in np.ndindex(*(2,) * len(idx)))  # fmt: skip
    return found, distance.calls


#: The job the forked workers of ``_split_cells`` read (set before the fork, so each child
#: has the robot without pickling it).
_FORKED: _Job | None = None
#: A table of at least this many first cells is split between processes (a UR5's base / upper
#: arm table took 38 s alone, most of its first build); fewer are not worth a fork.
PARALLEL_MIN_CELLS = 64


def _forked(cells: list[tuple[int, tuple[int, ...]]]) -> tuple[list, int]:
    assert _FORKED is not None
    return _quadtree(_FORKED, cells)


def _workers() -> int:
    """The processes a table may use: the cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def _split_cells(job: _Job, cells: list[tuple[int, tuple[int, ...]]]) -> tuple[list, int]:
    """``_quadtree`` of the cells, spread over forked processes when there are cores and cells
    enough and the platform forks (else in this process): the same cells, in another order,
    and the same count of calls. A daemonic process (a ``multiprocessing.Pool`` worker) may
    not have children, so it builds in its own process."""
    global _FORKED
    workers = min(_workers(), 8)
    if (workers < 2 or len(cells) < PARALLEL_MIN_CELLS or mp.current_process().daemon
            or "fork" not in mp.get_all_start_methods()):  # fmt: skip
        return _quadtree(job, cells)
    # Interleaved chunks, several per worker: neighbouring cells cost alike, far ones do not.
    chunks = [cells[i :: 4 * workers] for i in range(4 * workers)]
    _FORKED = job
    try:
        with mp.get_context("fork").Pool(workers) as pool:
            parts = pool.map(_forked, chunks)
    finally:
        _FORKED = None
    found = [c for part, _ in parts for c in part]
    return found, sum(n for _, n in parts)


class _PairDistance:
    """Coal's tests of one geometry pair at planning configurations: the distance of their
    convex hulls (a lower bound of the meshes', ~12 µs on a UR5's links) and whether the meshes
    come within a margin (exact, 80-200 µs, against ~340 µs for the meshes' distance)."""

    def __init__(self, robot: Robot, a: int, b: int) -> None:
        self.robot = robot
        self.objects = [robot.collision_model.geometryObjects[i] for i in (a, b)]
        self.shapes = [o.geometry for o in self.objects]
        self.hull_shapes = [_hull(g) or g for g in self.shapes]
        self.data = robot.model.createData()
        self.distance_request = coal.DistanceRequest()
        self.distance_result = coal.DistanceResult()
        self.collision_result = coal.CollisionResult()
        self.placed: list[coal.Transform3s] = []
        self.calls = 0

    def place(self, q: NDArray[np.float64]) -> None:
        """Place both geometries at planning configuration q."""
        pin.forwardKinematics(self.robot.model, self.data, self.robot.configuration(q))
        self.placed = []
        for o in self.objects:
            m = self.data.oMi[int(o.parentJoint)] * o.placement
            self.placed.append(coal.Transform3s(m.rotation, m.translation))

    def hulls(self) -> float:
        """The placed hulls' distance [m], at most the meshes' (<= 0: they touch)."""
        self.distance_result.clear()
        self.calls += 1
        return float(coal.distance(self.hull_shapes[0], self.placed[0], self.hull_shapes[1],
                                   self.placed[1], self.distance_request,
                                   self.distance_result))  # fmt: skip

    def apart(self, margin: float) -> bool:
        """Whether the placed meshes are more than ``margin`` apart [m]."""
        request = coal.CollisionRequest()
        request.security_margin = margin
        self.collision_result.clear()
        self.calls += 1
        return not coal.collide(self.shapes[0], self.placed[0], self.shapes[1], self.placed[1],
                                request, self.collision_result)  # fmt: skip


#: Names the tables in the caches; bump it when ``pair_table`` changes what it returns.
_CACHE = "pair-table-v1"
#: Tables found in this process, by fingerprint (``cached_pair_table``).
_MEMO: dict[str, PairTable | None] = {}
#: Spot check of a cached table: angles of each kind (in contact, positive), points around each
#: positive one, most angles drawn, seed.
_CHECK_CONFIGURATIONS = 3
_CHECK_POINTS = 2
_CHECK_TRIES = 64
_CHECK_SEED = 20262
#: Seeded angles at which a cached "never in contact" is checked (about 15 ms a UR5 pair): the
#: UR5's forearm / wrist 2 and base / upper arm pairs touch at a few per cent of their angles,
#: which the six of a table's check missed (``test_pair_tables.py``).
_NEVER_ANGLES = 128


def cached_pair_table(robot: Robot, kin: PackedKinematics, a: int, b: int,
                      joints: Sequence[int], margin: float = 0.0) -> PairTable | None:  # fmt: skip
    """``pair_table`` of (a, b) at its default resolution (1 joint: 2**14 finest cells, 2
    joints: 2**10 a side), read from the shipped or user cache when it is there
    (``wosmanip.robot.cover_cache.cached_arrays``), once per process.

    The key holds what the table depends on: both geometries (shape, mesh, placement), where
    each is fixed on its packed body, the packed kinematics and the table's parameters.
    """
    levels = 14 if len(joints) == 1 else 10
    objs = robot.collision_model.geometryObjects
    common = [np.asarray(joints, dtype=np.int64).tobytes(),
              f"levels={levels}|tolerance={COAL_TOLERANCE!r}".encode()]  # fmt: skip
    if margin:  # keys of the contact tables (margin 0) are those they always had
        common.append(f"margin={float(margin)!r}".encode())
    for i in (a, b):
        body, placement = kin.attach(int(objs[i].parentJoint), objs[i].placement)
        common += [str(body).encode(), np.round(placement.homogeneous, 12).tobytes()]
    for f in (kin.parents, kin.kinds, kin.q_index, kin.axes, kin.rotations, kin.translations):
        common.append(np.ascontiguousarray(f).tobytes())
    # Each robot loaded (one per MBM request) is a new Python object, and reading a mesh's
    # triangles for the disk key costs ~20 ms a link: within a process, a table is found again
    # by a fingerprint of what changes between robots (vertices, counts, placements, joints).
    finger = hashlib.sha256(b"".join(common))
    for i in (a, b):
        g = objs[i]
        finger.update(f"{g.name}|{int(g.parentJoint)}|{type(g.geometry).__name__}|".encode())
        finger.update(np.round(np.asarray(g.placement.homogeneous), 12).tobytes())
        if isinstance(g.geometry, coal.BVHModelBase):
            finger.update(np.asarray(g.geometry.vertices(), dtype=float).tobytes())
            finger.update(str(g.geometry.num_tris).encode())
        else:
            finger.update(g.geometry.saveToString().encode())
    memo = finger.hexdigest()
    if memo in _MEMO:
        return _MEMO[memo]
    parts = [geometry_bytes(objs[a]), geometry_bytes(objs[b]), *common]

    def build() -> list[NDArray[np.float64]]:
        t = pair_table(robot, kin, a, b, joints, levels=levels, margin=margin)
        if t is None:
            return [np.zeros(0), np.zeros(0), np.zeros(0)]
        return [t.values, t.rho, np.array([*t.columns, t.evaluations], dtype=float)]

    def table_of(arrays: list[NDArray[np.float64]]) -> PairTable | None:
        values, rho, meta = arrays
        if values.size == 0:
            return None
        return PairTable(geometries=(a, b), columns=tuple(int(c) for c in meta[:-1]),
                         rho=rho, size=int(values.shape[0]), values=values,
                         evaluations=int(meta[-1]), margin=margin)  # fmt: skip

    def check(arrays: list[NDArray[np.float64]]) -> str | None:
        values, _, meta = arrays
        if values.size == 0:
            return never_problem(robot, a, b, [int(kin.q_index[j]) for j in joints], margin)
        if values.ndim != len(joints) or len(meta) != len(joints) + 1:
            return f"a table of shape {values.shape} for {len(joints)} joints"
        return table_problem(robot, table_of(arrays))

    _MEMO[memo] = table_of(cached_arrays(_CACHE, parts, build, check=check))
    return _MEMO[memo]


def table_problem(robot: Robot, table: PairTable) -> str | None:
    """Spot check of a table read from a cache: None when it passes, else what is wrong.

    Its values must be finite and in [0, π·sqrt(m)] (no torus distance is larger). At seeded
    angles where Coal finds the meshes in contact it must read <= 0, which a table shifted up
    fails; at a few seeded angles where it reads positive, seeded points nearer than its value
    must keep the meshes apart, which a table scaled up fails. Either failure is proof that
    the file is not this pair's table.
    """
    v = table.values
    m = len(table.columns)
    if not np.all(np.isfinite(v)) or v.min() < 0.0 or v.max() > np.pi * np.sqrt(m) + 1e-9:
        return f"values in [{v.min():.6g}, {v.max():.6g}] rad, not in [0, π·sqrt({m})]"
    rng = np.random.default_rng(_CHECK_SEED)
    distance = _PairDistance(robot, *table.geometries)
    q = np.zeros(robot.dim)
    cols = list(table.columns)
    contacts = positives = 0
    for _ in range(_CHECK_TRIES):
        if contacts >= _CHECK_CONFIGURATIONS and positives >= _CHECK_CONFIGURATIONS:
            break
        theta = rng.random(m) * _TWO_PI
        r = float(table.clearance(theta[None])[0])
        q[cols] = theta
        distance.place(q)
        if not distance.apart(table.margin):
            contacts += 1
            if r > 0.0:
                return f"the meshes touch at angles {theta.tolist()}, where it reads {r:.6g} rad"
            continue
        if r <= 0.0 or positives >= _CHECK_CONFIGURATIONS:
            continue
        positives += 1
        for _ in range(_CHECK_POINTS):
            u = rng.normal(size=m)
            q[cols] = theta + u / np.linalg.norm(u) * r * rng.random()
            distance.place(q)
            if not distance.apart(table.margin):
                return f"the meshes touch {r:.6g} rad or nearer to angles {theta.tolist()}"
    return None


def never_problem(robot: Robot, a: int, b: int, columns: Sequence[int],
                  margin: float = 0.0) -> str | None:  # fmt: skip
    """Spot check of a cached "never in contact" (an empty table): None when the meshes are
    apart at ``_NEVER_ANGLES`` seeded angles, else where they touch."""
    rng = np.random.default_rng(_CHECK_SEED)
    distance = _PairDistance(robot, a, b)
    q = np.zeros(robot.dim)
    for _ in range(_NEVER_ANGLES):
        q[list(columns)] = rng.random(len(columns)) * _TWO_PI
        distance.place(q)
        if not distance.apart(margin):
            return f"cached as never in contact, the meshes touch at angles {q[list(columns)]}"
    return None


def pack_tables(tables: Sequence[PairTable], offset: int) -> NDArray[np.float64]:
    """The packed rows and values of ``tables`` (module docstring), to be placed at ``offset``
    of the packed data (the rows' value offsets are absolute)."""
    rows = np.zeros((len(tables), TABLE_ROW))
    at = offset + TABLE_ROW * len(tables)
    for i, t in enumerate(tables):
        rows[i] = [t.columns[0], t.columns[1] if len(t.columns) > 1 else -1, t.size, t.step,
                   at, 0.0]  # fmt: skip
        at += t.values.size
    return np.concatenate([rows.reshape(-1), *(t.values.reshape(-1) for t in tables)])


@numba.njit(inline="always")
def _one_table(q, data, e):  # pragma: no cover - compiled
    """The clearance of table row ``e`` at q (module docstring)."""
    c1, c2 = int(data[e]), int(data[e + 1])
    n = int(data[e + 2])
    h = data[e + 3]
    v = int(data[e + 4])
    t1 = q[c1] - _TWO_PI * np.floor(q[c1] / _TWO_PI)
    u1 = t1 / h
    i1 = min(int(u1), n - 1)
    f1 = t1 - i1 * h
    best = -np.inf
    if c2 < 0:
        for k in range(2):
            g = data[v + (i1 + k) % n] - abs(f1 - k * h)
            if g > best:
                best = g
        return best - _LOOKUP_SLACK
    t2 = q[c2] - _TWO_PI * np.floor(q[c2] / _TWO_PI)
    u2 = t2 / h
    i2 = min(int(u2), n - 1)
    f2 = t2 - i2 * h
    for k1 in range(2):
        r1 = v + ((i1 + k1) % n) * n
        d1 = f1 - k1 * h
        for k2 in range(2):
            d2 = f2 - k2 * h
            g = data[r1 + (i2 + k2) % n] - np.sqrt(d1 * d1 + d2 * d2)
            if g > best:
                best = g
    return best - _LOOKUP_SLACK


@numba.njit(cache=True)
def _lookups(q, data):  # pragma: no cover - compiled
    """``_one_table`` of the table at data[0] at each row of q (k, n): a cached entry point,
    where a call from Python of the inlined lookup compiled it anew in every process (0.6 s of
    a UR5's 1.3 s cached load, in the cache's spot check)."""
    out = np.empty(q.shape[0])
    for i in range(q.shape[0]):
        out[i] = _one_table(q[i], data, 0)
    return out


@numba.njit(inline="always")
def table_clearance(q, data, first, count, best):  # pragma: no cover - compiled
    """min(best, the clearance of the ``count`` table rows from ``first``) at q [rad]."""
    for i in range(count):
        g = _one_table(q, data, first + TABLE_ROW * i)
        if g < best:
            best = g
    return best

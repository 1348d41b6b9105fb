"""Exact task-space distances of a robot among static obstacles and itself, with Coal.

``ExactDistance(robot, scene)`` is the one exact distance of wosmanip: planners, ``verify``, the
validity check of start and goal and the benchmarks all go through it. For a configuration q it
measures every (robot geometry, obstacle) pair and every allowed self-collision pair (the robot's
``collision_model.collisionPairs``: for a named arm the pairs its SRDF leaves enabled, minus a
scene's allowed collisions) with Coal's signed distance [m] (negative when penetrating). Pairs of
primitives with a closed-form Coal routine are exact to rounding; pairs that go through GJK/EPA
(meshes, boxes) are exact up to Coal's GJK tolerance (1e-6 m by default). Coal measures a mesh
(BVH) as a triangle soup, not a solid, so an obstacle entirely inside a mesh link reads as a
positive distance.

A subset of the pairs can be measured instead: ``geometries`` (the robot geometries measured
against the obstacles), ``obstacles`` (which of the scene's obstacles) and ``self_pairs`` (which
robot geometry pairs). ``SphereCoverDomain`` measures the parts of the robot that never move, and
its exact reference distance, that way: every exact Coal distance of wosmanip is this one loop.

Two questions are answered:

- ``task_distance(q)``: the smallest signed distance over all pairs [m], with the closest pair
  (``closest``);
- ``clearance(q)``: a certified lower bound on the C-space distance to collision [rad],
  min over pairs of d_p(q) / K_p (or the larger local radius below). K_g = ‖r_g‖₂ bounds the
  speed of geometry g per unit joint speed (``geometry_lipschitz_radii``); a self pair (a, b) moves apart no faster than
  K_ab = sqrt(Σ_{j moves a only} r_aj² + Σ_{j moves b only} r_bj²), since a joint that moves both
  moves them rigidly together. So no pair closes its distance before ‖Δq‖ reaches d_p / K_p.

For an obstacle pair the clearance also takes a configuration-dependent bound, often the
larger one (on the 126 starts and goals of the 63 valid shared MBM problems, a median 1.37x and
at most 1.64x the radius of d_p / K_p). K_g bounds the speed of g's points
over every configuration; at q itself a point p of g moves at most ‖ρ(p)‖ per unit joint speed,
ρ_j(p) being its distance from revolute joint j's axis (1 for a prismatic joint). ρ_j(p) is
unchanged by j and the joints above it (they move p and the axis together), and the joints
below j change it at most at sqrt(Σ_{i below j} r_gi²) =: L_gj. So along any unit-speed joint
path from q, ‖ρ(t)‖ <= K_g(q) + M_g t with M_g = ‖L_g‖ and K_g(q) = ‖ρ_g(q)‖, ρ_gj(q) = min(r_gj,
distance from j's axis to g's bounding-sphere centre + its radius); g's points move at most
K_g(q) t + M_g t²/2 by time t, and the pair stays clear for ‖Δq‖ < R, the root of
K_g(q) R + M_g R²/2 = d_p. Since R(q') >= R(q) - ‖q' - q‖ (solve the same quadratic at q' with
the bounds moved by ‖q' - q‖), the radius stays a 1-Lipschitz lower bound, like d_p / K_p.

Both skip pairs that cannot lower the minimum: a geometry inside its bounding sphere B(c_g, ρ_g)
is at least sd_o(c_g) - ρ_g from a convex obstacle o (sd_o exact, ``wosmanip.scene.sdf``; an
obstacle without a packer is bounded by its AABB box), and two bounding spheres bound a self
pair by |c_a - c_b| - ρ_a - ρ_b; pairs are measured in increasing order of that bound
until it exceeds the best value found. A mesh is first measured by its convex hull (GJK on a
convex shape is ~100x faster than a BVH query): the hull contains the mesh, so a positive hull
distance is a lower bound on the mesh's, which skips the mesh whenever that bound cannot lower
the minimum. The skips are exact: the result is the same minimum as measuring every pair, up
to rounding (a hull and its mesh measured at one hull point can differ in the last bits, so a
pair tied with the minimum to ~1e-16 m may be the one skipped). For ``clearance`` a positive
hull distance is also used in place of the mesh's, which keeps the result a certified lower
bound up to Coal's GJK tolerance (and is equal to it whenever the closest mesh point is a hull
point, the common case for convex obstacles).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import coal
import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InvalidInputError
from ..scene.scene import Scene
from ..scene.sdf import cloud_block, obstacle_rows
from ._exact_kernels import geometry_centres, geometry_speeds, local_clearances, pair_gaps
from .cloud_distance import CloudDistance
from .model import Robot

__all__ = [
    "COLLISION_TOLERANCE",
    "Closest",
    "ExactDistance",
    "Witness",
    "closest_pair",
    "closest_self_pair",
    "task_distance",
    "task_distances",
]

#: Task-space clearance below which a configuration counts as in collision, [m]: Coal's GJK
#: tolerance on mesh pairs, below which its distances cannot tell contact from clearance.
COLLISION_TOLERANCE = 1e-6

#: Convex hulls of the robot's meshes are kept per robot (``Robot.derived("mesh_hulls")``:
#: {geometry index: hull or None}): qhull on the xArm7's meshes takes ~80 ms, most of a build.


@dataclass(frozen=True)
class Closest:
    """The pair that decides a distance query.

    Attributes:
        distance: its signed task-space distance [m] (+inf with no pair).
        clearance: the pair's distance over its Lipschitz constant [rad] (its share of the C-space
            clearance; +inf with no pair).
        first: robot geometry name ("" with no pair).
        second: obstacle name, or the other robot geometry of a self pair.
        self_pair: whether ``second`` is a robot geometry.
    """

    distance: float
    clearance: float
    first: str
    second: str
    self_pair: bool


@dataclass(frozen=True)
class Witness:
    """A measured pair with its closest points, at one configuration.

    Attributes:
        distance: signed distance [m].
        first: robot geometry index.
        second: obstacle index, or the other robot geometry's index for a self pair.
        self_pair: whether ``second`` is a robot geometry.
        point_first: (3,) closest point on the first member, world frame [m].
        point_second: (3,) closest point on the second member, world frame [m].
    """

    distance: float
    first: int
    second: int
    self_pair: bool
    point_first: NDArray[np.float64]
    point_second: NDArray[np.float64]


@dataclass
class _QueryState:
    """What ``ExactDistance`` knows at one configuration (``ExactDistance._state``).

    Attributes:
        q: (n,) the configuration [rad].
        placements: (n_geoms, 4, 4) world placement of each robot geometry (homogeneous).
        transforms: the same as Coal transforms, made on first use (None until then).
        gap: (n_pairs,) lower bound of each pair's distance [m].
        centres: (n_geoms, 3) world centres of the geometries' bounding spheres [m] (for the
            gaps and the speed bounds).
        speed: (n_geoms,) K_g(q), the speed bound of each geometry at q [m/rad] (module
            docstring), or None when not needed.
        distances: measured pairs, (pair, hull) -> distance [m] (None: no hull to measure).
        points: (pair, hull) -> the measured closest points ((3,), (3,)) in the world [m].
    """

    q: NDArray[np.float64]
    placements: NDArray[np.float64]
    transforms: list
    gap: NDArray[np.float64]
    centres: NDArray[np.float64]
    speed: NDArray[np.float64] | None = None
    distances: dict = field(default_factory=dict)
    points: dict = field(default_factory=dict)

    def transform(self, i: int) -> coal.Transform3s:
        tf = self.transforms[i]
        if tf is None:
            m = self.placements[i]
            tf = self.transforms[i] = coal.Transform3s(m[:3, :3], m[:3, 3])
        return tf


class ExactDistance:
    """Exact Coal distances of one robot in one scene, built once, queried many times.

    Not thread-safe (it reuses the robot's cached Pinocchio data and one Coal result).

    Attributes:
        robot: the robot.
        scene: the obstacles.
        self_collision: whether self pairs are measured.
        geometries: indices of the robot geometries measured against the obstacles.
        obstacles: indices of the scene's obstacles measured.
        self_pairs: the (a, b) robot geometry index pairs measured.
        pair_lipschitz: (n_pairs,) K_p of every measured pair [m/rad], obstacle pairs first.
    """

    def __init__(
        self,
        robot: Robot,
        scene: Scene,
        *,
        self_collision: bool = True,
        geometries: Sequence[int] | None = None,
        obstacles: Sequence[int] | None = None,
        self_pairs: Sequence[tuple[int, int]] | None = None,
    ) -> None:
        """Build the pair table.

        Args:
            robot: the robot.
            scene: the obstacles.
            self_collision: measure self pairs; False measures none (then ``self_pairs`` must
                be left out or empty).
            geometries: indices into ``robot.collision_model.geometryObjects`` measured against
                the obstacles; None: all.
            obstacles: indices into ``scene.obstacles`` measured; None: all.
            self_pairs: (a, b) geometry index pairs measured, a != b; None: the robot's
                allowed pairs (``collision_model.collisionPairs``), with ``self_collision``.

        Raises:
            InvalidInputError: an index out of range, a pair of one geometry with itself, or
                ``self_pairs`` given with ``self_collision=False``.
        """
        from .lipschitz import geometry_hull, geometry_lipschitz_radii

        self.robot = robot
        self.scene = scene
        self.self_collision = bool(self_collision)
        objects = list(robot.collision_model.geometryObjects)
        n_geoms, n_obs = len(objects), len(scene.obstacles)
        self.geometries = _indices(geometries, n_geoms, "geometries")
        self.obstacles = _indices(obstacles, n_obs, "obstacles")
        if self_pairs is None:
            allowed = robot.collision_model.collisionPairs if self.self_collision else []
            self_pairs = [(int(p.first), int(p.second)) for p in allowed]
        elif len(self_pairs) and not self.self_collision:
            raise InvalidInputError(
                f"self_pairs {list(self_pairs)} given with self_collision=False: leave out one "
                "of the two",
                name="self_pairs",
                value=self_pairs,
            )
        self.self_pairs = _pairs(self_pairs, n_geoms)
        self._geoms = [g.geometry for g in objects]
        used = set(self.geometries) | {i for pair in self.self_pairs for i in pair}
        hulls = robot.derived("mesh_hulls", dict)
        for i in used - hulls.keys():
            hulls[i] = _hull(self._geoms[i])
        self._hulls = [hulls.get(i) for i in range(n_geoms)]  # None: not a mesh, or not measured
        self._geom_names = [g.name for g in objects]
        # A point cloud has no Coal distance: ``CloudDistance`` measures its balls (its tree
        # built once per obstacle, ``cloud_block``), and its slot in the geometry list stays None.
        bounds = robot.derived("cloud_bounds", dict)  # per geometry, shared by every cloud
        self._clouds = {o: CloudDistance(cloud_block(ob), ob.point_radius, bounds)
                        for o, ob in enumerate(scene.obstacles) if ob.type == "points"}  # fmt: skip
        self._obstacles = [
            (None, ob.transform()) if o in self._clouds else (ob.geometry(), ob.transform())
            for o, ob in enumerate(scene.obstacles)
        ]
        measured = set(self.obstacles)
        self._obstacle_hulls = [
            _hull(g) if o in measured else None for o, (g, _) in enumerate(self._obstacles)
        ]
        self._obstacle_names = [o.name for o in scene.obstacles]
        self._request = coal.DistanceRequest()
        self._request.enable_signed_distance = True
        self._result = coal.DistanceResult()
        self._last: _QueryState | None = None

        # Bounding spheres: geometry g in its own frame (centre, radius), obstacles in the world.
        g_centre, g_radius = [], []
        for g in objects:
            verts, rho = geometry_hull(g)  # in the parent joint frame
            pl = g.placement
            local = (verts - np.asarray(pl.translation)) @ np.asarray(pl.rotation)
            c = 0.5 * (local.min(axis=0) + local.max(axis=0))
            g_centre.append(c)
            g_radius.append(float(np.max(np.linalg.norm(local - c, axis=1))) + rho)
        self._g_centre = np.array(g_centre).reshape(-1, 3)
        self._g_radius = np.array(g_radius)
        self._obstacle_rows = obstacle_rows(scene)

        radii = geometry_lipschitz_radii(robot)
        k_geom = np.linalg.norm(radii, axis=1)
        self._local_speed(robot, radii)
        moves = radii > 0
        # Pair table: (a, b, is_self); obstacle pairs index the obstacle (in the scene) as b.
        pairs = [(g, o, False) for g in self.geometries for o in self.obstacles]
        k_pairs = [k_geom[g] for g in self.geometries for _ in self.obstacles]
        for a, b in self.self_pairs:
            only_a, only_b = moves[a] & ~moves[b], moves[b] & ~moves[a]
            k = float(np.sqrt(np.sum(radii[a, only_a] ** 2) + np.sum(radii[b, only_b] ** 2)))
            pairs.append((a, b, True))
            k_pairs.append(k)
        self._pairs = np.array([(a, b) for a, b, _ in pairs], dtype=np.intp).reshape(-1, 2)
        self._is_self = np.array([s for _, _, s in pairs], dtype=bool)
        # The same table as Python ints and bools: the per-pair bookkeeping of a query reads it
        # for every pair it measures, and numpy's scalar indexing costs more than the lookup.
        self._pair_rows = [(int(a), int(b), bool(s)) for a, b, s in pairs]
        self._obstacle_pair = np.flatnonzero(~self._is_self)
        self._self_pair = np.flatnonzero(self._is_self)
        # Per cloud: its pairs and their geometries, whose gaps the tree tightens (``_gaps``).
        self._cloud_pairs = {
            o: (np.array([p for p, (g, b, s) in enumerate(pairs) if not s and b == o],
                         dtype=np.intp),
                np.array([g for g, b, s in pairs if not s and b == o], dtype=np.intp))
            for o in self._clouds
        }  # fmt: skip
        self.pair_lipschitz = np.array(k_pairs, dtype=float)
        # A pair that no joint moves has a constant distance: K = 0 (clearance ±inf).
        self._inv_k = np.where(
            self.pair_lipschitz > 0, 1.0 / np.maximum(self.pair_lipschitz, 1e-300), np.inf
        )

    @property
    def dim(self) -> int:
        return self.robot.dim

    @property
    def n_pairs(self) -> int:
        return len(self._pairs)

    # ------------------------------------------------------------------------------- queries
    def closest(self, q: ArrayLike, *, objective: str = "distance") -> Closest:
        """The deciding pair at one configuration.

        Args:
            q: (n,) planning joint values [rad].
            objective: "distance" (smallest task-space distance) or "clearance" (smallest
                distance over the pair's Lipschitz constant).
        """
        if objective not in ("distance", "clearance"):
            raise InvalidInputError(
                f"objective must be 'distance' or 'clearance', got {objective!r}",
                name="objective",
                value=objective,
            )
        arr = self._configuration(q)
        if not len(self._pairs):
            return Closest(np.inf, np.inf, "", "", False)
        clear = objective == "clearance"
        state = self._state(arr, speed=clear)
        gap = state.gap
        weight = self._inv_k if clear else np.ones(len(gap))
        key = np.where(gap > 0, gap * weight, -np.inf)  # a non-positive bound skips nothing
        if clear:
            key = np.maximum(key, self._local_clearance(state, gap))
        order = np.argsort(key, kind="stable")
        best_key, best = np.inf, -1
        best_d = np.inf

        def value(p: int, d: float) -> float:
            k = _weighted(d, weight[p])
            return max(k, self._pair_local(state, p, d)) if clear else k

        for p in order:
            if key[p] >= best_key:
                break
            d = self._pair_distance(state, int(p), hull=True)
            if d is not None and d > 0:
                if value(int(p), d) >= best_key:
                    continue  # the hull bound already rules the pair out
                if objective == "distance":
                    d = None  # the exact mesh distance decides
            if d is None or d <= 0:
                d = self._pair_distance(state, int(p), hull=False)
            k = value(int(p), d)
            if k < best_key:
                best_key, best, best_d = k, int(p), d
        if best < 0:
            return Closest(np.inf, np.inf, "", "", False)
        ia, ib = (int(i) for i in self._pairs[best])
        selfp = bool(self._is_self[best])
        clearance = best_key if clear else _weighted(best_d, self._inv_k[best])
        return Closest(
            distance=float(best_d),
            clearance=float(clearance),
            first=self._geom_names[ia],
            second=self._geom_names[ib] if selfp else self._obstacle_names[ib],
            self_pair=selfp,
        )

    def witnesses(self, q: ArrayLike, within: float, *, hull: bool = False) -> list[Witness]:
        """Every pair whose distance is at most ``within`` above the smallest, with its closest
        points (exact Coal).

        Args:
            q: (n,) planning joint values [rad].
            within: band above the smallest distance [m], >= 0.
            hull: measure a mesh by its convex hull where the hull is clear of the other member
                (its distance is then a lower bound, and its closest points are the hull's);
                False measures meshes as meshes. A hull query is cheaper (about 20 against
                56 µs a pair through this class, on a loaded machine), and its points are good
                enough to choose a direction (``escape``); they certify nothing.

        Returns:
            The pairs, closest first.
        """
        arr = self._configuration(q)
        if not len(self._pairs):
            return []
        state = self._state(arr)
        gap = state.gap
        order = np.argsort(gap, kind="stable")
        found: list[tuple[float, int, NDArray[np.float64], NDArray[np.float64]]] = []
        best = np.inf
        for p in order:
            if gap[p] > best + within:
                break
            p = int(p)
            d = self._pair_distance(state, p, hull=True) if hull else None
            use_hull = d is not None and d > 0
            if not use_hull:
                d = self._pair_distance(state, p)
            if d <= best + within:
                p1, p2 = state.points[(p, use_hull)]
                found.append((d, p, p1.copy(), p2.copy()))
                best = min(best, d)
        out = []
        for d, p, p1, p2 in sorted(found, key=lambda f: f[0]):
            if d > best + within:
                continue
            a, b = (int(i) for i in self._pairs[p])
            out.append(
                Witness(
                    distance=d,
                    first=a,
                    second=b,
                    self_pair=bool(self._is_self[p]),
                    point_first=p1,
                    point_second=p2,
                )
            )
        return out

    def task_distance(self, q: ArrayLike) -> float:
        """Smallest signed distance over all measured pairs [m] at q (n,); +inf with none."""
        return self.closest(q).distance

    def clearance(self, q: ArrayLike) -> float:
        """Certified C-space clearance [rad] at q (n,): min over pairs of d_p / K_p."""
        return self.closest(q, objective="clearance").clearance

    def task_distances(self, q: ArrayLike) -> NDArray[np.float64]:
        """``task_distance`` of each row of q (m, n) [m]."""
        return np.array([self.task_distance(row) for row in self._rows(q)], dtype=float)

    def clearances(self, q: ArrayLike) -> NDArray[np.float64]:
        """``clearance`` of each row of q (m, n) [rad]."""
        return np.array([self.clearance(row) for row in self._rows(q)], dtype=float)

    # ------------------------------------------------------------------------------ helpers
    def _state(self, q: NDArray[np.float64], *, speed: bool = False) -> _QueryState:
        """The per-configuration state of q: placements, pair bounds and the pairs measured.

        The last configuration's state is kept, so ``witnesses`` after ``clearance`` at the same
        q (each escape step asks both) measures no pair twice; Coal is deterministic, so a kept
        distance is the one a new call would return.
        """
        last = self._last
        if last is not None and np.array_equal(last.q, q):
            if speed and last.speed is None:
                self.robot.geometry_data(q)  # the joint frames, for the speeds
                last.speed = self._speeds(last.centres)
            return last
        gdata = self.robot.geometry_data(q)
        n = len(self._geoms)
        # One conversion per geometry: Pinocchio's placements as 4x4 arrays (new arrays: oMg[i]
        # is a view into the robot's cached data, which the next call overwrites), made into
        # Coal transforms when a pair first needs them (the same rotation and translation).
        homogeneous = np.array([gdata.oMg[i].homogeneous for i in range(n)]).reshape(n, 4, 4)
        centres = geometry_centres(homogeneous, self._g_centre)
        state = _QueryState(q.copy(), homogeneous, [None] * n, self._gaps(centres), centres)
        if speed:
            state.speed = self._speeds(centres)
        self._last = state
        return state

    def _local_speed(self, robot: Robot, radii: NDArray[np.float64]) -> None:
        """The constants of the configuration-dependent speed bound (module docstring): per
        geometry g, M_g = ‖(sqrt(Σ_{i distal to j} r_gi²))_j‖ over the revolute joints j moving
        g [m/rad²]; and each planning joint's kind and axis in its own frame."""
        from .lipschitz import joint_axes

        axes = joint_axes(robot)
        ids = self._joint_ids = robot.joint_ids  # a property that looks the ids up each time
        self._revolute = np.array([axes[j][0] == "revolute" for j in ids], dtype=bool)
        self._axis_local = np.array([axes[j][1] for j in ids], dtype=float).reshape(-1, 3)
        subtree = [set(robot.model.subtrees[j]) for j in ids]
        # distal[j, i]: planning joint i lies below planning joint j (i moves a geometry
        # relative to j's axis; j itself and the joints above it move both rigidly).
        distal = np.array([[i != j and ids[i] in subtree[j] for i in range(len(ids))]
                           for j in range(len(ids))], dtype=float).reshape(len(ids), len(ids))  # fmt: skip
        rel = np.sqrt((radii**2) @ distal.T)  # (n_geoms, n)
        rel[:, ~self._revolute] = 0.0  # a prismatic component is a constant 1
        rel[radii <= 0] = 0.0  # a joint that does not move g adds nothing
        self._geom_r = radii
        self._geom_growth = np.linalg.norm(rel, axis=1)
        # Where ρ_gj is measured: a revolute joint that moves g (elsewhere r_gj: 1 or 0).
        self._revolute_moves = self._revolute[None, :] & (radii > 0)

    def _speeds(self, centres: NDArray[np.float64]):
        """K_g(q) (n_geoms,) [m/rad]: ‖ρ_g(q)‖ with ρ_gj(q) = min(r_gj, distance from joint j's
        axis to g's bounding-sphere centre + its radius) for a revolute joint moving g, r_gj
        (1) for a prismatic one, 0 otherwise (module docstring; compiled,
        ``_exact_kernels.geometry_speeds``). The joint frames are read from the robot's data,
        which ``geometry_data(q)`` has just filled; ``centres`` (n_geoms, 3) are the bounding
        spheres' world centres at q (``_QueryState.centres``)."""
        oMi = self.robot._data.oMi
        frames = np.array([oMi[j].homogeneous for j in self._joint_ids]).reshape(-1, 4, 4)
        return geometry_speeds(centres, frames, self._axis_local, self._g_radius, self._geom_r,
                               self._revolute_moves)  # fmt: skip

    def _local_clearance(self, state: _QueryState, d: NDArray[np.float64]) -> NDArray[np.float64]:
        """``_pair_local`` of every pair for distances d (n_pairs,): a lower bound wherever d is
        (-inf for self pairs and d <= 0, which the global bound decides)."""
        return local_clearances(d, state.speed, self._geom_growth, self._pairs,
                                self._obstacle_pair)  # fmt: skip

    def _pair_local(self, state: _QueryState, p: int, d: float) -> float:
        """``_exact_kernels.local_radius`` of one pair, in Python scalar arithmetic (the same
        operations, so the same bits; a call into compiled code costs more than these few)."""
        g, _, is_self = self._pair_rows[p]
        if is_self or not d > 0:
            return -np.inf
        k0, growth = float(state.speed[g]), float(self._geom_growth[g])
        denominator = k0 + math.sqrt(k0 * k0 + 2.0 * growth * d)
        return 2.0 * d / denominator if denominator > 0 else np.inf

    def _weighted_clearance(self, state: _QueryState, p: int) -> float:
        """Pair p's clearance with the configuration-free K_p alone (for comparison)."""
        return _weighted(self._pair_distance(state, p), self._inv_k[p])

    def _gaps(self, centres: NDArray[np.float64]) -> NDArray[np.float64]:
        """Per pair, a lower bound on its distance [m]: the exact signed distance from the
        geometry's bounding-sphere centre (``centres``, (n_geoms, 3) in the world) to the
        obstacle minus the sphere's radius, or the gap between two bounding spheres (compiled,
        ``_exact_kernels.pair_gaps``)."""
        gap = pair_gaps(centres, self._g_radius, self._obstacle_rows, self._pairs,
                        self._obstacle_pair, self._self_pair)  # fmt: skip
        # A cloud's row is its bounding box; the nearest point to each centre is tighter.
        for o, (ps, gs) in self._cloud_pairs.items():
            if len(ps):
                cloud = self._clouds[o]
                near = cloud.nearest(centres[gs]) - cloud.radius - self._g_radius[gs]
                gap[ps] = np.maximum(gap[ps], near)
        return gap

    def _pair_distance(self, state: _QueryState, p: int, *, hull: bool = False) -> float | None:
        """Coal's distance of pair p [m] at the state's configuration; with ``hull``, of the
        convex hulls of its meshes (a lower bound when positive), or None when neither member
        is a mesh. The closest points go to ``state.points[(p, hull)]``."""
        key = (p, hull)
        if key in state.distances:
            return state.distances[key]
        a, b, is_self = self._pair_rows[p]
        tf_a = state.transform(a)
        geom_a = self._geoms[a]
        if not is_self and b in self._clouds:
            if hull:  # no hull of a cloud: measured exactly (``CloudDistance``)
                state.distances[key] = None
                return None
            self._result.clear()
            d, p1, p2 = self._clouds[b].distance(a, geom_a, tf_a, state.centres[a],
                                                 float(self._g_radius[a]), self._request,
                                                 self._result, hull=self._hulls[a])  # fmt: skip
            state.distances[key] = d
            state.points[key] = (p1, p2)
            return d
        if is_self:
            geom_b, tf_b = self._geoms[b], state.transform(b)
            hull_b = self._hulls[b]
        else:
            geom_b, tf_b = self._obstacles[b]
            hull_b = self._obstacle_hulls[b]
        if hull:
            if self._hulls[a] is None and hull_b is None:
                state.distances[key] = None
                return None
            geom_a = self._hulls[a] or geom_a
            geom_b = hull_b or geom_b
        res = self._result
        res.clear()
        d = float(coal.distance(geom_a, tf_a, geom_b, tf_b, self._request, res))
        state.distances[key] = d
        # Kept whether asked or not: ``witnesses`` after ``clearance`` at one configuration (an
        # escape step) then measures no pair twice; the copy costs ~2 µs against a Coal call.
        state.points[key] = (np.array(res.getNearestPoint1()), np.array(res.getNearestPoint2()))
        return d

    def _configuration(self, q: ArrayLike) -> NDArray[np.float64]:
        arr = np.asarray(q, dtype=float)
        if arr.shape != (self.robot.dim,):
            raise InvalidInputError(
                f"q must have shape ({self.robot.dim},), got {arr.shape}", name="q", value=q
            )
        if not np.all(np.isfinite(arr)):
            raise InvalidInputError(
                f"q must be finite, got {arr.tolist()} (NaN or inf)", name="q", value=q
            )
        return arr

    def _rows(self, q: ArrayLike) -> NDArray[np.float64]:
        arr = np.atleast_2d(np.asarray(q, dtype=float))
        if arr.ndim != 2 or arr.shape[1] != self.robot.dim:
            raise InvalidInputError(
                f"q must have shape (m, {self.robot.dim}), got {np.shape(q)}", name="q", value=q
            )
        return arr


def _indices(values: Sequence[int] | None, n: int, name: str) -> tuple[int, ...]:
    """``values`` as a tuple of indices in [0, n); None is every index."""
    if values is None:
        return tuple(range(n))
    out = tuple(int(v) for v in values)
    bad = [v for v in out if not 0 <= v < n]
    if bad:
        raise InvalidInputError(
            f"{name} must be indices in [0, {n}), got {bad}", name=name, value=values
        )
    return out


def _pairs(values: Sequence[tuple[int, int]], n: int) -> tuple[tuple[int, int], ...]:
    """Self pairs as (a, b) index tuples, each in [0, n) with a != b."""
    out = tuple((int(a), int(b)) for a, b in values)
    bad = [(a, b) for a, b in out if not (0 <= a < n and 0 <= b < n) or a == b]
    if bad:
        raise InvalidInputError(
            f"self_pairs must be pairs of two different geometry indices in [0, {n}), got {bad}",
            name="self_pairs",
            value=values,
        )
    return out


def _weighted(d: float, weight: float) -> float:
    """d·weight, where an infinite weight (a pair no joint moves) maps d to ±inf by its sign."""
    if np.isfinite(weight):
        return d * weight
    return np.inf if d > 0 else -np.inf


def _hull(geometry) -> coal.ConvexBase | None:
    """The convex hull of a mesh (BVH) geometry, None for any other shape.

    qhull (``buildConvexHull``), on a copy so that the robot's and the scene's geometry keep
    their state. Not ``buildConvexRepresentation``: that keeps the mesh's own triangles as the
    faces of a "convex" shape, whose support search (along their edges) stops at a local extreme
    on a non-convex mesh; GJK then measures a smaller shape and over-estimates the distance (by
    up to 0.16 m between the xArm7's links, 0.2 µm on the nearly convex Panda's), which breaks
    the lower bound that the skips and ``clearance`` rest on.
    """
    if not isinstance(geometry, coal.BVHModelBase):
        return None
    copy = geometry.clone()
    copy.buildConvexHull(False, "Qt")
    return copy.convex


def task_distance(robot: Robot, scene: Scene, q: ArrayLike) -> float:
    """Task-space distance d_τ(q) between the robot and the obstacles (no self pairs).

    Args:
        robot: the robot.
        scene: the obstacles.
        q: (n,) planning joint values [rad].

    Returns:
        The smallest signed Coal distance over all (link geometry, obstacle) pairs [m]; +inf for an
        empty scene.
    """
    return ExactDistance(robot, scene, self_collision=False).task_distance(q)


def closest_pair(robot: Robot, scene: Scene, q: ArrayLike) -> tuple[float, str, str]:
    """The closest (robot geometry, obstacle) pair at q (no self pairs).

    Args:
        robot: the robot.
        scene: the obstacles.
        q: (n,) planning joint values [rad].

    Returns:
        (signed distance [m], robot geometry name, obstacle name); names are "" for an empty scene.
    """
    c = ExactDistance(robot, scene, self_collision=False).closest(q)
    return c.distance, c.first, c.second


def task_distances(robot: Robot, scene: Scene, q: ArrayLike) -> NDArray[np.float64]:
    """Batched ``task_distance``: q (m, n) [rad] -> (m,) [m] (no self pairs)."""
    return ExactDistance(robot, scene, self_collision=False).task_distances(q)


def closest_self_pair(robot: Robot, q: ArrayLike) -> tuple[float, str, str]:
    """The closest allowed self-collision pair at q, by exact Coal distance.

    The pairs are ``robot.collision_model.collisionPairs``: for a named arm, the non-adjacent pairs
    its SRDF leaves enabled.

    Args:
        robot: the robot.
        q: (n,) planning joint values [rad].

    Returns:
        (signed distance [m], geometry name, geometry name); (inf, "", "") without pairs.
    """
    c = ExactDistance(robot, Scene(obstacles=())).closest(q)
    return c.distance, c.first, c.second

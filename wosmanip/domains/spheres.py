"""Fast conservative C-space clearance of a 7-DoF arm from sphere covers of its links.

``SphereCoverDomain(robot, scene)`` covers every collision geometry of the robot by balls
(``wosmanip.robot.spheres``: their union holds the geometry, or its surface for meshes) and
measures, for a configuration q:

- the task distance d_τ(q) [m]: min over cover balls s and obstacles O of sd_O(c_s(q)) - r_s,
  and over the allowed self-collision pairs (SRDF-filtered pairs of ``collision_model``) of
  |c_s - c_t| - r_s - r_t. sd_O is the exact signed distance of the obstacle's primitive, each a
  convex set (1-Lipschitz sd): sphere, box, capsule, cylinder (exact), half-space n·x <= d,
  two-sided plane, and, for any other shape (meshes, convex polytopes, ...), the box of its local
  AABB, which contains it, so its distance never exceeds the shape's; a point cloud (the union
  of balls of radius point_radius around its points) exactly, min_p |x - p| - point_radius,
  through its k-d tree (``wosmanip.scene.cloud_tree``). Each ball contains the part
  of the geometry it covers, so d_τ never exceeds Coal's distance (``exact_task_distance``) while
  both are positive, and is <= 0 whenever Coal finds contact.
- the clearance [rad], a lower bound on the C-space distance to collision, from per-ball
  Lipschitz constants:

      clearance(q) = min( min_{s, O} (sd_O(c_s) - r_s) / K_s,  min_{(s,t)} d_st / K_st ).

  Why it is safe: c_s moves with the joints on its body's path; column j of its Jacobian is
  u_j × (c_s - o_j) (revolute; norm = distance from j's axis) or u_j (prismatic), so
  ‖∂c_s/∂q‖₂ <= ‖J‖_F <= K_s = sqrt(Σ_j ρ_{j,s}²), ρ_{j,s} bounding the distance from j's axis
  to c_s over every configuration (``wosmanip.robot.kinematics.axis_distance_bounds``, the sum
  of link offsets from j out to the centre, tightened). d_s(q) = min_O sd_O(c_s(q)) - r_s is then
  K_s-Lipschitz in q, so for ‖q' - q‖ < d_s(q)/K_s ball s is still clear of every obstacle; if
  every ball is clear, so is the geometry it covers. Only the centre moves the distance: the
  radius is a constant, so K_s carries no radius term.
  For a pair (s, t): d_st = |c_s - c_t| - r_s - r_t is invariant under a rigid motion of both,
  so in the frame of the last joint L moving both (their lowest common ancestor) it depends only
  on the joints of the two branches below L: the symmetric difference of their joint sets. In
  L's frame the columns of ∂(c_s - c_t)/∂q are those of c_s for joints only on s's branch and
  minus those of c_t for joints only on t's branch (frame-independent norms ρ_{j,s}, ρ_{j,t}),
  so d_st is K_st-Lipschitz with K_st = sqrt(Σ_{j only above s} ρ_{j,s}² + Σ_{j only above t}
  ρ_{j,t}²); a joint moving both moves them rigidly together.
  A pair of a world-fixed ball s and a ball t whose first revolute joint r turns about an axis
  line (o, u) that stays put (r is the root of t's chain, or only slides along r's axis
  lie above it) also has a bound that r does not move:
  with z = u·(c - o) and ρ = |c - o - z u| (height along the axis and distance from it),
  d_rev = |(ρ_s, z_s) - (ρ_t, z_t)| - r_s - r_t <= d_st (the circle that a turn of r sweeps
  c_s through is at least that far from c_t). A turn of r leaves (ρ_t, z_t) as it is,
  and the map c -> (ρ, z) is 1-Lipschitz, so d_rev is K_rev-Lipschitz with K_rev =
  sqrt(Σ_{j above t, j not r} ρ_{j,t}²), and the pair's clearance is at least
  max(d_st / K_st, d_rev / K_rev). Near a round base (a UR5's, whose upper arm passes 15 mm
  from it) the root's term is most of K_st, and the second bound is the larger.
  A ball fixed to the world (K_s = 0) and a pair with no joint between them never change: their
  distances are computed once, with Coal on the exact geometry, and enter as a constant (+inf
  when positive, else the non-positive distance: in collision everywhere).
- with ``pair_tables``, the self pairs that one or two revolute joints move are measured by
  clearance tables instead of balls (``wosmanip.domains.pair_tables``): a lower bound on the
  C-space distance to the pair's contact, tabulated once from Coal on the robot's meshes. The
  clearance is the minimum of the tables' values and of the terms above; the task distance
  and the global-K clearance measure the balls' terms alone.
- ``global_lipschitz_clearance``: min_s d_s / K with the robot's global K
  (``wosmanip.robot.fk_lipschitz_constant``), for comparison.

The compiled path (``compiled``, the engine's fast path) evaluates one configuration with one
numba function: the packed FK (``wosmanip.robot.kinematics.fk_into``, inlined), the world ball
centres, then for each obstacle and each group of balls a bound from the group's enclosing ball
(sd(C_g) - R_g <= d_s for every ball of the group, and 1/K_s >= min_s 1/K_s) skips the group
whenever it cannot lower the running minimum; likewise for self pairs. The skips are exact: the
result is the same minimum. A NaN in q returns NaN. Against a point cloud each ball's tree
search is cut off at the distance that could still lower its group's minimum (a ball beyond it
is not measured): the same minimum, with less searching.

Packed data (one float64 array, ``SphereCoverDomain.pack``; integers stored as floats)::

    header (16):  [0] n (dof)           [1] offset of the packed kinematics
                  [2] n_groups          [3] offset of the group rows
                  [4] n_balls           [5] offset of the ball rows
                  [6] n_obstacles       [7] offset of the obstacle rows
                  [8] n_pairs           [9] offset of the pair rows
                  [10] constant term (value of the parts that never move) [11] margin [m]
                  [12] 4 (layout version)  [13] offset of the memo in a walk's point (n)
                  [14] memo floats, the move slot included
                  [15] offset of the pair tables (0: none)
    kinematics:   ``PackedKinematics.pack()`` (its own layout)
    group (9):    [body (-1 world), first ball, n balls, C (3) in the body frame, R, min weight,
                   1 if checked against obstacles else 0]
    ball (5):     [c (3) in the body frame, r, weight]   (weight 1/K_s, or 1 for task distance)
    obstacle (17): [kind, p (3), R (9, row-major: world <- local), a, b, c, inflation]
                   kind 0 sphere (a = radius), 1 box (a, b, c half sides), 2 capsule (a radius,
                   b half-length, axis local z), 3 cylinder (same), 4 half-space (n = (a, b, c)
                   unit, offset p[0]: sd = n·x - p[0]), 5 plane (two-sided |n·x - p[0]|),
                   6 axis-aligned box, 7 point cloud (a = point radius, b = offset of its
                   block from the row's start); the inflation is subtracted from sd (Coal's
                   swept-sphere radius).
    blocks:       the k-d tree blocks of the point-cloud rows (``scene.cloud_tree``), right
                  after the obstacle rows (none without point clouds: the layout is unchanged)
    pair (5):     [group a, group b, min weight, offset of the weights, offset of the revolved
                   block (0: none)]
    weights:      per pair, n_a × n_b row-major weights 1/K_st (or 1), then for a revolved
                  pair (clearance only) its block: [o (3), u (3), 0 if group a is the fixed
                  one else 1, (ρ, z) of each fixed ball, n_a × n_b weights 1/K_rev]
    tables:       (clearance only, with ``pair_tables``) [count, then the rows and values of
                  ``wosmanip.domains.pair_tables.pack_tables``]

The walks' memo. A walk asks the distance at every step, from a point at most the last radius
away, and near the boundary most terms are far above the minimum. The memo is the walk's own,
so it travels with the walk's point, not in the shared data: the walk engine calls ``fn`` with
x = [q (n), memo (``CompiledDistance.memo`` floats)], the memo being [D, row of the last
minimum, one row per (obstacle, group) then per pair, move], and writes into the move slot
how far the walk moved since the last call [rad] (+inf: fresh, record the memo). Every term
(an obstacle and a group, or a self pair) is a minimum of 1-Lipschitz functions of q, so a
lower bound of it at the last call, minus the move, holds now; a term whose bound cannot lower
the running minimum is skipped without its enclosing-ball bound. The skipped terms are exactly
those that cannot change the result: the same minimum, the same bits as a fresh call
(``test_the_memo_gives_the_fresh_distance``). Every other caller (batches, the tree) passes q
alone, so nothing reads or writes a memo, and the data is only read: no walk copies it (a
point cloud's k-d tree makes it megabytes).
"""
# numba-stamp: domains/base.py=4cdefd327b8a domains/pair_tables.py=c640fb4b0a18 robot/kinematics.py=041e10d9d248 scene/cloud_tree.py=3b7bac92b3a6 scene/sdf.py=b841ca01af2a

from __future__ import annotations

import warnings
from collections.abc import Sequence
from dataclasses import dataclass

import numba
import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from .._validate import positive, positive_int
from ..errors import InvalidInputError, WosmanipWarning
from ..robot.attached import own_geometry_count
from ..robot.cover_cache import cached_arrays
from ..robot.distance import ExactDistance
from ..robot.kinematics import (
    FRAME_SIZE,
    REVOLUTE,
    PackedKinematics,
    axis_distance_bounds,
    fk_into,
    pack_kinematics,  # fmt: skip
)
from ..robot.lipschitz import fk_lipschitz_constant
from ..robot.model import Robot
from ..robot.spheres import SphereCover, robot_sphere_cover
from ..scene.cloud_tree import cloud_bounds, cloud_search, cloud_stack
from ..scene.scene import Scene
from ..scene.sdf import (
    _OBSTACLE,
    OBSTACLE_PACKERS,
    POINTS,
    _sd_bound,
    _sd_primitive,
    obstacle_rows,
    obstacle_signed_distance,
    pack_obstacles,
)
from .base import CompiledDistance, batched, distance_function
from .pair_tables import PairTable, cached_pair_table, pack_tables, table_clearance, table_joints

__all__ = ["OBSTACLE_PACKERS", "SphereCoverDomain", "coal_self_distance", "coal_self_distances",
           "obstacle_rows", "obstacle_signed_distance"]  # fmt: skip

_HEADER = 16
_GROUP = 9
_BALL = 5
_PAIR = 5


#: Smallest Lipschitz constant used (a ball centred on its only joint's axis does not move).
_K_FLOOR = 1e-9


# ------------------------------------------------------------------------------ compiled kernel
@numba.njit(inline="always")
def _place_balls(data, g, og, ob, buf, sw, done):  # pragma: no cover - compiled
    """World centres of group g's balls into buf[sw + 3 s], once (done[g] flags it)."""
    if done[g] != 0.0:
        return
    done[g] = 1.0
    b = og + _GROUP * g
    body = int(data[b])
    first, count = int(data[b + 1]), int(data[b + 2])
    if body < 0:
        for s in range(first, first + count):
            e = ob + _BALL * s
            buf[sw + 3 * s] = data[e]
            buf[sw + 3 * s + 1] = data[e + 1]
            buf[sw + 3 * s + 2] = data[e + 2]
        return
    f = FRAME_SIZE * body
    r0, r1, r2 = buf[f], buf[f + 1], buf[f + 2]
    r3, r4, r5 = buf[f + 3], buf[f + 4], buf[f + 5]
    r6, r7, r8 = buf[f + 6], buf[f + 7], buf[f + 8]
    tx, ty, tz = buf[f + 9], buf[f + 10], buf[f + 11]
    for s in range(first, first + count):
        e = ob + _BALL * s
        x, y, z = data[e], data[e + 1], data[e + 2]
        buf[sw + 3 * s] = tx + r0 * x + r1 * y + r2 * z
        buf[sw + 3 * s + 1] = ty + r3 * x + r4 * y + r5 * z
        buf[sw + 3 * s + 2] = tz + r6 * x + r7 * y + r8 * z


@numba.njit(inline="always")
def _group_obstacle(data, g, e, og, ob, buf, sw, margin, best):  # pragma: no cover - compiled
    """Min over group g's balls of (sd - r - margin) * weight for obstacle row e (for a point
    cloud, a lower bound of it that is that minimum whenever it is below ``best``)."""
    b = og + _GROUP * g
    first, count = int(data[b + 1]), int(data[b + 2])
    own = np.inf
    if int(data[e]) == POINTS:
        return _group_cloud(data, g, e, og, ob, buf, sw, margin, best)
    for s in range(first, first + count):
        k = ob + _BALL * s
        d = _sd_primitive(data, e, buf[sw + 3 * s], buf[sw + 3 * s + 1], buf[sw + 3 * s + 2])
        v = (d - data[k + 3] - margin) * data[k + 4]
        if v < own:
            own = v
    return own


#: Relative and absolute slack of the cut-off of a cloud search [m]: a ball is dropped only when
#: its distance is clearly (beyond rounding) too large to lower the group's minimum.
_CUT_REL, _CUT_ABS = 1e-9, 1e-12


@numba.njit
def _group_cloud(data, g, e, og, ob, buf, sw, margin, best):  # pragma: no cover - compiled
    """``_group_obstacle`` for a point-cloud row: the balls' tree searches are cut off at the
    distance that could still lower the limit min(own, best, an upper bound of the term).

    The upper bound: each ball's value is at most its grid upper bound (``cloud_bounds``), so
    the term's minimum is below the least of those, and the ball that holds it is always
    measured; a ball whose grid lower bound cannot go below the limit is not searched.
    Returns min(the group's minimum, best) when that minimum is not below ``best``, else the
    minimum itself: a lower bound of the term either way (a ball left out is at least the
    cut-off away), and the same minimum of the kernel (a term that cannot go below the running
    minimum does not change it), hence the same bits as measuring every ball.
    """
    b = og + _GROUP * g
    first, count = int(data[b + 1]), int(data[b + 2])
    c = e + int(data[e + 14])
    rp = data[e + 13]
    lows = np.empty(count)
    upper = np.inf
    for i in range(count):
        s = first + i
        k = ob + _BALL * s
        lo, hi = cloud_bounds(data, c, buf[sw + 3 * s], buf[sw + 3 * s + 1], buf[sw + 3 * s + 2])
        w = data[k + 4]
        lows[i] = (lo - rp - data[k + 3] - margin) * w
        up = (hi - rp - data[k + 3] - margin) * w
        if up < upper:
            upper = up
    # Above the term's minimum, by more than the rounding of the weighted values.
    upper = upper + abs(upper) * _CUT_REL + _CUT_ABS
    stack = cloud_stack(data, c)
    own = np.inf
    for i in range(count):
        s = first + i
        k = ob + _BALL * s
        w = data[k + 4]
        limit = min(own, best, upper)
        if lows[i] >= limit or w <= 0.0:
            continue  # cannot go below the limit
        cut = (limit / w + data[k + 3] + margin + rp) * (1.0 + _CUT_REL) + _CUT_ABS
        if cut <= 0.0:
            continue  # no distance is negative: this ball cannot lower the limit
        raw = cloud_search(data, c, buf[sw + 3 * s], buf[sw + 3 * s + 1], buf[sw + 3 * s + 2],
                           cut, stack)  # fmt: skip
        if raw == np.inf:
            continue
        v = (raw - rp - data[k + 3] - margin) * w
        if v < own:
            own = v
    return min(own, best)


@numba.njit(inline="always")
def _pair(data, e, og, ob, buf, sw, gw, margin, best):  # pragma: no cover - compiled
    """(min(best, weighted ball-ball distances of the self pair row e), a lower bound on the
    pair's own minimum).

    A ball of group a whose bound against group b's enclosing ball cannot lower ``best`` is
    skipped; its bound enters the pair's own lower bound instead of its distances.
    """
    ga, gb = int(data[e]), int(data[e + 1])
    ba, bb = og + _GROUP * ga, og + _GROUP * gb
    fa, na = int(data[ba + 1]), int(data[ba + 2])
    fb, nb2 = int(data[bb + 1]), int(data[bb + 2])
    w = int(data[e + 3])
    wmin = data[e + 2]
    rev = int(data[e + 4])
    fixed_b = rev > 0 and data[rev + 6] != 0.0
    wrev = rev + 7 + 2 * (nb2 if fixed_b else na)
    cbx, cby, cbz = buf[gw + 3 * gb], buf[gw + 3 * gb + 1], buf[gw + 3 * gb + 2]
    rb = data[bb + 6]
    own = np.inf
    for i in range(na):
        sa = fa + i
        ax, ay, az = buf[sw + 3 * sa], buf[sw + 3 * sa + 1], buf[sw + 3 * sa + 2]
        ra = data[ob + _BALL * sa + 3] + margin
        dx, dy, dz = ax - cbx, ay - cby, az - cbz
        bound = np.sqrt(dx * dx + dy * dy + dz * dz) - ra - rb
        if bound > 0.0 and bound * wmin >= best:
            own = min(own, bound * wmin)
            continue
        rho_a, z_a = 0.0, 0.0
        if rev > 0:
            if fixed_b:
                rho_a, z_a = _revolved(data, rev, ax, ay, az)
            else:
                rho_a, z_a = data[rev + 7 + 2 * i], data[rev + 8 + 2 * i]
        for j in range(nb2):
            sb = fb + j
            bx, by, bz = buf[sw + 3 * sb], buf[sw + 3 * sb + 1], buf[sw + 3 * sb + 2]
            dx, dy, dz = ax - bx, ay - by, az - bz
            rb_s = data[ob + _BALL * sb + 3]
            d = np.sqrt(dx * dx + dy * dy + dz * dz) - ra - rb_s
            v = d * data[w + i * nb2 + j]
            if rev > 0:
                if fixed_b:
                    rho_b, z_b = data[rev + 7 + 2 * j], data[rev + 8 + 2 * j]
                else:
                    rho_b, z_b = _revolved(data, rev, bx, by, bz)
                dr, dz2 = rho_a - rho_b, z_a - z_b
                v = max(v, (np.sqrt(dr * dr + dz2 * dz2) - ra - rb_s) * data[wrev + i * nb2 + j])
            if v < own:
                own = v
            if v < best:
                best = v
    return best, own


@numba.njit(inline="always")
def _revolved(data, rev, x, y, z):  # pragma: no cover - compiled
    """(ρ, z): distance of (x, y, z) from the axis of the revolved block at data[rev], and its
    height along it (module docstring)."""
    px, py, pz = x - data[rev], y - data[rev + 1], z - data[rev + 2]
    h = px * data[rev + 3] + py * data[rev + 4] + pz * data[rev + 5]
    rx, ry, rz = px - h * data[rev + 3], py - h * data[rev + 4], pz - h * data[rev + 5]
    return np.sqrt(rx * rx + ry * ry + rz * rz), h


#: Slack of the memo's decay per call, relative and absolute [rad]: it covers the rounding of
#: the distances and of the running sum, so that a skip the memo makes holds in floating point.
_MEMO_REL, _MEMO_ABS = 1e-9, 1e-12


@numba.njit(inline="always")
def _group_bound(data, e, g, og, buf, gw, margin):  # pragma: no cover - compiled
    """sd(C_g) - R_g - margin: group g's enclosing ball against obstacle row e; no ball of
    the group is nearer (sd is 1-Lipschitz)."""
    b = og + _GROUP * g
    return _sd_bound(data, e, buf[gw + 3 * g], buf[gw + 3 * g + 1], buf[gw + 3 * g + 2]) \
        - data[b + 6] - margin  # fmt: skip


@numba.njit(inline="always")
def _pair_bound(data, e, og, buf, gw, margin):  # pragma: no cover - compiled
    """|C_a - C_b| - R_a - R_b - margin for the self pair row e: no ball pair is nearer."""
    ga, gb = int(data[e]), int(data[e + 1])
    dx = buf[gw + 3 * ga] - buf[gw + 3 * gb]
    dy = buf[gw + 3 * ga + 1] - buf[gw + 3 * gb + 1]
    dz = buf[gw + 3 * ga + 2] - buf[gw + 3 * gb + 2]
    return np.sqrt(dx * dx + dy * dy + dz * dz) - data[og + _GROUP * ga + 6] - data[
        og + _GROUP * gb + 6] - margin  # fmt: skip


@numba.njit(inline="always")
def _replay(
    data, memo, moved, best, margin, buf, done, ng, og, ob, no, oo, npair, op, sw, gw
):  # pragma: no cover - compiled
    """The distance from the memo of the last call, the point having moved at most ``moved``.

    Each memo row r holds a lower bound of its term (an obstacle and a group, or a self pair)
    at the last call plus the running sum D of the moves before it. Every term is 1-Lipschitz
    in q (weight 1/K_s, K_s bounding the speed of the ball's centre), so at the new point it is
    at least row - D, D now including this move. A term whose bound cannot lower the running
    minimum is skipped, as the enclosing-ball bounds skip it in a fresh call: the minimum is
    the same. The term that gave the last minimum goes first.
    """
    total = memo[0] + moved * (1.0 + _MEMO_REL) + _MEMO_ABS
    memo[0] = total
    lb = memo[2 : 2 + no * ng + npair]
    first = int(memo[1])
    arg = first
    nterms = no * ng + npair
    for k in range(-1, nterms):
        i = first if k < 0 else k
        if i < 0 or (k >= 0 and i == first):
            continue
        row = lb[i]
        if row - total >= best:
            continue
        if i < no * ng:
            g = i % ng
            e = oo + _OBSTACLE * (i // ng)
            bound = _group_bound(data, e, g, og, buf, gw, margin)
            key = bound * data[og + _GROUP * g + 7]
            if bound > 0.0 and key >= best:
                lb[i] = max(row, key + total)
                continue
            _place_balls(data, g, og, ob, buf, sw, done)
            own = _group_obstacle(data, g, e, og, ob, buf, sw, margin, best)
            lb[i] = own + total
            if own < best:
                best, arg = own, i
        else:
            p = i - no * ng
            e = op + _PAIR * p
            bound = _pair_bound(data, e, og, buf, gw, margin)
            key = bound * data[e + 2]
            if bound > 0.0 and key >= best:
                lb[i] = max(row, key + total)
                continue
            _place_balls(data, int(data[e]), og, ob, buf, sw, done)
            _place_balls(data, int(data[e + 1]), og, ob, buf, sw, done)
            new, own = _pair(data, e, og, ob, buf, sw, gw, margin, best)
            lb[i] = own + total
            if new < best:
                best, arg = new, i
    memo[1] = arg
    return best


@distance_function
def _sphere_cover_distance(q, data):  # pragma: no cover - compiled
    n = int(data[0])
    acc = 0.0
    for i in range(n):
        acc += q[i]
    if acc != acc:
        return np.nan
    ok = int(data[1])
    ng, og = int(data[2]), int(data[3])
    nb, ob = int(data[4]), int(data[5])
    no, oo = int(data[6]), int(data[7])
    npair, op = int(data[8]), int(data[9])
    best = data[10]
    margin = data[11]
    # The pair tables first: a few lookups, and a lower start lets more terms be skipped.
    ot = int(data[15])
    if ot > 0:
        best = table_clearance(q, data, ot + 1, int(data[ot]), best)
    # The memo (module docstring): a walk's, after its point; a plain q has none.
    mo, nm = int(data[13]), int(data[14])
    memo = q[mo : mo + nm]
    moved = memo[nm - 1] if mo > 0 and q.shape[0] >= mo + nm else -1.0
    record = moved == np.inf
    replay = moved >= 0.0 and not record
    nj = int(data[ok])
    # Scratch: frames | ball centres | group centres | group placed flags | obstacle bounds
    sw = FRAME_SIZE * nj
    gw = sw + 3 * nb
    buf = np.empty(gw + 3 * ng + ng + no * ng + npair)
    done = buf[gw + 3 * ng : gw + 4 * ng]
    bounds = buf[gw + 4 * ng : gw + 4 * ng + no * ng]
    pbounds = buf[gw + 4 * ng + no * ng :]
    fk_into(q, data, ok, buf)
    for g in range(ng):
        done[g] = 0.0
        b = og + _GROUP * g
        body = int(data[b])
        x, y, z = data[b + 3], data[b + 4], data[b + 5]
        if body < 0:
            buf[gw + 3 * g], buf[gw + 3 * g + 1], buf[gw + 3 * g + 2] = x, y, z
            continue
        f = FRAME_SIZE * body
        buf[gw + 3 * g] = buf[f + 9] + buf[f] * x + buf[f + 1] * y + buf[f + 2] * z
        buf[gw + 3 * g + 1] = buf[f + 10] + buf[f + 3] * x + buf[f + 4] * y + buf[f + 5] * z
        buf[gw + 3 * g + 2] = buf[f + 11] + buf[f + 6] * x + buf[f + 7] * y + buf[f + 8] * z
    if replay:
        return _replay(data, memo, moved, best, margin, buf, done, ng, og, ob, no, oo, npair, op,
                       sw, gw)  # fmt: skip
    lb = memo[2 : 2 + no * ng + npair] if record else bounds  # memo rows (record)
    # Pass 1: a bound per (obstacle, group) and per self pair, from the groups' enclosing balls.
    # The most promising of each kind is evaluated first, so that the running minimum is near its
    # final value before the others are tested against it.
    seed, seed_key = -1, np.inf
    for o in range(no):
        e = oo + _OBSTACLE * o
        for g in range(ng):
            b = og + _GROUP * g
            if data[b + 8] == 0.0:
                bounds[o * ng + g] = np.inf
                continue
            bound = _group_bound(data, e, g, og, buf, gw, margin)
            bounds[o * ng + g] = bound
            key = bound * data[b + 7]
            if key < seed_key:
                seed, seed_key = o * ng + g, key
    pseed, pseed_key = -1, np.inf
    for p in range(npair):
        e = op + _PAIR * p
        bound = _pair_bound(data, e, og, buf, gw, margin)
        pbounds[p] = bound
        key = bound * data[e + 2]
        if key < pseed_key:
            pseed, pseed_key = p, key
    arg = -1  # the memo row that gave the minimum (record)
    if record:
        for i in range(no * ng):
            b = og + _GROUP * (i % ng)
            lb[i] = np.inf if bounds[i] == np.inf else (
                bounds[i] * data[b + 7] if bounds[i] > 0.0 else -np.inf)  # fmt: skip
        for p in range(npair):
            lb[no * ng + p] = pbounds[p] * data[op + _PAIR * p + 2] if pbounds[p] > 0.0 else -np.inf
    if seed >= 0:
        g = seed % ng
        _place_balls(data, g, og, ob, buf, sw, done)
        own = _group_obstacle(data, g, oo + _OBSTACLE * (seed // ng), og, ob, buf, sw, margin,
                              best)  # fmt: skip
        if record:
            lb[seed] = own
            if own < best:
                arg = seed
        best = min(best, own)
    if pseed >= 0 and not (pseed_key > 0.0 and pseed_key >= best):
        e = op + _PAIR * pseed
        _place_balls(data, int(data[e]), og, ob, buf, sw, done)
        _place_balls(data, int(data[e + 1]), og, ob, buf, sw, done)
        new, own = _pair(data, e, og, ob, buf, sw, gw, margin, best)
        if record:
            lb[no * ng + pseed] = own
            if new < best:
                arg = no * ng + pseed
        best = new
    # Pass 2: the rest, skipping what cannot lower the minimum.
    for o in range(no):
        e = oo + _OBSTACLE * o
        for g in range(ng):
            i = o * ng + g
            bound = bounds[i]
            if i == seed or bound == np.inf:
                continue
            if bound > 0.0 and bound * data[og + _GROUP * g + 7] >= best:
                continue
            _place_balls(data, g, og, ob, buf, sw, done)
            own = _group_obstacle(data, g, e, og, ob, buf, sw, margin, best)
            if record:
                lb[i] = own
                if own < best:
                    arg = i
            best = min(best, own)
    for p in range(npair):
        bound = pbounds[p]
        e = op + _PAIR * p
        # The seed pair was evaluated above, or skipped there by a bound that still holds (the
        # running minimum only decreases).
        if p == pseed or (bound > 0.0 and bound * data[e + 2] >= best):
            continue
        _place_balls(data, int(data[e]), og, ob, buf, sw, done)
        _place_balls(data, int(data[e + 1]), og, ob, buf, sw, done)
        new, own = _pair(data, e, og, ob, buf, sw, gw, margin, best)
        if record:
            lb[no * ng + p] = own
            if new < best:
                arg = no * ng + p
        best = new
    if record:
        memo[0] = 0.0
        memo[1] = arg
    return best


# ------------------------------------------------------------------------- exact (Coal) checks
def _allowed_pairs(robot: Robot) -> list[tuple[int, int]]:
    return [(int(p.first), int(p.second)) for p in robot.collision_model.collisionPairs]


def _configurations(robot: Robot, q: ArrayLike, name: str = "q") -> NDArray[np.float64]:
    arr = np.asarray(q, dtype=float)
    if arr.ndim == 1:
        arr = arr[None]
    if arr.ndim != 2 or arr.shape[1] != robot.dim:
        raise InvalidInputError(f"{name} must have shape (m, {robot.dim}) for robot "
                                f"{robot.name!r}, got {np.shape(q)}", name=name,
                                value=q)  # fmt: skip
    if not np.all(np.isfinite(arr)):
        raise InvalidInputError(f"{name} must be finite", name=name, value=q)
    return np.ascontiguousarray(arr)


def coal_self_distances(robot: Robot, q: ArrayLike,
                        pairs: Sequence[tuple[int, int]] | None = None) -> NDArray[np.float64]:  # fmt: skip
    """Exact self distance with Coal: min over geometry pairs of their signed distance [m].

    Args:
        robot: the robot.
        q: (m, n) planning configurations.
        pairs: geometry index pairs; default the robot's collision pairs (the non-adjacent pairs
            its SRDF, the registry's or a generated one, leaves enabled).

    Returns:
        (m,) distances [m]; +inf where there are no pairs.
    """
    arr = _configurations(robot, q)
    # Self pairs only, through the one exact routine (its bounding-sphere culling skips far pairs).
    exact = ExactDistance(robot, Scene(obstacles=()),
                          self_pairs=_allowed_pairs(robot) if pairs is None else pairs)  # fmt: skip
    return exact.task_distances(arr)


def coal_self_distance(robot: Robot, q: ArrayLike,
                       pairs: Sequence[tuple[int, int]] | None = None) -> float:  # fmt: skip
    """``coal_self_distances`` at one configuration q (n,)."""
    arr = np.asarray(q, dtype=float)
    if arr.shape != (robot.dim,):
        raise InvalidInputError(f"q must have shape ({robot.dim},), got {arr.shape}", name="q",
                                value=q)  # fmt: skip
    return float(coal_self_distances(robot, arr[None], pairs)[0])


# ------------------------------------------------------------------------------------- domain
@dataclass(frozen=True)
class BallGroup:
    """Balls moving together and sharing their self-collision partners.

    Attributes:
        body: packed joint index whose frame they are fixed in (-1: the world).
        geometries: indices of the covered geometry objects.
        centres: (k, 3) ball centres in the body frame [m].
        radii: (k,) radii [m].
        lipschitz: (k,) K_s [m/rad] (0 for the world).
        rho: (k, nj) ρ_{j,s} per packed joint.
        moving: whether the balls move (body >= 0); only moving groups are checked against
            obstacles.
    """

    body: int
    geometries: tuple[int, ...]
    centres: NDArray[np.float64]
    radii: NDArray[np.float64]
    lipschitz: NDArray[np.float64]
    rho: NDArray[np.float64]
    moving: bool


def _split(centres: NDArray[np.float64], size: int) -> list[NDArray[np.intp]]:
    """Index sets of at most ``size`` balls, by recursive median cuts along principal axes."""
    out, todo = [], [np.arange(len(centres))]
    while todo:
        idx = todo.pop()
        if len(idx) <= size:
            out.append(idx)
            continue
        pts = centres[idx] - centres[idx].mean(axis=0)
        axis = np.linalg.svd(pts, full_matrices=False)[2][0]
        order = idx[np.argsort(pts @ axis)]
        half = len(order) // 2
        todo += [order[:half], order[half:]]
    return sorted(out, key=lambda i: int(i.min()))


#: Names the per-ball bounds in the user cache; bump it when ``axis_distance_bounds`` changes.
_AXIS_BOUNDS_CACHE = "axis-bounds-v1"


def _axis_bounds(kin: PackedKinematics, bodies_centres) -> list[NDArray[np.float64]]:
    """ρ (k, nj) of ``axis_distance_bounds`` for each (body, centres (k, 3)), through the disk
    cache: they depend only on the packed kinematics and the centres, and cost a few tenths of
    a second per domain, a share of a plan command's start-up."""
    fields = (kin.parents, kin.kinds, kin.axes, kin.rotations, kin.translations, kin.lower,
              kin.upper)  # fmt: skip
    parts = [np.ascontiguousarray(f).tobytes() for f in fields]
    for b, c in bodies_centres:
        parts += [str(int(b)).encode(), np.ascontiguousarray(c, dtype=float).tobytes()]

    def build() -> list[NDArray[np.float64]]:
        return [np.array([axis_distance_bounds(kin, b, x) for x in c]) for b, c in bodies_centres]

    return cached_arrays(_AXIS_BOUNDS_CACHE, parts, build,
                         check=lambda rho: axis_bounds_problem(kin, bodies_centres, rho))  # fmt: skip


def _robot_axis_bounds(robot: Robot, kin: PackedKinematics, bodies_centres):
    """``_axis_bounds``, once per robot and ball groups: a robot planned in many scenes reads
    (and spot-checks) the disk cache once, not once per domain."""
    key = ("axis_bounds", *((int(b), np.ascontiguousarray(c, dtype=float).tobytes())
                            for b, c in bodies_centres))  # fmt: skip
    return robot.derived(key, lambda: _axis_bounds(kin, bodies_centres))


#: Spot check of cached axis-distance bounds: random configurations, balls re-derived, seed.
_CHECK_CONFIGURATIONS = 4
_CHECK_FRESH = 4
_CHECK_SEED = 20261


def _joint_frames(kin: PackedKinematics, q: NDArray[np.float64]):
    """World rotations (nj, 3, 3) and origins (nj, 3) of the packed joints at q (plain numpy,
    from the packed tree's fields: the spot check must not trust the compiled FK either)."""
    nj = kin.n_joints
    rot, org = np.zeros((nj, 3, 3)), np.zeros((nj, 3))
    for i in range(nj):
        theta = float(q[kin.q_index[i]])
        u = kin.axes[i]
        local_t = np.array(kin.translations[i], dtype=float)
        if kin.kinds[i] == 0:  # revolute: R_fix Rot(u, θ)
            k = np.array([[0.0, -u[2], u[1]], [u[2], 0.0, -u[0]], [-u[1], u[0], 0.0]])
            local_r = kin.rotations[i] @ (np.eye(3) + np.sin(theta) * k
                                          + (1.0 - np.cos(theta)) * (k @ k))  # fmt: skip
        else:  # prismatic: a travel along R_fix u
            local_r = np.array(kin.rotations[i], dtype=float)
            local_t = local_t + theta * (kin.rotations[i] @ u)
        p = int(kin.parents[i])
        if p < 0:
            rot[i], org[i] = local_r, local_t
        else:
            rot[i], org[i] = rot[p] @ local_r, org[p] + rot[p] @ local_t
    return rot, org


def axis_bounds_problem(kin: PackedKinematics, bodies_centres,
                        rho: Sequence[NDArray[np.float64]]) -> str | None:  # fmt: skip
    """Spot check of axis-distance bounds read from a cache (``_axis_bounds``): None when they
    pass, else what is wrong, in one line.

    Each ρ_{j,s} bounds the distance from joint j's axis to ball centre s over every
    configuration (1 for a prismatic joint), so at ``_CHECK_CONFIGURATIONS`` seeded random
    configurations (revolute joints over [-π, π], prismatic ones within their limits) every
    cached ρ must be at least the measured distance; and at ``_CHECK_FRESH`` seeded balls the
    cached row must be at least a fresh ``axis_distance_bounds``. A bound below either is proof
    that the file is not the derivation of these inputs (scaled, edited or foreign).
    """
    if len(rho) != len(bodies_centres):
        return f"{len(rho)} bound arrays for {len(bodies_centres)} ball groups"
    nj = kin.n_joints
    for (_, c), r in zip(bodies_centres, rho, strict=True):
        if np.shape(r) != (len(c), nj) or not np.all(np.isfinite(r)) or np.any(r < 0):
            return f"bounds of shape {np.shape(r)} for {len(c)} balls and {nj} joints, or not " \
                   "finite and >= 0"  # fmt: skip
    rng = np.random.default_rng(_CHECK_SEED)
    lo = np.where(kin.kinds == 0, -np.pi, kin.lower)
    hi = np.where(kin.kinds == 0, np.pi, kin.upper)
    dim = int(np.max(kin.q_index)) + 1 if nj else 0
    for _ in range(_CHECK_CONFIGURATIONS):
        q = np.zeros(dim)
        q[kin.q_index] = lo + rng.random(nj) * (hi - lo)
        rot, org = _joint_frames(kin, q)
        for (b, c), r in zip(bodies_centres, rho, strict=True):
            if b < 0:
                continue
            pts = np.asarray(c, dtype=float) @ rot[b].T + org[b]
            for j in kin.ancestors(b):
                if kin.kinds[j] == 0:
                    axis = rot[j] @ kin.axes[j]
                    need = np.linalg.norm(np.cross(pts - org[j], axis), axis=1)
                else:
                    need = np.ones(len(pts))
                bad = np.flatnonzero(r[:, j] < need * (1.0 - 1e-9) - 1e-12)
                if len(bad):
                    s = int(bad[0])
                    return (f"joint {j}, ball {s} of body {b}: cached bound {r[s, j]:.6g} below "
                            f"the measured axis distance {need[s]:.6g}")  # fmt: skip
    groups = [g for g, (_, c) in enumerate(bodies_centres) if len(c)]
    for _ in range(min(_CHECK_FRESH, sum(len(bodies_centres[g][1]) for g in groups))):
        g = groups[int(rng.integers(len(groups)))]
        b, c = bodies_centres[g]
        s = int(rng.integers(len(c)))
        fresh = axis_distance_bounds(kin, b, c[s])
        if np.any(rho[g][s] < fresh):
            j = int(np.argmax(fresh - rho[g][s]))
            return (f"joint {j}, ball {s} of body {b}: cached bound {rho[g][s][j]:.6g} below "
                    f"the fresh {fresh[j]:.6g}")  # fmt: skip
    return None


def _enclosing(centres: NDArray[np.float64], radii: NDArray[np.float64]):
    """A ball holding all the balls (centre of the bounding box, largest reach)."""
    c = 0.5 * (centres.min(axis=0) + centres.max(axis=0))
    for it in range(64):  # Bădoiu-Clarkson steps on the reach
        reach = np.linalg.norm(centres - c, axis=1) + radii
        far = int(np.argmax(reach))
        d = centres[far] - c
        nd = float(np.linalg.norm(d))
        if nd > 0:
            c = c + d / nd * (reach[far] - reach.min()) / (2.0 * (it + 2))
    r = float(np.max(np.linalg.norm(centres - c, axis=1) + radii))
    return c, r * (1.0 + 1e-12) + 1e-12


class SphereCoverDomain:
    """Certified clearance [rad] of a robot among static obstacles, from sphere covers.

    Joint limits are not part of it: give the engine ``robot.joint_box()`` as its box. The
    clearance holds at every configuration, inside the joint limits or not: the revolute bounds
    ρ_{j,s} are over all angles (a prismatic joint's travel is taken from its limits).

    Attributes:
        robot, scene: the robot and the obstacles.
        margin: required clearance [m]: every distance is reduced by it.
        self_collision: whether the allowed self pairs are checked.
        kinematics: the packed FK of the planning joints.
        covers: the ball cover of each covered geometry (``wosmanip.robot.spheres``).
        groups: the ball groups (body, partners) in packed order.
        pairs: (group a, group b) self pairs checked.
        geometry_pairs: the geometry pairs of the self check (exact and fast).
        table_pairs: the geometry pairs measured by clearance tables, not balls (or by
            nothing: no angle brings them into contact); empty without ``pair_tables``.
        pair_tables: the tables of those that can touch (``wosmanip.domains.pair_tables``).
        constant_distance: exact distance of the parts that never move (world-fixed geometry vs
            obstacles, pairs with no joint between them) minus the margin [m]; +inf if none.
        global_lipschitz: the robot's global K [m/rad].
        compiled: the clearance as a ``CompiledDistance`` (one configuration per call).
    """

    def __init__(self, robot: Robot, scene: Scene, *, self_collision: bool = True,
                 margin: float = 0.0, max_spheres: int = 128, tolerance: float = 0.0,
                 covers: Sequence[SphereCover] | None = None, group_size: int = 32,
                 cover_spacing: float | None = None, pair_tables: bool = False) -> None:  # fmt: skip
        """Build the domain.

        Args:
            robot: the robot (its ``collision_model.collisionPairs`` are the self pairs
                checked: ``load_robot`` applies the registry's SRDF or a generated one).
            scene: the obstacles.
            self_collision: also bound the self distance over the allowed pairs.
            margin: clearance required [m] (>= 0).
            max_spheres: balls for the moving geometry, in all (``robot_sphere_cover``); the
                world-fixed geometry of self pairs (the base) gets max_spheres // 4 more.
            tolerance: stop refining the covers once every excess is at most this [m].
            covers: precomputed covers (e.g. from another domain's ``covers``) of at least the
                geometries needed; they must belong to this robot.
            group_size: most balls per group (the unit the kernel skips with one bound): balls
                of one body sharing their self partners are split along principal axes.
            cover_spacing: largest spacing of the mesh covers' candidate centres [m]
                (``robot_sphere_cover``'s ``spacing``); None: the default covers.
            pair_tables: measure the self pairs that one or two revolute joints move by their
                clearance tables (``wosmanip.domains.pair_tables``), not by balls: built from
                Coal once per robot and margin (seconds to a minute a pair) and cached on disk
                (the UR5's, at margin 0, ship).
        """
        self.robot = robot
        self.scene = scene
        self.margin = positive(margin, "margin", allow_zero=True)
        self.self_collision = bool(self_collision)
        # What ``with_spheres`` builds a finer copy from (covers given explicitly: None).
        self._options = None if covers is not None else {
            "max_spheres": max_spheres, "tolerance": tolerance, "group_size": group_size,
            "cover_spacing": cover_spacing, "pair_tables": pair_tables}  # fmt: skip
        self._finer: dict[int, SphereCoverDomain] = {}
        kin = pack_kinematics(robot.model, robot.joint_ids, robot.q_neutral)
        self.kinematics: PackedKinematics = kin
        objs = robot.collision_model.geometryObjects
        body_pl = [kin.attach(int(g.parentJoint), g.placement) for g in objs]
        body = [b for b, _ in body_pl]
        pairs = _allowed_pairs(robot) if self.self_collision else []
        # Only srdf=False leaves a robot without pairs that it needs: by default load_robot
        # applies the registry's SRDF or generates one (an all-adjacent arm has no pairs).
        if self.self_collision and not pairs and robot.self_collision_source == "none":
            warnings.warn(f"robot {robot.name!r} was loaded with srdf=False: self collision is "
                          "not checked (load it with the default srdf=None, or an SRDF path)",
                          WosmanipWarning, stacklevel=2)  # fmt: skip
        self.geometry_pairs = tuple(pairs)
        self._moving = [i for i in range(len(objs)) if body[i] >= 0]

        def relative_joints(a: int, b: int) -> set[int]:
            return set(kin.ancestors(body[a])) ^ set(kin.ancestors(body[b]))

        rigid = [p for p in pairs if not relative_joints(*p)]
        live = [p for p in pairs if relative_joints(*p)]
        # Pairs that one or two revolute joints move leave the balls for their tables; a pair
        # that no angle brings into contact needs neither. A held object's pairs stay on balls:
        # its table would be built inside a plan's budget (seconds to a minute a pair).
        tables, tabled = [], set()
        if pair_tables:
            own = own_geometry_count(robot)
            for a, b in live:
                joints = table_joints(kin, body[a], body[b])
                if joints is not None and a < own and b < own:
                    tabled.add((a, b))
                    table = cached_pair_table(robot, kin, a, b, joints, margin=self.margin)
                    if table is not None:
                        tables.append(table)
        self.pair_tables: tuple[PairTable, ...] = tuple(tables)
        self.table_pairs = tuple(p for p in live if p in tabled)
        live = [p for p in live if p not in tabled]
        self._ball_pairs = tuple(p for p in pairs if p not in tabled)
        self._live_pairs = tuple(live)
        moving = [i for i in range(len(objs)) if body[i] >= 0]
        needed = sorted(set(moving) | {i for p in live for i in p})
        if covers is None:
            key = (positive_int(max_spheres, "max_spheres"),
                   positive(tolerance, "tolerance", allow_zero=True), tuple(needed),
                   cover_spacing)  # fmt: skip
            cached = robot.derived("sphere_covers", dict)
            if key not in cached:
                # The budget is for the moving geometry; world-fixed geometry in self pairs (the
                # base) gets a quarter of it on top.
                fixed = [i for i in needed if body[i] < 0]
                # Held objects are covered apart, with a quarter of the budget on top: the
                # robot's own covers stay those it has without them (and their disk cache).
                own = own_geometry_count(robot)
                held = [i for i in moving if i >= own]
                cached[key] = robot_sphere_cover(robot, max_spheres=key[0], tolerance=key[1],
                                                 geometries=[i for i in moving if i < own],
                                                 spacing=cover_spacing)  # fmt: skip
                if held:
                    cached[key] += robot_sphere_cover(robot, tolerance=key[1],
                                                      max_spheres=max(len(held), key[0] // 4),
                                                      geometries=held, spacing=cover_spacing)  # fmt: skip
                if fixed:
                    cached[key] += robot_sphere_cover(robot, tolerance=key[1],
                                                      max_spheres=max(len(fixed), key[0] // 4),
                                                      geometries=fixed, spacing=cover_spacing)  # fmt: skip
            covers = cached[key]
        by_geom = {c.geometry_index: c for c in covers}
        missing = [objs[i].name for i in needed if i not in by_geom]
        if missing:
            raise InvalidInputError(f"covers lack the geometries {missing}", name="covers",
                                    value=missing)  # fmt: skip
        wrong = [c.name for i, c in by_geom.items()
                 if not 0 <= i < len(objs) or objs[i].name != c.name]  # fmt: skip
        if wrong:
            raise InvalidInputError(f"covers {wrong} are not of robot {robot.name!r}'s geometry",
                                    name="covers", value=wrong)  # fmt: skip
        self.covers = tuple(by_geom[i] for i in needed)

        # Constant part: world-fixed geometry vs obstacles, rigid pairs (exact, once).
        const = float("inf")
        static = [i for i in range(len(objs)) if body[i] < 0]
        if (static and len(scene)) or rigid:
            q0 = robot.q_neutral[robot.q_index]  # any configuration: none of these parts moves
            const = ExactDistance(robot, scene, geometries=static,
                                  self_pairs=rigid).task_distance(q0)  # fmt: skip
        self.constant_distance = const - self.margin

        # Groups: same body and same set of self partners.
        partners = {i: frozenset(b if a == i else a for a, b in live if i in (a, b))
                    for i in needed}  # fmt: skip
        keys: dict[tuple[int, frozenset], list[int]] = {}
        for i in needed:
            keys.setdefault((body[i], partners[i]), []).append(i)
        groups: list[BallGroup] = []
        chunks_of: dict[int, list[int]] = {}
        balls = []  # (body, members, centres, radii) per group key, in packed order
        for (b, _), members in sorted(keys.items(), key=lambda kv: (kv[0][0], kv[1][0])):
            cs, rs = [], []
            for i in members:
                cov = by_geom[i]
                pl = kin.frame_of_joint[cov.joint_id]
                rot, trans = np.asarray(pl.rotation), np.asarray(pl.translation)
                cs.append(cov.centres @ rot.T + trans)
                rs.append(cov.radii)
            balls.append((b, members, np.vstack(cs), np.concatenate(rs)))
        for (b, members, centres, radii), rho in zip(
            balls, _robot_axis_bounds(robot, kin, [(b, c) for b, _, c, _ in balls]), strict=True
        ):
            lip = np.linalg.norm(rho, axis=1)
            chunk_ids = []
            for idx in _split(centres, positive_int(group_size, "group_size")):
                chunk_ids.append(len(groups))
                groups.append(BallGroup(body=b, geometries=tuple(members), centres=centres[idx],
                                        radii=radii[idx], lipschitz=lip[idx], rho=rho[idx],
                                        moving=b >= 0))  # fmt: skip
            for i in members:
                chunks_of[i] = chunk_ids
        self.groups = tuple(groups)
        self.pairs = tuple(sorted({(min(ga, gb), max(ga, gb)) for a, b in live
                                   for ga in chunks_of[a] for gb in chunks_of[b]}))  # fmt: skip
        self.global_lipschitz = float(fk_lipschitz_constant(robot))
        # Point clouds are exact rows whose k-d tree blocks follow the rows (``pack_obstacles``).
        self._obstacles, self._obstacle_blocks = pack_obstacles(scene)
        self._enclosing_balls = tuple(  # per pack; the same groups recur in every scene
            robot.derived(("enclosing", g.centres.tobytes(), g.radii.tobytes()),
                          lambda g=g: _enclosing(g.centres, g.radii))
            for g in groups
        )  # fmt: skip
        self._pair_k: dict[int, NDArray[np.float64]] = {}
        # The planners read the clearance only; the task-distance and global-K packs are made
        # when first asked for (``_packed``): packing is most of a domain's build.
        self._data = {"clearance": self.pack("clearance")}
        self.compiled = CompiledDistance(_sphere_cover_distance, self._data["clearance"],
                                         memo=int(self._data["clearance"][14]))  # fmt: skip
        self._other: dict[str, CompiledDistance] = {}

    def with_spheres(self, max_spheres: int) -> SphereCoverDomain:
        """The same domain (robot, scene, self pairs, margin) on a cover of ``max_spheres``
        balls; this one when that is its own count or its covers were given explicitly. Built
        once per domain and count (a prepared planner's domain builds it for its first plan)."""
        n = positive_int(max_spheres, "max_spheres")
        if self._options is None or n == self._options["max_spheres"]:
            return self
        if n not in self._finer:
            self._finer[n] = SphereCoverDomain(self.robot, self.scene,
                                               self_collision=self.self_collision,
                                               margin=self.margin,
                                               **{**self._options, "max_spheres": n})  # fmt: skip
        return self._finer[n]

    # ------------------------------------------------------------------------------- packing
    def _packed(self, mode: str) -> CompiledDistance:
        """The compiled distance of a pack other than the clearance: "task", "task_moving"
        (the task distance of the moving parts alone) or "global"."""
        if mode not in self._other:
            if mode == "task_moving":
                data = self.pack("task")
                data[10] = np.inf
            else:
                data = self.pack(mode)
            self._other[mode] = CompiledDistance(_sphere_cover_distance, data)
        return self._other[mode]

    def pair_lipschitz(self, pair: int) -> NDArray[np.float64]:
        """K_st (n_a, n_b) of self pair ``pair`` [m/rad] (module docstring)."""
        if pair in self._pair_k:
            return self._pair_k[pair]
        ga, gb = (self.groups[i] for i in self.pairs[pair])
        anc_a = set(self.kinematics.ancestors(ga.body))
        anc_b = set(self.kinematics.ancestors(gb.body))
        only_a = np.array(sorted(anc_a - anc_b), dtype=np.intp)
        only_b = np.array(sorted(anc_b - anc_a), dtype=np.intp)
        ka = np.sum(ga.rho[:, only_a] ** 2, axis=1) if len(only_a) else np.zeros(len(ga.radii))
        kb = np.sum(gb.rho[:, only_b] ** 2, axis=1) if len(only_b) else np.zeros(len(gb.radii))
        self._pair_k[pair] = np.sqrt(ka[:, None] + kb[None, :])
        return self._pair_k[pair]

    def revolved_pair(self, pair: int) -> tuple[NDArray[np.float64], ...] | None:
        """The revolved bound of self pair ``pair`` (module docstring), or None when it has
        none (no world-fixed group in it, or no revolute joint whose axis line stays put):
        (o (3,), u (3,) [a point and the direction of the axis], side (0: group a is the fixed
        one, else 1), (ρ, z) (n_fixed, 2) of the fixed balls [m], K_rev (n_a, n_b) [m/rad]).

        The axis is that of the first revolute joint r moving the other group, provided the
        joints above it are prismatic along that axis (a Fetch's torso lifts its shoulder pan
        along the pan axis): the axis line then stays where it is, whatever their values, and
        turning r moves neither it nor (ρ, z) of any centre; only r's term leaves K_rev (a
        prismatic joint moves z at speed 1, its ρ_{j,t}).
        """
        ga, gb = (self.groups[i] for i in self.pairs[pair])
        if (ga.body < 0) == (gb.body < 0):
            return None
        fixed, moving, side = (ga, gb, 0) if ga.body < 0 else (gb, ga, 1)
        kin = self.kinematics
        above = kin.ancestors(moving.body)
        # World frame of each joint of the chain at value 0 (prismatic joints above r only
        # translate it, along the axis; r's own turn moves neither its axis nor its origin).
        rot, org = np.eye(3), np.zeros(3)
        slides = []
        for pos, j in enumerate(above):
            org = org + rot @ np.asarray(kin.translations[j], dtype=float)
            rot = rot @ np.asarray(kin.rotations[j], dtype=float)
            axis = rot @ np.asarray(kin.axes[j], dtype=float)
            axis = axis / np.linalg.norm(axis)
            if int(kin.kinds[j]) == REVOLUTE:
                if any(abs(float(axis @ d)) < 1.0 - 1e-12 for d in slides):
                    return None  # a slide across the axis moves the axis line
                root = pos
                break
            slides.append(axis)
        else:
            return None
        o, u = org, axis
        rel = fixed.centres - o
        z = rel @ u
        rho = np.linalg.norm(rel - z[:, None] * u, axis=1)
        others = np.array([j for i, j in enumerate(above) if i != root], dtype=np.intp)
        k = np.sqrt(np.sum(moving.rho[:, others] ** 2, axis=1)) if len(others) else np.zeros(
            len(moving.radii))  # fmt: skip
        k_rev = np.broadcast_to(k[None, :] if side == 0 else k[:, None],
                                (len(ga.radii), len(gb.radii)))  # fmt: skip
        return o, u, side, np.column_stack([rho, z]), np.array(k_rev)

    def pack(self, mode: str = "clearance") -> NDArray[np.float64]:
        """The packed data of the compiled function (layout: module docstring).

        Args:
            mode: "clearance" (weights 1/K_s, 1/K_st), "task" (weights 1: the task distance
                [m]) or "global" (weights 1/K for the global K).
        """
        if mode not in ("clearance", "task", "global"):
            raise InvalidInputError(f"mode must be 'clearance', 'task' or 'global', got {mode!r}",
                                    name="mode", value=mode)  # fmt: skip
        kin = self.kinematics.pack()
        gk = max(self.global_lipschitz, _K_FLOOR)

        def weights(k: NDArray[np.float64]) -> NDArray[np.float64]:
            if mode == "task":
                return np.ones_like(k)
            if mode == "global":
                return np.full_like(k, 1.0 / gk)
            return 1.0 / np.maximum(k, _K_FLOOR)

        group_rows, ball_rows, first = [], [], 0
        for g, (c, r) in zip(self.groups, self._enclosing_balls, strict=True):
            w = weights(g.lipschitz)
            group_rows.append([g.body, first, len(g.radii), *c, r, float(w.min()),
                               1.0 if g.moving else 0.0])  # fmt: skip
            ball_rows.append(np.column_stack([g.centres, g.radii, w]))
            first += len(g.radii)
        pair_rows, wblocks, rblocks = [], [], []
        for p, (a, b) in enumerate(self.pairs):
            w = weights(self.pair_lipschitz(p))
            pair_rows.append([a, b, float(w.min()), 0.0, 0.0])
            wblocks.append(w.reshape(-1))
            rev = self.revolved_pair(p) if mode == "clearance" else None
            rblocks.append(None if rev is None else np.concatenate(
                [rev[0], rev[1], [float(rev[2])], rev[3].reshape(-1),
                 weights(rev[4]).reshape(-1)]))  # fmt: skip
        obstacles = self._obstacles if len(self.scene) else np.zeros((0, _OBSTACLE))
        if mode == "task":
            const = self.constant_distance
        else:
            const = float("inf") if self.constant_distance > 0 else self.constant_distance
        off_kin = _HEADER
        off_g = off_kin + len(kin)
        off_b = off_g + _GROUP * len(group_rows)
        off_o = off_b + _BALL * first
        blocks = self._obstacle_blocks if len(self.scene) else np.zeros(0)
        off_p = off_o + _OBSTACLE * len(obstacles) + len(blocks)
        off_w = off_p + _PAIR * len(pair_rows)
        for row, block, rblock in zip(pair_rows, wblocks, rblocks, strict=True):
            row[3] = off_w
            off_w += len(block)
            if rblock is not None:
                row[4] = off_w
                off_w += len(rblock)
        # The walks' memo (module docstring), after the point: D, the last minimum's row, a row
        # per term, the move slot.
        n_memo = 2 + len(obstacles) * len(group_rows) + len(pair_rows)
        # The clearance's tables (module docstring) come last: [count, rows, values].
        tables = self.pair_tables if mode == "clearance" else ()
        off_t = off_w
        table_part = (np.concatenate([[float(len(tables))], pack_tables(tables, off_t + 1)])
                      if tables else np.zeros(0))  # fmt: skip
        head = np.zeros(_HEADER)
        head[15] = off_t if tables else 0.0
        head[:15] = [
            self.robot.dim,
            off_kin,
            len(group_rows),
            off_g,
            first,
            off_b,
            len(obstacles),
            off_o,
            len(pair_rows),
            off_p,
            const,
            self.margin,
            4.0,
            self.robot.dim,
            n_memo + 1,
        ]
        parts = [head, kin, np.array(group_rows, dtype=float).reshape(-1),
                 np.vstack(ball_rows).reshape(-1) if ball_rows else np.zeros(0),
                 obstacles.reshape(-1), blocks, np.array(pair_rows, dtype=float).reshape(-1),
                 *(part for w, r in zip(wblocks, rblocks, strict=True)
                   for part in (w, np.zeros(0) if r is None else r)), table_part]  # fmt: skip
        return np.concatenate(parts)

    # ----------------------------------------------------------------------------- queries
    @property
    def dim(self) -> int:
        return self.robot.dim

    @property
    def lower_bound(self) -> bool:
        """The clearance is a proven lower bound (covers contain the geometry; per-ball Lipschitz bounds)."""
        return True

    @property
    def n_spheres(self) -> int:
        """Number of balls (moving and world-fixed)."""
        return int(sum(len(g.radii) for g in self.groups))

    def clearance(self, points: ArrayLike) -> NDArray[np.float64]:
        """Certified clearance; points (m, n) [rad] -> (m,) [rad] (<= 0: in collision)."""
        return batched(self.compiled)(_configurations(self.robot, points, "points"))

    def task_distance(self, points: ArrayLike, *, constant: bool = True) -> NDArray[np.float64]:
        """Fast task-space distance (obstacles and the self pairs of balls: not
        ``table_pairs``, which enter the clearance alone) minus the margin [m].

        Args:
            points: (m, n) configurations [rad].
            constant: include the parts that never move (``constant_distance``); False gives
                the distance of the moving parts only.

        Returns:
            (m,) distances [m], never above ``exact_task_distance`` (same ``constant``) while
            that is positive.
        """
        return batched(self._packed("task" if constant else "task_moving"))(
            _configurations(self.robot, points, "points"))  # fmt: skip

    def global_lipschitz_clearance(self, points: ArrayLike) -> NDArray[np.float64]:
        """min over balls and pairs of d / K with the robot's global K; (m, n) -> (m,) [rad]."""
        return batched(self._packed("global"))(_configurations(self.robot, points, "points"))

    def exact_task_distance(self, points: ArrayLike, *,
                            constant: bool = True) -> NDArray[np.float64]:  # fmt: skip
        """Coal's distance (robot geometry vs obstacles, and the allowed self pairs that the
        balls measure: all but ``table_pairs``) minus the margin [m]; (m, n) -> (m,).

        With ``constant=False`` only the moving geometry against the obstacles and the self pairs
        with a joint between them (the parts ``task_distance(constant=False)`` measures).
        """
        arr = _configurations(self.robot, points, "points")
        if constant:
            exact = ExactDistance(self.robot, self.scene, self_pairs=self._ball_pairs)
        else:
            exact = ExactDistance(self.robot, self.scene, geometries=self._moving,
                                  self_pairs=self._live_pairs)  # fmt: skip
        return exact.task_distances(arr) - self.margin

    def ball_centres(self, q: ArrayLike) -> NDArray[np.float64]:
        """World ball centres (n_balls, 3) at one configuration, in packed order (Pinocchio)."""
        qf = self.robot.configuration(np.asarray(q, dtype=float))
        data = self.robot.model.createData()
        pin.forwardKinematics(self.robot.model, data, qf)
        out = []
        for g in self.groups:
            if g.body < 0:
                out.append(g.centres)
                continue
            om = data.oMi[self.kinematics.joint_ids[g.body]]
            out.append(g.centres @ np.asarray(om.rotation).T + np.asarray(om.translation))
        return np.vstack(out)

"""SphereCoverDomain: the fast conservative C-space clearance of the 7-DoF arms.

Checked against Coal (exact distances) and Pinocchio (Jacobians) in a table-top scene built here:
a table, blocks, cans (cylinders), a ball and a shelf of boxes around the robot's base.
"""

from __future__ import annotations

import time

import coal
import numba
import numpy as np
import pinocchio as pin
import pytest

from tests.robot.coal_reference import min_distance, placements
from wosmanip.domains.base import CompiledDistance, batched
from wosmanip.domains.spheres import (
    _PAIR,
    OBSTACLE_PACKERS,
    SphereCoverDomain,
    coal_self_distances,
    obstacle_signed_distance,
)
from wosmanip.errors import InvalidInputError, WosmanipWarning
from wosmanip.robot import ExactDistance, load_robot, task_distances
from wosmanip.scene import Obstacle, Scene

N_RANDOM = 2000
N_NEAR = 500
N_BALLS = 300


def table_top_scene() -> Scene:
    """The robot's base stands 5 mm above a table, with clutter and a shelf within reach."""
    s2 = np.sqrt(0.5)
    yaw = (0.0, 0.0, np.sin(0.3), np.cos(0.3))
    obstacles = (
        Obstacle("table", "box", position=(0.45, 0.0, -0.03), half_extents=(0.6, 0.8, 0.025)),
        Obstacle("block", "box", position=(0.5, 0.25, 0.08), half_extents=(0.05, 0.05, 0.08)),
        Obstacle(
            "tilted_block",
            "box",
            position=(0.35, -0.3, 0.05),
            orientation=yaw,
            half_extents=(0.08, 0.04, 0.05),
        ),
        Obstacle("can", "cylinder", position=(0.6, -0.05, 0.06), radius=0.035, length=0.12),
        Obstacle(
            "lying_can",
            "cylinder",
            position=(0.3, 0.35, 0.1),
            orientation=(s2, 0, 0, s2),
            radius=0.03,
            length=0.2,
        ),
        Obstacle("ball", "sphere", position=(0.55, -0.35, 0.3), radius=0.05),
        Obstacle(
            "bar",
            "capsule",
            position=(-0.3, 0.3, 0.5),
            orientation=(0, s2, 0, s2),
            radius=0.02,
            length=0.4,
        ),
        Obstacle("shelf_bottom", "box", position=(0.75, 0.0, 0.4), half_extents=(0.15, 0.4, 0.01)),
        Obstacle("shelf_top", "box", position=(0.75, 0.0, 0.75), half_extents=(0.15, 0.4, 0.01)),
        Obstacle(
            "shelf_left", "box", position=(0.75, 0.4, 0.575), half_extents=(0.15, 0.01, 0.185)
        ),
        Obstacle(
            "shelf_right", "box", position=(0.75, -0.4, 0.575), half_extents=(0.15, 0.01, 0.185)
        ),
        Obstacle("shelf_back", "box", position=(0.9, 0.0, 0.575), half_extents=(0.01, 0.4, 0.185)),
    )
    return Scene(obstacles, name="table_top")


@pytest.fixture(scope="module")
def scene():
    return table_top_scene()


@pytest.fixture(scope="module")
def robots():
    return {name: load_robot(name, srdf=True) for name in ("panda", "xarm7")}


@pytest.fixture(scope="module")
def domains(robots, scene):
    out = {name: SphereCoverDomain(robot, scene) for name, robot in robots.items()}
    out["panda-256"] = out["panda"].with_spheres(256)  # the guided planner's guide cover
    return out


def _exact(domain, q):
    """(Coal's distance of what the balls measure, moving parts only; Coal's full task
    distance: that, the constant part, and the self pairs that tables measure, if any)."""
    moving = domain.exact_task_distance(q, constant=False)
    full = np.minimum(moving, domain.constant_distance)
    if domain.table_pairs:
        tables = ExactDistance(domain.robot, Scene(()), geometries=[],
                               self_pairs=domain.table_pairs)  # fmt: skip
        full = np.minimum(full, tables.task_distances(q) - domain.margin)
    return moving, full


def _near_contact(domain, rng, n, pool=40_000, width=0.01):
    """Configurations whose fast distance is within ``width`` of zero: where a bound that is too
    optimistic would show."""
    robot = domain.robot
    q = rng.uniform(robot.lower, robot.upper, size=(pool, robot.dim))
    fast = domain.task_distance(q, constant=False)
    near = q[np.abs(fast) < width]
    return near[:n]


# ------------------------------------------------------------------------------ conservativeness
@pytest.mark.slow
@pytest.mark.parametrize("name", ["panda", "xarm7", "panda-256"])
def test_fast_task_distance_never_exceeds_coal(domains, name):
    """The whole certificate rests on it: a fast distance above Coal's could certify a collision."""
    dom = domains[name]
    rng = np.random.default_rng(21)
    robot = dom.robot
    n_random, n_near = N_RANDOM, N_NEAR
    q = np.vstack([rng.uniform(robot.lower, robot.upper, size=(n_random, robot.dim)),
                   _near_contact(dom, rng, n_near)])  # fmt: skip
    assert len(q) >= n_random + n_near // 2
    exact_moving, _ = _exact(dom, q)
    exact = np.minimum(exact_moving, dom.constant_distance)  # what the balls measure
    fast_moving = dom.task_distance(q, constant=False)
    fast = dom.task_distance(q)
    tol = 1e-6  # Coal's GJK tolerance on mesh pairs
    for f, e, what in ((fast_moving, exact_moving, "moving parts"), (fast, exact, "all")):
        free = e > 0
        bad = free & (f > e + tol)
        assert not bad.any(), f"{what}: fast > exact at {np.flatnonzero(bad)[:5]}: " \
                              f"{f[bad][:5]} vs {e[bad][:5]}"  # fmt: skip
        assert np.all(f[~free] <= tol), f"{what}: Coal finds contact, the fast distance does not"
    free = exact_moving > 0
    near = free & (exact_moving < 0.05)
    ratio = np.maximum(fast_moving[free], 0) / exact_moving[free]
    print(
        f"\n{name}: {dom.n_spheres} balls, {len(q)} configurations ({free.sum()} free, "
        f"{near.sum()} within 5 cm); fast/exact (moving parts): median {np.median(ratio):.3f}, "
        f"within 5 cm {np.median(np.maximum(fast_moving[near], 0) / exact_moving[near]):.3f}; "
        f"median gap {1e3 * np.median(exact_moving[free] - fast_moving[free]):.1f} mm"
    )
    assert near.sum() > 50  # near contact was really probed


# ------------------------------------------------------------------------- Lipschitz constants
def _ball_jacobians(dom, q):
    """World centres (k, 3) and linear Jacobians (k, 3, n) of every ball, from Pinocchio."""
    robot = dom.robot
    model, data = robot.model, robot.model.createData()
    pin.computeJointJacobians(model, data, robot.configuration(q))
    centres, jacs = [], []
    for g in dom.groups:
        if g.body < 0:
            centres.append(g.centres)
            jacs.append(np.zeros((len(g.radii), 3, robot.dim)))
            continue
        jid = dom.kinematics.joint_ids[g.body]
        jac = pin.getJointJacobian(model, data, jid, pin.LOCAL_WORLD_ALIGNED)[:, robot.v_index]
        om = data.oMi[jid]
        arm = g.centres @ np.asarray(om.rotation).T  # centre minus joint origin, world axes
        # v_c = v_o + w x r = v_o - [r]x w
        jacs.append(jac[None, :3] - np.cross(arm[:, :, None], jac[None, 3:], axis=1))
        centres.append(arm + np.asarray(om.translation))
    return centres, jacs


@pytest.mark.parametrize("name", ["panda", "xarm7"])
def test_ball_lipschitz_constants_bound_the_jacobian(domains, name):
    """clearance = d/K is safe only if K bounds how fast each ball (and each pair gap) can move."""
    dom = domains[name]
    rng = np.random.default_rng(4)
    seen = [np.zeros(len(g.radii)) for g in dom.groups]
    seen_pair = [np.zeros((len(dom.groups[a].radii), len(dom.groups[b].radii)))
                 for a, b in dom.pairs]  # fmt: skip
    for q in rng.uniform(-np.pi, np.pi, size=(150, dom.dim)):
        centres, jacs = _ball_jacobians(dom, q)
        for k, j in enumerate(jacs):
            seen[k] = np.maximum(seen[k], np.linalg.norm(j, 2, axis=(1, 2)))
        for p, (a, b) in enumerate(dom.pairs):
            gap = centres[a][:, None] - centres[b][None]
            unit = gap / np.linalg.norm(gap, axis=2, keepdims=True)
            grad = np.einsum("abk,abkn->abn", unit, jacs[a][:, None] - jacs[b][None])
            seen_pair[p] = np.maximum(seen_pair[p], np.linalg.norm(grad, axis=2))
    ratios = []
    for g, s in zip(dom.groups, seen, strict=True):
        if g.moving:
            assert np.all(s <= g.lipschitz * (1 + 1e-9)), (g.body, s / g.lipschitz)
            ratios.append(s / g.lipschitz)
    for p, s in enumerate(seen_pair):
        k = dom.pair_lipschitz(p)
        assert np.all(s <= k * (1 + 1e-9)), (dom.pairs[p], np.max(s / k))
    ratios = np.concatenate(ratios)
    pair_ratio = max(float(np.max(s / dom.pair_lipschitz(p))) for p, s in enumerate(seen_pair))
    k_balls = np.concatenate([g.lipschitz for g in dom.groups if g.moving])
    print(
        f"\n{name}: sampled σ_max(J_c)/K_s: max {ratios.max():.3f}, median "
        f"{np.median(ratios):.3f}; pairs |∇d_st|/K_st max {pair_ratio:.3f}; K_s in "
        f"[{k_balls.min():.3f}, {k_balls.max():.3f}] vs global K {dom.global_lipschitz:.3f}"
    )
    # Never looser than the global constant: then the clearance is never below the global one.
    assert k_balls.max() <= dom.global_lipschitz
    assert all(dom.pair_lipschitz(p).max() <= dom.global_lipschitz for p in range(len(dom.pairs)))


@pytest.mark.parametrize("name", ["panda", "xarm7"])
def test_clearance_is_at_least_the_global_lipschitz_clearance(domains, name):
    """Per-ball constants must only ever widen the certified balls over the paper's global K."""
    dom = domains[name]
    rng = np.random.default_rng(9)
    q = rng.uniform(dom.robot.lower, dom.robot.upper, size=(3000, dom.dim))
    local, glob = dom.clearance(q), dom.global_lipschitz_clearance(q)
    free = glob > 0
    assert np.all(local[free] >= glob[free] * (1 - 1e-12))
    assert np.all((local > 0) == (glob > 0))
    print(
        f"\n{name}: median clearance per-ball / global K: {np.median(local[free] / glob[free]):.2f}"
    )


# -------------------------------------------------------------------------- certified balls
def _ball_points(rng, q, radius, n_in, n_on):
    dirs = rng.normal(size=(n_in + n_on, q.shape[0]))
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    scale = np.concatenate([radius * rng.random(n_in) ** (1.0 / q.shape[0]),
                            np.full(n_on, radius * (1 - 1e-9))])  # fmt: skip
    return q + dirs * scale[:, None]


@pytest.mark.slow
@pytest.mark.parametrize("name", ["panda", "xarm7"])
def test_configurations_in_the_certified_ball_are_collision_free(domains, name):
    """What the walk relies on: every configuration within clearance(q) of q is free (Coal)."""
    dom = domains[name]
    rng = np.random.default_rng(13)
    robot = dom.robot
    n_balls = N_BALLS
    # Free configurations, half of them close to contact (small clearance), where it is tight.
    pool = np.vstack([rng.uniform(robot.lower, robot.upper, size=(4 * n_balls, robot.dim)),
                      _near_contact(dom, rng, 2 * n_balls, width=0.02)])  # fmt: skip
    clear = dom.clearance(pool)
    pool, clear = pool[clear > 0], clear[clear > 0]
    order = np.argsort(clear)
    pick = np.concatenate([order[: n_balls // 2],
                           rng.choice(order[n_balls // 2:], n_balls - n_balls // 2,
                                      replace=False)])  # fmt: skip
    centres, radii = pool[pick], clear[pick]
    assert np.all(_exact(dom, centres)[1] > 0)
    points = np.vstack([_ball_points(rng, c, r, 2, 2) for c, r in zip(centres, radii, strict=True)])
    _, exact = _exact(dom, points)
    assert np.all(exact > 0), f"{np.sum(exact <= 0)} configurations in certified balls collide"
    # The check has teeth: balls ten times too large do reach collisions.
    near = np.argsort(radii)[: n_balls // 3]
    wide = np.vstack([_ball_points(rng, centres[i], 10 * radii[i], 0, 3) for i in near])
    assert np.any(_exact(dom, wide)[1] <= 0)
    print(
        f"\n{name}: {len(centres)} free configurations, clearance median "
        f"{np.median(radii):.3f} rad (min {radii.min():.4f}), {len(points)} points checked"
    )


# ----------------------------------------------------------------------------------- the kernel
def test_compiled_path_is_the_clearance_and_propagates_nan(domains):
    """The engine calls ``compiled`` directly; it must agree with ``clearance`` and flag NaN."""
    dom = domains["panda"]
    assert isinstance(dom.compiled, CompiledDistance)
    rng = np.random.default_rng(1)
    q = rng.uniform(dom.robot.lower, dom.robot.upper, size=(200, dom.dim))
    np.testing.assert_array_equal(batched(dom.compiled)(q), dom.clearance(q))
    one = [dom.compiled.fn(np.ascontiguousarray(row), dom.compiled.data) for row in q[:20]]
    np.testing.assert_array_equal(one, dom.clearance(q[:20]))
    bad = q[0].copy()
    bad[3] = np.nan
    assert np.isnan(dom.compiled.fn(bad, dom.compiled.data))


def test_culling_does_not_change_the_minimum(domains):
    """The group bounds only skip work: with them disabled the result must be identical."""
    dom = domains["panda"]
    data = dom.compiled.data.copy()
    og, ng, op, npair = int(data[3]), int(data[2]), int(data[9]), int(data[8])
    for g in range(ng):
        data[og + 9 * g + 7] = 0.0  # min weight 0: no (obstacle, group) bound ever skips
    for p in range(npair):
        data[op + _PAIR * p + 2] = 0.0
    rng = np.random.default_rng(6)
    q = rng.uniform(dom.robot.lower, dom.robot.upper, size=(2000, dom.dim))
    full = batched(CompiledDistance(dom.compiled.fn, data))(q)
    np.testing.assert_array_equal(full, dom.clearance(q))


def _fixed_parts(robot, q0, q1):
    """Geometries that do not move, and self pairs whose relative pose does not change, between
    two configurations (found from the placements, not from the domain's kinematic tree)."""
    tf0, tf1 = placements(robot, q0), placements(robot, q1)

    def pose(tf, a, b):  # b in a's frame, or b in the world for a = None
        rot_b, pos_b = np.asarray(tf[b].getRotation()), np.asarray(tf[b].getTranslation())
        if a is None:
            return rot_b, pos_b
        rot_a, pos_a = np.asarray(tf[a].getRotation()), np.asarray(tf[a].getTranslation())
        return rot_a.T @ rot_b, rot_a.T @ (pos_b - pos_a)

    def same(a, b):
        return all(
            np.allclose(x, y, atol=1e-9)
            for x, y in zip(pose(tf0, a, b), pose(tf1, a, b), strict=True)
        )

    static = [i for i in range(len(tf0)) if same(None, i)]
    pairs = [(int(p.first), int(p.second)) for p in robot.collision_model.collisionPairs]
    rigid = [p for p in pairs if same(*p)]
    return static, [p for p in pairs if p not in rigid], rigid


def test_exact_distances_are_plain_coal_over_the_parts_they_name(domains):
    """The domain's exact distances (its constant part, its moving part, the self distance and
    the whole) go through ExactDistance, and equal plain Coal on the pairs each part names."""
    dom = domains["panda"]
    robot, scene = dom.robot, dom.scene
    q = np.random.default_rng(8).uniform(robot.lower, robot.upper, size=(40, dom.dim))
    static, live, rigid = _fixed_parts(robot, q[0], q[1])
    moving = [i for i in range(len(robot.collision_model.geometryObjects)) if i not in static]
    assert static and live  # the base; pairs across joints (the SRDF leaves no rigid pair)
    const = min_distance(robot, scene, q[:1], geometries=static, self_pairs=rigid)[0]
    assert dom.constant_distance + dom.margin == pytest.approx(const, abs=1e-12)
    np.testing.assert_allclose(
        dom.exact_task_distance(q, constant=False) + dom.margin,
        min_distance(robot, scene, q, geometries=moving, self_pairs=live),
        rtol=0,
        atol=1e-12,
    )
    whole = dom.exact_task_distance(q)
    np.testing.assert_array_equal(whole, ExactDistance(robot, scene).task_distances(q) - dom.margin)
    np.testing.assert_allclose(
        whole + dom.margin, min_distance(robot, scene, q), rtol=0, atol=1e-12
    )
    np.testing.assert_allclose(
        coal_self_distances(robot, q),
        min_distance(robot, scene, q, geometries=[]),
        rtol=0,
        atol=1e-12,
    )


def test_margin_lowers_every_distance_by_itself(robots, scene, domains):
    """A safety margin must act as if every ball, and every gap, were that much larger."""
    base = domains["panda"]
    dom = SphereCoverDomain(robots["panda"], scene, margin=0.02, covers=base.covers)
    rng = np.random.default_rng(2)
    q = rng.uniform(dom.robot.lower, dom.robot.upper, size=(500, dom.dim))
    np.testing.assert_allclose(dom.task_distance(q), base.task_distance(q) - 0.02, atol=1e-12)
    assert np.all(dom.clearance(q) <= base.clearance(q))
    assert np.all(dom.clearance(q)[base.task_distance(q) <= 0.02] <= 0)


def test_self_collision_can_be_left_out_and_a_missing_srdf_is_flagged(robots, scene, domains):
    """Without SRDF pairs self collision is silently unchecked: that must at least warn."""
    base = domains["panda"]
    off = SphereCoverDomain(robots["panda"], scene, self_collision=False, covers=base.covers)
    assert off.pairs == () and off.geometry_pairs == ()
    rng = np.random.default_rng(3)
    q = rng.uniform(off.robot.lower, off.robot.upper, size=(300, off.dim))
    assert np.all(off.task_distance(q) >= base.task_distance(q))
    bare = load_robot("panda", srdf=False)
    with pytest.warns(WosmanipWarning, match="srdf"):
        SphereCoverDomain(bare, scene, covers=base.covers)


def test_bad_configurations_are_rejected(domains):
    """Shapes and NaN must fail with a message naming the argument, not return garbage."""
    dom = domains["panda"]
    with pytest.raises(InvalidInputError, match="points"):
        dom.clearance(np.zeros((3, 6)))
    with pytest.raises(InvalidInputError, match="finite"):
        dom.task_distance(np.full((1, 7), np.nan))


# ------------------------------------------------------------------------------------ obstacles
def _coal_point(geometry, tf, points):
    req = coal.DistanceRequest()
    req.enable_signed_distance = True
    res = coal.DistanceResult()
    out = np.empty(len(points))
    for k, p in enumerate(points):
        res.clear()
        out[k] = coal.distance(coal.Sphere(0.0), coal.Transform3s(np.eye(3), p), geometry, tf,
                               req, res)  # fmt: skip
    return out


def _random_pose(rng):
    axis = rng.normal(size=3)
    rot = pin.AngleAxis(rng.uniform(-np.pi, np.pi), axis / np.linalg.norm(axis)).matrix()
    return rot, rng.normal(scale=0.2, size=3)


@pytest.mark.parametrize("geometry", [
    coal.Sphere(0.1), coal.Box(0.4, 0.2, 0.1), coal.Capsule(0.05, 0.3), coal.Cylinder(0.08, 0.25),
    coal.Halfspace(np.array([0.0, 0.6, 0.8]), 0.1), coal.Plane(np.array([0.6, 0.0, 0.8]), -0.05),
], ids=["sphere", "box", "capsule", "cylinder", "halfspace", "plane"])  # fmt: skip
def test_packed_obstacles_are_exact_signed_distances(geometry):
    """Each obstacle primitive's packed distance is the exact signed distance Coal computes."""
    rng = np.random.default_rng(0)
    rot, trans = _random_pose(rng)
    row = OBSTACLE_PACKERS[type(geometry)](geometry, rot, trans)
    points = trans + rng.normal(scale=0.3, size=(2000, 3))
    mine = obstacle_signed_distance(row[None], points)[:, 0]
    ref = _coal_point(geometry, coal.Transform3s(rot, trans), points)
    outside = ref > 0
    np.testing.assert_allclose(mine[outside], ref[outside], atol=1e-6)
    assert np.all(mine[~outside] <= 1e-9)  # inside: the sign agrees (Coal's depth is approximate)


def test_mesh_obstacles_are_measured_through_their_bounding_box(robots):
    """A mesh obstacle enters as its box: conservative, never farther than the mesh."""
    from wosmanip.scene.sdf import _pack_bounding_box

    mesh = robots["xarm7"].collision_model.geometryObjects[3].geometry
    rng = np.random.default_rng(1)
    rot, trans = _random_pose(rng)
    row = _pack_bounding_box(mesh, rot, trans)
    points = trans + rng.normal(scale=0.2, size=(1500, 3))
    mine = obstacle_signed_distance(row[None], points)[:, 0]
    ref = _coal_point(mesh, coal.Transform3s(rot, trans), points)
    assert np.all(mine <= ref + 1e-9)
    assert np.median(ref - mine) < 0.03  # and not uselessly loose


def test_rr_arm_runs_on_the_same_path(scene):
    """Any revolute chain works; the RR arm's segment links against a point obstacle."""
    rr = load_robot("rr")
    point = Scene((Obstacle("p", "sphere", position=(0.0, 1.3, 0.0), radius=0.0),))
    dom = SphereCoverDomain(rr, point, self_collision=False, max_spheres=40)
    rng = np.random.default_rng(5)
    q = rng.uniform(rr.lower, rr.upper, size=(500, 2))
    exact = task_distances(rr, point, q)
    fast = dom.task_distance(q)
    assert np.all(fast <= exact + 1e-9)
    assert np.all(exact[dom.clearance(q) > 0] > 0)


# ------------------------------------------------------------------------------------ speed
@numba.njit
def _loop(fn, data, q):  # pragma: no cover - compiled
    s = 0.0
    for i in range(q.shape[0]):
        s += fn(q[i], data)
    return s


def test_report_clearance_speed(domains):
    """Report, not assert: the walk calls this millions of times per plan (aim: ≲ 2 µs)."""
    dom = domains["panda"]
    rng = np.random.default_rng(0)
    q = np.ascontiguousarray(rng.uniform(dom.robot.lower, dom.robot.upper, size=(20_000, 7)))
    fn, data = dom.compiled.fn, dom.compiled.data
    _loop(fn, data, q[:10])
    best = np.inf
    for _ in range(5):
        t0 = time.perf_counter()
        _loop(fn, data, q)
        best = min(best, (time.perf_counter() - t0) / len(q))
    t0 = time.perf_counter()
    dom.exact_task_distance(q[:100])
    exact = (time.perf_counter() - t0) / 100
    self_only = coal_self_distances(dom.robot, q[:1])
    assert np.isfinite(self_only).all()
    print(
        f"\npanda ({dom.n_spheres} balls, {len(dom.scene)} obstacles, {len(dom.pairs)} pair "
        f"groups): {best * 1e9:.0f} ns per compiled clearance call (one thread); exact Coal "
        f"{exact * 1e6:.0f} µs per configuration: {exact / best:.0f}x faster"
    )
    assert best < exact


def test_the_function_pointer_runs_the_same_compiled_distance(domains):
    """``CompiledDistance.pointer`` hands compiled callers the distance's address, looked up
    once; the batched clearance through it has the bits of the dispatcher passed itself (the
    slow path), for serial and parallel batches."""
    from numba.core.types import WrapperAddressProtocol

    from wosmanip.domains.base import _batched_parallel, _batched_serial

    for domain in domains.values():
        compiled = domain.compiled
        assert isinstance(compiled.pointer, WrapperAddressProtocol)  # not the fallback
        assert compiled.pointer is compiled.pointer  # looked up once
        rng = np.random.default_rng(11)
        q = np.ascontiguousarray(rng.uniform(domain.robot.lower, domain.robot.upper, (600, 7)))
        for run in (_batched_serial, _batched_parallel):
            np.testing.assert_array_equal(
                run(compiled.pointer, compiled.data, q), run(compiled.fn, compiled.data, q)
            )
        np.testing.assert_array_equal(
            domain.clearance(q[:3]), _batched_serial(compiled.fn, compiled.data, q[:3])
        )


def _walk_points(domain, rng, x0, n_steps):
    """A walk-on-spheres path from x0: each point on the sphere of the last point's clearance
    (capped at 0.3 rad, as the joint-box cap caps it), ending near contact."""
    pts = [np.asarray(x0, dtype=float)]
    for _ in range(n_steps):
        r = float(domain.clearance(pts[-1][None])[0])
        if r < 1e-4:
            break
        u = rng.standard_normal(domain.dim)
        pts.append(pts[-1] + min(r, 0.3) * u / np.linalg.norm(u))
    return np.array(pts)


def _with_memo(compiled, x, memo):
    """``compiled.fn`` at x (n,) called as a walk calls it, with its memo (updated in place)."""
    xm = np.concatenate([x, memo])
    value = compiled.fn(xm, compiled.data)
    memo[:] = xm[len(x) :]
    return value


def test_the_memo_gives_the_fresh_distance(domains, scene):
    """A walk's memo (after its point), told how far the walk moved at each call, answers with
    the bits of a fresh call at every point of 40 walk paths per arm (most of them ending near
    contact, where the memo skips the most); the shared data is never written. Told that the
    walk did not move while it did, the memo skips terms it must not: the distances then
    differ, which shows that the comparison sees the memo at work. The UR5 measured on its
    pair tables (``pair_tables=True``) is held to the same."""
    rng = np.random.default_rng(21)
    # The UR5 on its pair tables too: their lookups run before the memo, in both calls.
    ur5 = SphereCoverDomain(load_robot("ur5"), scene, pair_tables=True)
    assert ur5.pair_tables
    for domain in (*domains.values(), ur5):
        compiled = domain.compiled
        assert compiled.memo > 0
        shared = compiled.data.copy()
        starts = _near_contact(domain, rng, 120, width=0.2)
        starts = starts[domain.clearance(starts) > 0.02][:40]
        assert len(starts) >= 20
        lied = 0
        for x0 in starts:
            pts = _walk_points(domain, rng, x0, 60)
            fresh = domain.clearance(pts)
            local, wrong = np.zeros(compiled.memo), np.zeros(compiled.memo)
            got, bad = [], []
            for k, x in enumerate(pts):
                moved = np.inf if k == 0 else float(np.linalg.norm(x - pts[k - 1]))
                local[-1], wrong[-1] = moved, (np.inf if k == 0 else 0.0)
                got.append(_with_memo(compiled, x, local))
                bad.append(_with_memo(compiled, x, wrong))
            np.testing.assert_array_equal(got, fresh)
            lied += int(np.any(np.asarray(bad) != fresh))
        assert lied > len(starts) // 2
        np.testing.assert_array_equal(compiled.data, shared)


def test_the_guide_cover_is_the_same_domain_on_more_balls_and_reads_closer_to_coal(domains):
    """``with_spheres``: one finer copy per count (the same robot, scene, self pairs and
    margin), the domain itself for its own count; near contact the finer cover's distance is
    closer to Coal's (the point of ``PlannerSettings.guide_spheres``)."""
    coarse, fine = domains["panda"], domains["panda-256"]
    assert coarse.with_spheres(128) is coarse and coarse.with_spheres(256) is fine
    assert fine.n_spheres > 1.8 * coarse.n_spheres
    assert fine.geometry_pairs == coarse.geometry_pairs and fine.scene is coarse.scene
    assert fine.margin == coarse.margin and fine.constant_distance == coarse.constant_distance
    rng = np.random.default_rng(5)
    q = _near_contact(coarse, rng, 300)
    exact = coarse.exact_task_distance(q, constant=False)
    free = exact > 0
    gap_coarse = exact[free] - coarse.task_distance(q[free], constant=False)
    gap_fine = exact[free] - fine.task_distance(q[free], constant=False)
    assert free.sum() > 100
    assert np.median(gap_fine) < 0.8 * np.median(gap_coarse)

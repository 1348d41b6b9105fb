"""Prismatic joints beside revolute ones: Lipschitz bounds and safe balls in the mixed metric.

A configuration mixes metres (prismatic joints: Fetch's torso) and radians, and a safe ball is a
Euclidean ball in that mixed vector. The bounds hold in it because a prismatic joint moves every
distal point by exactly |Δq| (its Jacobian column is the unit axis: 1 m/m) and a revolute joint
by at most (distance to its axis)·|Δq|, so ‖J Δq‖ <= Σ_j ρ_j |Δq_j| <= ‖ρ‖₂ ‖Δq‖₂ whatever the
units of each column. These are the revolute arms' tests (``tests/robot/test_rr_model.py``,
``tests/domains/test_sphere_cover_domain.py``) run on two robots with prismatic joints: a small
synthetic URDF (a prismatic lift at the root like Fetch's torso, and a prismatic slider along a
tilted axis BETWEEN revolute joints, whose travel enters the revolute bounds) and Fetch's
``arm_with_torso`` (8 joints). Configurations are drawn inside the joint limits: the bounds use
the prismatic travel of the limits, and the planners never leave the joint box.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from tests.domains.test_sphere_cover_domain import _ball_jacobians
from tests.robot.mbm_robots import mbm_robot
from wosmanip.domains.spheres import SphereCoverDomain
from wosmanip.robot import ExactDistance, load_robot
from wosmanip.robot.kinematics import PRISMATIC
from wosmanip.robot.lipschitz import (
    fk_lipschitz_constant,
    geometry_hull,
    geometry_lipschitz_radii,
    sampled_jacobian_norm,
)
from wosmanip.scene import Obstacle, Scene

SYNTHETIC_URDF = """<?xml version="1.0"?>
<robot name="prismatic_test">
  <link name="base">
    <collision><origin xyz="0 0 -0.05"/><geometry><box size="0.3 0.3 0.1"/></geometry></collision>
  </link>
  <link name="column">
    <collision><origin xyz="0 0 0.2"/><geometry><cylinder radius="0.05" length="0.4"/></geometry>
    </collision>
  </link>
  <link name="carriage">
    <collision><geometry><box size="0.12 0.12 0.08"/></geometry></collision>
  </link>
  <link name="arm">
    <collision><origin xyz="0.15 0 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.03" length="0.3"/></geometry></collision>
  </link>
  <link name="slider">
    <collision><origin xyz="0.05 0 0"/><geometry><box size="0.1 0.05 0.05"/></geometry></collision>
  </link>
  <link name="hand">
    <collision><origin xyz="0.05 0.02 0"/><geometry><sphere radius="0.04"/></geometry></collision>
    <collision><origin xyz="0.12 0 0"/><geometry><box size="0.04 0.1 0.02"/></geometry></collision>
  </link>
  <joint name="lift" type="prismatic">
    <parent link="base"/><child link="column"/><origin xyz="0 0 0"/>
    <axis xyz="0 0 1"/><limit lower="0.0" upper="0.35" effort="1" velocity="1"/>
  </joint>
  <joint name="pan" type="revolute">
    <parent link="column"/><child link="carriage"/><origin xyz="0 0 0.45"/>
    <axis xyz="0 0 1"/><limit lower="-2.8" upper="2.8" effort="1" velocity="1"/>
  </joint>
  <joint name="tilt" type="revolute">
    <parent link="carriage"/><child link="arm"/><origin xyz="0.06 0 0.02" rpy="0.3 0 0"/>
    <axis xyz="0 1 0"/><limit lower="-1.5" upper="1.5" effort="1" velocity="1"/>
  </joint>
  <joint name="extend" type="prismatic">
    <parent link="arm"/><child link="slider"/><origin xyz="0.3 0 0" rpy="0 0 0.4"/>
    <axis xyz="0.8 -0.6 0"/><limit lower="-0.05" upper="0.25" effort="1" velocity="1"/>
  </joint>
  <joint name="wrist" type="revolute">
    <parent link="slider"/><child link="hand"/><origin xyz="0.1 0 0"/>
    <axis xyz="1 0 0"/><limit lower="-3.0" upper="3.0" effort="1" velocity="1"/>
  </joint>
</robot>
"""


def synthetic_scene() -> Scene:
    """Obstacles around the synthetic arm's reach (about 0.8 m from the column)."""
    return Scene((
        Obstacle("floor", "box", position=(0.0, 0.0, -0.13), half_extents=(1.5, 1.5, 0.025)),
        Obstacle("block", "box", position=(0.45, 0.15, 0.55), half_extents=(0.06, 0.08, 0.1)),
        Obstacle("ball", "sphere", position=(-0.3, 0.35, 0.7), radius=0.08),
        Obstacle("post", "cylinder", position=(0.1, -0.5, 0.5), radius=0.04, length=1.0),
        Obstacle("roof", "box", position=(0.3, 0.0, 1.25), half_extents=(0.4, 0.4, 0.01)),
    ), name="prismatic_test")  # fmt: skip


def fetch_scene() -> Scene:
    """A table in front of Fetch with a block on it and a shelf board above."""
    return Scene((
        Obstacle("table", "box", position=(0.95, 0.0, 0.35), half_extents=(0.3, 0.6, 0.35)),
        Obstacle("block", "box", position=(0.75, 0.2, 0.8), half_extents=(0.05, 0.05, 0.1)),
        Obstacle("can", "cylinder", position=(0.8, -0.25, 0.78), radius=0.035, length=0.16),
        Obstacle("board", "box", position=(0.8, -0.1, 1.35), half_extents=(0.25, 0.4, 0.01)),
    ), name="fetch_table")  # fmt: skip


@pytest.fixture(scope="module")
def synthetic(tmp_path_factory):
    path = tmp_path_factory.mktemp("prismatic") / "prismatic_test.urdf"
    path.write_text(SYNTHETIC_URDF)
    return load_robot(path)


@pytest.fixture(scope="module")
def fetch():
    return mbm_robot("fetch")


def _robot(request, name):
    return request.getfixturevalue(name)


def _kinds(robot):
    """Per planning joint: True for a prismatic joint."""
    from wosmanip.robot.kinematics import joint_kind_axis

    return np.array([joint_kind_axis(robot.model, j)[0] == PRISMATIC for j in robot.joint_ids])


def _uniform(robot, rng, m):
    return rng.uniform(robot.lower, robot.upper, size=(m, robot.dim))


def _hull_points(robot, rng, per_geometry=6):
    """Per moving geometry: (index, parent joint, points in the joint frame): hull vertices
    (the farthest 16 of a mesh) and random convex combinations of them, pushed out by the
    hull's inflation radius (spheres, capsules) in random directions."""
    out = []
    for g, gobj in enumerate(robot.collision_model.geometryObjects):
        if gobj.parentJoint == 0:
            continue
        verts, rho = geometry_hull(gobj)
        if len(verts) > 16:
            verts = verts[np.argsort(-np.linalg.norm(verts, axis=1))[:16]]
        w = rng.dirichlet(np.ones(len(verts)), size=per_geometry)
        pts = np.vstack([verts, w @ verts])
        if rho > 0:  # a sphere's or capsule's surface: the hull pushed out by its radius
            out_dir = rng.normal(size=pts.shape)
            pts = pts + rho * out_dir / np.linalg.norm(out_dir, axis=1, keepdims=True)
        out.append((g, int(gobj.parentJoint), pts))
    return out


def _world_points(robot, q, hulls):
    """World positions of every hull point at planning configuration q (Pinocchio FK)."""
    data = robot.model.createData()
    pin.forwardKinematics(robot.model, data, robot.configuration(q))
    return [pts @ np.asarray(data.oMi[j].rotation).T + np.asarray(data.oMi[j].translation)
            for _, j, pts in hulls]  # fmt: skip


def test_the_synthetic_arm_has_prismatic_joints_between_revolute_ones(synthetic):
    """The test robot is what it claims: a root lift and a tilted slider between revolutes."""
    assert synthetic.planning_joints == ("lift", "pan", "tilt", "extend", "wrist")
    np.testing.assert_array_equal(_kinds(synthetic), [True, False, False, True, False])
    assert len(synthetic.collision_model.collisionPairs) > 0


def test_fetch_plans_its_torso_in_metres_beside_seven_revolute_joints(fetch):
    """arm_with_torso: the prismatic torso (0 to 0.386 m) first, then the arm's 7 joints."""
    assert fetch.dim == 8
    np.testing.assert_array_equal(_kinds(fetch), [True] + [False] * 7)
    assert fetch.lower[0] == 0.0 and 0.3 < fetch.upper[0] < 0.5


@pytest.mark.parametrize("name", ["synthetic", "fetch"])
def test_a_prismatic_joint_moves_every_distal_point_by_exactly_its_travel(request, name):
    """Lipschitz 1 in m/m, and tight: the bound's prismatic column is 1 where the joint moves the
    geometry, 0 elsewhere, and a step of one prismatic joint moves each distal point by exactly
    |Δq| (Pinocchio FK) and leaves the others in place."""
    robot = _robot(request, name)
    rng = np.random.default_rng(31)
    radii = geometry_lipschitz_radii(robot)
    hulls = _hull_points(robot, rng)
    kinds = _kinds(robot)
    for col in np.flatnonzero(kinds):
        jid = robot.joint_ids[col]
        subtree = set(robot.model.subtrees[jid])
        for g, gobj in enumerate(robot.collision_model.geometryObjects):
            assert radii[g, col] == (1.0 if gobj.parentJoint in subtree else 0.0)
        for q in _uniform(robot, rng, 20):
            q1 = q.copy()
            q1[col] = rng.uniform(robot.lower[col], robot.upper[col])
            p0, p1 = _world_points(robot, q, hulls), _world_points(robot, q1, hulls)
            for (_, j, _), a, b in zip(hulls, p0, p1, strict=True):
                moved = np.linalg.norm(b - a, axis=1)
                want = abs(q1[col] - q[col]) if j in subtree else 0.0
                np.testing.assert_allclose(moved, want, rtol=0, atol=1e-12)


@pytest.mark.parametrize("name", ["synthetic", "fetch"])
def test_workspace_displacement_is_bounded_in_the_mixed_norm(request, name):
    """|p(q') - p(q)| <= ‖r_g‖₂ ‖q' - q‖₂ for every point p of geometry g and q, q' in the joint
    box (Pinocchio FK), steps mixing metres and radians; and the bound is not vacuous."""
    robot = _robot(request, name)
    rng = np.random.default_rng(32)
    radii = geometry_lipschitz_radii(robot)
    k_geom = {g: float(np.linalg.norm(radii[g])) for g in range(len(radii))}
    k_all = fk_lipschitz_constant(robot)
    hulls = _hull_points(robot, rng)
    worst, worst_global = 0.0, 0.0
    q = _uniform(robot, rng, 150)
    # Short steps (where the Jacobian bound is nearly reached) and long ones across the box.
    scale = np.where(rng.random(150) < 0.5, 0.02, 1.0)[:, None]
    q1 = np.clip(q + scale * rng.normal(size=q.shape) * (robot.upper - robot.lower),
                 robot.lower, robot.upper)  # fmt: skip
    for a, b in zip(q, q1, strict=True):
        step = float(np.linalg.norm(b - a))
        for (g, _, _), pa, pb in zip(hulls, _world_points(robot, a, hulls),
                                          _world_points(robot, b, hulls), strict=True):  # fmt: skip
            moved = float(np.max(np.linalg.norm(pb - pa, axis=1)))
            assert moved <= k_geom[g] * step * (1 + 1e-12) + 1e-12, (g, moved, k_geom[g] * step)
            assert moved <= k_all * step * (1 + 1e-12) + 1e-12
            worst = max(worst, moved / (k_geom[g] * step))
            worst_global = max(worst_global, moved / (k_all * step))
    # One joint at a time: column j alone bounds the step, |Δp| <= r_gj |Δq_j| (r_gj = 1 for a
    # prismatic joint, the travel of prismatic joints below a revolute one in its r_gj).
    worst_col = 0.0
    for a in _uniform(robot, rng, 40):
        pa = _world_points(robot, a, hulls)
        for j in range(robot.dim):
            b = a.copy()
            b[j] = rng.uniform(robot.lower[j], robot.upper[j])
            for (g, _, _), p0, p1 in zip(hulls, pa, _world_points(robot, b, hulls), strict=True):
                moved = float(np.max(np.linalg.norm(p1 - p0, axis=1)))
                bound = radii[g, j] * abs(b[j] - a[j])
                assert moved <= bound * (1 + 1e-12) + 1e-12, (g, j, moved, bound)
                if bound > 0:
                    worst_col = max(worst_col, moved / bound)
    print(f"\n{name}: largest |Δp| / (K_g |Δq|) = {worst:.3f}, / (K |Δq|) = {worst_global:.3f}, "
          f"one joint |Δp| / (r_gj |Δq_j|) = {worst_col:.3f}")  # fmt: skip
    assert worst > 0.3  # 0.47 (synthetic) and 0.40 (Fetch) with these seeds: not vacuous


@pytest.mark.parametrize("name", ["synthetic", "fetch"])
def test_sampled_jacobian_never_exceeds_k(request, name):
    """The generic K (joint placements, prismatic travel, hull radii) bounds the point
    Jacobians of a robot with prismatic joints, over the joint box."""
    robot = _robot(request, name)
    k = fk_lipschitz_constant(robot)
    sigma = sampled_jacobian_norm(robot, n_configurations=150, seed=3)
    print(f"\n{name}: max sampled sigma = {sigma:.4f}, K = {k:.4f}, ratio = {sigma / k:.3f}")
    assert 0.3 * k < sigma <= k


@pytest.mark.parametrize("name", ["synthetic", "fetch"])
def test_task_distance_changes_no_faster_than_k(request, name):
    """|Δd_τ| <= K ‖Δq‖ for the exact Coal distance (self pairs included), mixed steps."""
    robot = _robot(request, name)
    scene = synthetic_scene() if name == "synthetic" else fetch_scene()
    exact = ExactDistance(robot, scene)
    k = fk_lipschitz_constant(robot)
    rng = np.random.default_rng(33)
    q = _uniform(robot, rng, 150)
    q1 = np.clip(q + 0.05 * rng.normal(size=q.shape), robot.lower, robot.upper)
    d0, d1 = exact.task_distances(q), exact.task_distances(q1)
    # 1e-5: Coal's GJK tolerance on meshes (1e-6) on each side, with room.
    assert np.all(np.abs(d1 - d0) <= k * np.linalg.norm(q1 - q, axis=1) + 1e-5)


# ------------------------------------------------------------------------ per-ball bounds
def _domain(request, name, cache={}):  # noqa: B006 - module-level memo of built domains
    if name not in cache:
        robot = _robot(request, name)
        scene = synthetic_scene() if name == "synthetic" else fetch_scene()
        cache[name] = SphereCoverDomain(robot, scene)
    return cache[name]


# The same Pinocchio reference as the sphere-cover domain's tests.
_ball_centres_and_jacobians = _ball_jacobians


_DOMAIN_CASES = ["synthetic", pytest.param("fetch", marks=pytest.mark.slow)]


@pytest.mark.parametrize("name", _DOMAIN_CASES)
def test_ball_lipschitz_constants_bound_jacobians_and_displacements(request, name):
    """ρ_{j,s} bounds each Jacobian column of each ball centre, K_s its Jacobian and its finite
    displacement, K_st each self pair's gap, over the joint box (the prismatic travel of the
    limits enters the revolute bounds)."""
    dom = _domain(request, name)
    robot = dom.robot
    rng = np.random.default_rng(34)
    q = _uniform(robot, rng, 120)
    q1 = np.clip(q + 0.05 * rng.normal(size=q.shape), robot.lower, robot.upper)
    ratios, pair_ratio = [], 0.0
    for a, b in zip(q, q1, strict=True):
        centres, jacs = _ball_centres_and_jacobians(dom, a)
        centres1, _ = _ball_centres_and_jacobians(dom, b)
        step = float(np.linalg.norm(b - a))
        for g, c0, c1, jac in zip(dom.groups, centres, centres1, jacs, strict=True):
            if not g.moving:
                continue
            sigma = np.linalg.norm(jac, 2, axis=(1, 2))
            moved = np.linalg.norm(c1 - c0, axis=1)
            # Column by column: ρ_{j,s} bounds joint j's share (1 for a prismatic joint), the
            # statement of axis_distance_bounds that K_s = ‖ρ_s‖ rests on.
            columns = np.linalg.norm(jac, axis=1)  # (k, n), packed joints in planning order
            assert np.all(columns <= g.rho * (1 + 1e-9) + 1e-12), (g.body, np.max(columns - g.rho))
            assert np.all(sigma <= g.lipschitz * (1 + 1e-9)), (g.body, np.max(sigma / g.lipschitz))
            assert np.all(moved <= g.lipschitz * step * (1 + 1e-9) + 1e-12)
            ratios.append(sigma / g.lipschitz)
        for p, (ga, gb) in enumerate(dom.pairs):
            k = dom.pair_lipschitz(p)
            gap0 = np.linalg.norm(centres[ga][:, None] - centres[gb][None], axis=2)
            gap1 = np.linalg.norm(centres1[ga][:, None] - centres1[gb][None], axis=2)
            assert np.all(np.abs(gap1 - gap0) <= k * step * (1 + 1e-9) + 1e-12), dom.pairs[p]
            if step > 0:
                pair_ratio = max(pair_ratio, float(np.max(np.abs(gap1 - gap0) / (k * step))))
    ratios = np.concatenate(ratios)
    print(f"\n{name}: σ_max(J_c)/K_s max {ratios.max():.3f}, median {np.median(ratios):.3f}; "
          f"pairs |Δd_st|/(K_st |Δq|) max {pair_ratio:.3f}")  # fmt: skip
    assert ratios.max() > 0.5


def _in_ball_and_box(robot, rng, centre, radius, n_in, n_on):
    """Points inside the ball B(centre, radius) (n_in uniform, n_on just inside the sphere) that
    lie in the joint box."""
    dirs = rng.normal(size=(n_in + n_on, robot.dim))
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    scale = np.concatenate([radius * rng.random(n_in) ** (1.0 / robot.dim),
                            np.full(n_on, radius * (1 - 1e-9))])  # fmt: skip
    pts = centre + dirs * scale[:, None]
    keep = np.all((pts >= robot.lower) & (pts <= robot.upper), axis=1)
    return pts[keep]


@pytest.mark.parametrize("name", _DOMAIN_CASES)
@pytest.mark.parametrize("distance", ["spheres", "lipschitz"])
def test_configurations_in_the_certified_ball_are_collision_free(request, name, distance):
    """What the planner relies on: every configuration of the joint box within clearance(q) of
    q is free by exact Coal (self pairs included), for the sphere-cover clearance and the exact
    Lipschitz one; and balls ten times larger do reach collisions (the check has teeth)."""
    dom = _domain(request, name)
    robot = dom.robot
    exact = ExactDistance(robot, dom.scene)
    clearance = dom.clearance if distance == "spheres" else exact.clearances
    rng = np.random.default_rng(35)
    pool = _uniform(robot, rng, 1500)
    clear = clearance(pool)
    pool, clear = pool[clear > 0], clear[clear > 0]
    order = np.argsort(clear)
    n = 120
    pick = np.concatenate([order[: n // 2], rng.choice(order[n // 2 :], n - n // 2,
                                                       replace=False)])  # fmt: skip
    centres, radii = pool[pick], clear[pick]
    assert np.all(exact.task_distances(centres) > 0)
    points = np.vstack([_in_ball_and_box(robot, rng, c, r, 3, 3)
                        for c, r in zip(centres, radii, strict=True)])  # fmt: skip
    assert len(points) > 3 * n
    d = exact.task_distances(points)
    assert np.all(d > 0), f"{np.sum(d <= 0)} configurations in certified balls collide"
    near = np.argsort(radii)[: n // 2]
    wide = np.vstack([_in_ball_and_box(robot, rng, centres[i], 10 * radii[i], 0, 4)
                      for i in near])  # fmt: skip
    assert np.any(exact.task_distances(wide) <= 0)
    print(f"\n{name}/{distance}: {len(centres)} balls, clearance median {np.median(radii):.4f} "
          f"(min {radii.min():.5f}), {len(points)} points checked")  # fmt: skip

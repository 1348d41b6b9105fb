"""Point-cloud obstacles in the sphere-cover clearance, in the exact distance and in planning.

The compiled distance of a cloud is the brute-force minimum over its points (per cover ball),
it stays within the sampling gap of the box the cloud was sampled from, its memo gives the
bits of a fresh call, and the exact distance is Coal's minimum over every ball of the cloud.
A cloud of a table blocks the straight path the way the table does.
"""

from __future__ import annotations

import coal
import numpy as np
import pytest
from scipy.spatial import cKDTree

from wosmanip.domains.spheres import SphereCoverDomain
from wosmanip.robot import ROBOTS_DIR, ExactDistance, load_robot
from wosmanip.scene import Obstacle, Scene, load_motion_request, load_scene
from wosmanip.scene.sampling import scene_as_points, surface_points

SPACING = 0.01
S2 = float(np.sqrt(0.5))


@pytest.fixture(scope="module")
def panda():
    return load_robot("panda")


@pytest.fixture(scope="module")
def box_and_cloud():
    """A box in reach of the Panda, and its surface sampled every SPACING, with a small radius."""
    box = Obstacle("crate", "box", position=(0.45, 0.1, 0.25), half_extents=(0.08, 0.15, 0.12),
                   orientation=(0.0, 0.0, np.sin(0.25), np.cos(0.25)))  # fmt: skip
    pts = surface_points(box, SPACING)
    return Scene((box,)), Scene((Obstacle("crate", "points", cloud=pts),)), pts


@pytest.fixture(scope="module")
def domains(panda, box_and_cloud):
    box, cloud, _ = box_and_cloud
    return (SphereCoverDomain(panda, box, self_collision=False),
            SphereCoverDomain(panda, cloud, self_collision=False))  # fmt: skip


def _configurations(robot, n, seed):
    rng = np.random.default_rng(seed)
    return rng.uniform(robot.lower, robot.upper, size=(n, robot.dim))


def _near(domain, robot, n, seed, width=0.05):
    q = _configurations(robot, 20 * n, seed)
    d = domain.task_distance(q, constant=False)
    return q[np.abs(d) < width][:n]


def test_cloud_distance_is_the_brute_force_minimum_per_ball(panda, domains, box_and_cloud):
    """task distance = min over moving cover balls s of (min_p |c_s - p| - r_s) - margin,
    near contact and away from it."""
    _, dom = domains
    pts = box_and_cloud[2]
    tree = cKDTree(pts)
    radii = np.concatenate([g.radii for g in dom.groups])
    moving = np.concatenate([np.full(len(g.radii), g.moving) for g in dom.groups])
    q = np.vstack([_configurations(panda, 40, 1), _near(dom, panda, 40, 2)])
    got = dom.task_distance(q, constant=False)
    brute = []
    for x in q:
        c = dom.ball_centres(x)[moving]
        brute.append(np.min(tree.query(c)[0] - radii[moving]) - dom.margin)
    assert np.sum(np.abs(got) < 0.05) >= 20
    np.testing.assert_allclose(got, brute, rtol=0, atol=1e-12)


def test_cloud_clearance_is_within_the_sampling_gap_of_the_box(panda, domains):
    """Points on the box's surface are no nearer than the box; while the box is clear they are
    at most the gap farther (spacing / √2): the same holds for every ball's distance, hence
    for the task distance and (scaled by the same weights) never below the box's clearance."""
    box, cloud = domains
    q = np.vstack([_configurations(panda, 200, 3), _near(box, panda, 100, 4)])
    d_box = box.task_distance(q, constant=False)
    d_cloud = cloud.task_distance(q, constant=False)
    assert np.all(d_cloud >= d_box - 1e-12)
    free = d_box > 0
    assert free.sum() > 50 and np.sum(d_box[free] < 0.05) > 10
    assert np.all(d_cloud[free] <= d_box[free] + SPACING * S2 + 1e-12)
    assert np.all(cloud.clearance(q) >= box.clearance(q) - 1e-12)


def test_the_cloud_memo_gives_the_fresh_distance(panda, box_and_cloud):
    """A walk's memo (after its point) answers with the bits of a fresh call along walk paths
    that end near the cloud, self pairs included; the shared data is never written."""
    dom = SphereCoverDomain(panda, box_and_cloud[1])
    compiled = dom.compiled
    assert compiled.memo > 0
    shared = compiled.data.copy()
    rng = np.random.default_rng(9)
    starts = _near(dom, panda, 12, 5, width=0.2)
    starts = starts[dom.clearance(starts) > 0.02]
    assert len(starts) >= 5
    for x0 in starts:
        pts = [x0]
        for _ in range(40):
            r = float(dom.clearance(pts[-1][None])[0])
            if r < 1e-4:
                break
            u = rng.standard_normal(dom.dim)
            pts.append(pts[-1] + min(r, 0.3) * u / np.linalg.norm(u))
        pts = np.array(pts)
        fresh = dom.clearance(pts)
        memo, got = np.zeros(compiled.memo), []
        for k, x in enumerate(pts):
            memo[-1] = np.inf if k == 0 else float(np.linalg.norm(x - pts[k - 1]))
            xm = np.concatenate([x, memo])
            got.append(compiled.fn(xm, compiled.data))
            memo[:] = xm[len(x) :]
        np.testing.assert_array_equal(got, fresh)
    np.testing.assert_array_equal(compiled.data, shared)


def test_exact_distance_is_coal_over_every_ball_of_the_cloud(panda):
    """``ExactDistance`` against a cloud: Coal's minimum over a sphere per point (brute force,
    every geometry against every point), with the closest points of that pair."""
    rng = np.random.default_rng(11)
    pts = rng.normal(size=(300, 3)) * [0.15, 0.3, 0.2] + [0.45, 0.0, 0.4]
    radius = 0.01
    scene = Scene((Obstacle("pc", "points", cloud=pts, point_radius=radius),))
    exact = ExactDistance(panda, scene, self_collision=False)
    req = coal.DistanceRequest()
    req.enable_signed_distance = True
    res = coal.DistanceResult()
    sphere = coal.Sphere(radius)
    pool = _configurations(panda, 400, 12)
    d = np.array([exact.task_distance(q) for q in pool])
    # Near contact (where the candidate search is tightest) and in contact, and a few others.
    near, contact, far = pool[(d > 0) & (d < 0.02)][:4], pool[d < 0][:3], pool[d > 0.05][:2]
    assert (len(near), len(contact)) == (4, 3) and len(far) >= 1
    qs = np.vstack([near, contact, far])
    for q in qs:
        data = panda.geometry_data(q)
        brute = np.inf
        for i, g in enumerate(panda.collision_model.geometryObjects):
            m = data.oMg[i]
            tf = coal.Transform3s(np.asarray(m.rotation), np.asarray(m.translation))
            for p in pts:
                res.clear()
                d = coal.distance(g.geometry, tf, sphere, coal.Transform3s(np.eye(3), p), req, res)
                brute = min(brute, d)
        got = exact.closest(q)
        assert got.distance == brute and got.second == "pc"
        (w,) = exact.witnesses(q, 0.0)
        assert w.distance == brute
        assert np.linalg.norm(w.point_first - w.point_second) == pytest.approx(abs(brute), abs=1e-9)


@pytest.mark.slow
def test_a_cloud_of_the_table_blocks_the_straight_path(panda, tmp_path):
    """The request of robots/scenes whose straight line dips 8 cm into the table: with the
    table given as points on its surface, verify rejects the straight line and the planner goes
    around it with a certified path that verifies against the points."""
    from wosmanip.planning import RobotProblem, plan_robot, settings_for
    from wosmanip.verify import verify_waypoints

    table = load_scene(ROBOTS_DIR / "scenes" / "table.yaml")
    cloud = scene_as_points(table, SPACING)
    np.save(tmp_path / "table.npy", cloud.obstacles[0].points())
    (tmp_path / "scene.yaml").write_text(
        "obstacles:\n  - {name: table, type: points, file: table.npy}\n"
    )
    scene = load_scene(tmp_path / "scene.yaml")
    request = load_motion_request(ROBOTS_DIR / "scenes" / "panda_request.yaml")
    start, goals = request.to_vectors(panda.planning_joints, ignore=panda.locked)
    straight = np.linspace(start, goals[0], 50)
    report = verify_waypoints(panda, scene, straight)
    assert not report.ok and report.problems
    problem = RobotProblem(robot=panda, scene=scene, scene_path=tmp_path / "scene.yaml",
                           start=start, goals=goals)  # fmt: skip
    st = settings_for(panda, {"time_budget": 120.0})  # ``wosmanip plan``'s defaults
    result = plan_robot(problem, goal_model=st.goal_model, goal_radius=st.goal_radius,
                        walk=st.walk, planner=st.planner)  # fmt: skip
    assert result.success and result.certified, result.reason
    assert verify_waypoints(panda, scene, result.waypoints).ok
    exact = ExactDistance(panda, scene)
    bound = np.array([exact.clearance(q) for q in result.waypoints])
    assert np.all(result.safe_radii <= bound + 1e-12)


def test_the_nearest_point_to_any_probe_is_the_least_of_each_probes_nearest(box_and_cloud):
    """``nearest_point`` (probes searched in the order of their grid bounds, each below the
    best so far) gives the least of ``nearest_points``' distances to the bit, with a point at
    that distance, for probe sets near the cloud, inside its box, and far from it."""
    from wosmanip.robot._cloud_kernels import nearest_point, nearest_points
    from wosmanip.scene.cloud_tree import pack_cloud

    _, _, pts = box_and_cloud
    block = pack_cloud(pts)
    order = block[int(block[3]) :][: 3 * len(pts)].reshape(-1, 3)  # the points in tree order
    rng = np.random.default_rng(7)
    centre = pts.mean(axis=0)
    for spread, offset in ((0.02, 0.0), (0.1, 0.0), (0.05, 0.3), (0.2, 2.0)):
        for _ in range(50):
            probes = centre + offset + rng.normal(size=(16, 3)) * spread
            dist, _ = nearest_points(block, probes)
            d, k = nearest_point(block, probes)
            assert d == dist.min()
            assert np.min(np.linalg.norm(probes - order[k], axis=1)) == pytest.approx(d, rel=1e-12)


def test_placed_bounds_are_the_box_row_aabb_and_dop_of_the_placed_geometry():
    """``placed_bounds`` (compiled) gives, at random placements, the packed box row that
    ``scene.sdf`` packs for the local box, a world AABB that holds every vertex of the placed
    box, and the world DOP half-spaces u·x <= s + u·t with u = R·u_local, each holding the
    placed vertices with one of them on its plane."""
    from scipy.spatial.transform import Rotation

    from wosmanip.robot._cloud_kernels import placed_bounds
    from wosmanip.robot.cloud_distance import _DOP_DIRS
    from wosmanip.scene.sdf import BOX, _row

    rng = np.random.default_rng(11)
    verts = rng.normal(size=(40, 3)) * (0.05, 0.02, 0.12) + (0.01, -0.02, 0.03)
    mid = 0.5 * (verts.min(axis=0) + verts.max(axis=0))
    half = 0.5 * (verts.max(axis=0) - verts.min(axis=0))
    support = (verts @ _DOP_DIRS.T).max(axis=0)
    corners = mid + half * np.array(list(np.ndindex(2, 2, 2))) * 2 - half
    for k in range(20):
        rot = np.ascontiguousarray(Rotation.random(random_state=k).as_matrix())
        trans = rng.uniform(-1, 1, 3)
        row, lo, hi, dirs, offs = placed_bounds(rot, trans, mid, half, 0.0, _DOP_DIRS, support)
        np.testing.assert_allclose(row, _row(BOX, trans + rot @ mid, rot, *half), atol=1e-15)
        world = corners @ rot.T + trans
        assert np.all(world >= lo - 1e-12) and np.all(world <= hi + 1e-12)
        assert np.allclose(lo, world.min(axis=0)) and np.allclose(hi, world.max(axis=0))
        np.testing.assert_allclose(dirs, _DOP_DIRS @ rot.T, atol=1e-15)
        placed = verts @ rot.T + trans
        gaps = offs[None, :] - placed @ dirs.T  # >= 0 inside each half-space, 0 on its plane
        assert gaps.min() > -1e-12 and np.allclose(gaps.min(axis=0), 0.0, atol=1e-12)

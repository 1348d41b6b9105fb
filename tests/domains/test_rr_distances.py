"""The RR validation experiment's two C-space distances: IK points and Lipschitz (Coal + compiled).

Also the scene format they read the obstacle from.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from scipy.spatial import cKDTree

import wosmanip as w
from wosmanip.domains.ik_points import IKPointsDomain, rr_collision_curve, rr_collision_pieces
from wosmanip.domains.lipschitz import LipschitzDomain, planar_chain
from wosmanip.errors import InvalidInputError
from wosmanip.robot import ROBOTS_DIR, load_robot, task_distance, task_distances
from wosmanip.scene import Obstacle, Scene, load_scene

OBSTACLE = np.array([0.0, 1.3, 0.0])
#: Tip on the obstacle: 1 + 1 + 2 cos q2 = 1.69.
Q2_END = float(np.arccos(-0.155))


@pytest.fixture(scope="module")
def robot():
    return load_robot("rr")


@pytest.fixture(scope="module")
def scene():
    return load_scene(ROBOTS_DIR / "rr_scene.yaml")


@pytest.fixture(scope="module")
def ik(robot, scene):
    return IKPointsDomain.from_robot(robot, scene)


@pytest.fixture(scope="module")
def dense(ik):
    return ik.collision_curve(40_000)


@pytest.fixture(scope="module")
def lipschitz(robot, scene):
    return LipschitzDomain(robot, scene)


@pytest.fixture(scope="module")
def samples(robot):
    """Random configurations in the joint box, plus some on and near the collision curve."""
    rng = np.random.default_rng(7)
    q = rng.uniform(robot.lower, robot.upper, size=(3000, 2))
    near = rr_collision_curve(n_points=500) + rng.normal(scale=0.02, size=(500, 2))
    return np.vstack([q, np.clip(near, robot.lower, robot.upper)])


def _point_segment_distance(p, a, b):
    u = b - a
    t = np.clip(np.dot(p - a, u) / np.dot(u, u), 0.0, 1.0)
    return float(np.linalg.norm(p - (a + t * u)))


# ----------------------------------------------------------------------------------- scene format
def test_rr_scene_is_the_papers_point_obstacle(scene):
    """The experiment's obstacle: a point (sphere of radius 0) at (0, 1.3, 0)."""
    assert scene.name == "rr_point_obstacle" and len(scene) == 1
    obs = scene.obstacles[0]
    assert (obs.type, obs.radius, obs.position) == ("sphere", 0.0, (0.0, 1.3, 0.0))
    np.testing.assert_array_equal(scene.spheres(), [[0.0, 1.3, 0.0, 0.0]])


def _write(tmp_path, text):
    path = tmp_path / "scene.yaml"
    path.write_text(text)
    return path


@pytest.mark.parametrize(
    ("body", "field", "words"),
    [
        (
            "obstacles:\n  - {name: a, type: sphere, position: [0, 0, 0]}\n",
            "radius",
            ["'a'", "radius"],
        ),
        ("obstacles:\n  - {name: a, radius: 1, position: [0, 0, 0]}\n", "type", ["obstacles[0]"]),
        (
            "obstacles:\n  - {name: b, type: torus, radius: 1, position: [0, 0, 0]}\n",
            "type",
            ["'torus'", "sphere", "box", "capsule", "cylinder"],
        ),
        ("obstacles:\n  - {name: a, type: sphere, radius: 1}\n", "position", ["'a'"]),
        (
            "obstacles:\n  - {name: a, type: sphere, radius: -1, position: [0, 0, 0]}\n",
            "radius",
            [">= 0"],
        ),
        (
            "obstacles:\n  - {name: a, type: sphere, radius: 1, position: [0, 0]}\n",
            "position",
            ["3 finite"],
        ),
        (
            "obstacles:\n  - {name: a, type: box, size: [1, 1, 1], radius: 1, position: [0, 0, 0]}\n",
            "radius",
            ["unknown field", "half_extents"],
        ),
        (
            "obstacles:\n  - {name: a, type: box, position: [0, 0, 0]}\n",
            "half_extents",
            ["'half_extents' or 'size'"],
        ),
        (
            "obstacles:\n  - {name: a, type: sphere, radius: 1, position: [0, 0, 0],"
            " orientation: [0, 0, 0, 0]}\n",
            "orientation",
            ["nonzero quaternion"],
        ),
        (
            "obstacles:\n  - {name: a, type: sphere, radius: 1, position: [0, 0, 0]}\n"
            "  - {name: a, type: sphere, radius: 1, position: [1, 0, 0]}\n",
            "obstacles",
            ["unique"],
        ),
        (
            "obstacle:\n  - {name: a, type: sphere, radius: 1, position: [0, 0, 0]}\n",
            "obstacle",
            ["unknown top-level"],
        ),
        ("name: x\n", "obstacles", ["missing required field 'obstacles'"]),
    ],
)
def test_load_scene_errors_name_the_file_entry_and_field(tmp_path, body, field, words):
    """A malformed scene must point at the file, the entry and the field to fix."""
    path = _write(tmp_path, body)
    with pytest.raises(InvalidInputError) as err:
        load_scene(path)
    msg = str(err.value)
    assert str(path) in msg
    assert err.value.name == field
    for word in words:
        assert word in msg


def test_load_scene_bad_yaml_names_the_file_and_line(tmp_path):
    """A YAML syntax error must say where, not just that parsing failed."""
    path = _write(tmp_path, "obstacles:\n  - {name: a, type: sphere\n  radius: [1\n")
    with pytest.raises(InvalidInputError, match=r"scene\.yaml: invalid YAML at line \d+"):
        load_scene(path)


def test_load_scene_unreadable_file_is_an_input_error(tmp_path):
    """A missing file is the caller's error and must name the path."""
    with pytest.raises(InvalidInputError, match=r"nothere\.yaml"):
        load_scene(tmp_path / "nothere.yaml")


def test_scene_obstacles_become_coal_objects_at_their_pose(tmp_path):
    """Sizes and the [x, y, z, w] quaternion must reach Coal as written."""
    s = np.sqrt(0.5)
    path = _write(
        tmp_path,
        f"""
obstacles:
  - {{name: bar, type: box, half_extents: [1.0, 0.1, 0.1], position: [0, 0, 0],
     orientation: [0, 0, {s}, {s}]}}
  - {{name: rod, type: capsule, radius: 0.1, length: 2.0, position: [5, 0, 0]}}
  - {{name: can, type: cylinder, radius: 0.5, length: 1.0, position: [0, 5, 0]}}
  - {{name: cube, type: box, size: [2, 2, 2], position: [0, 0, 5]}}
""",
    )
    scene = load_scene(path)
    probe = Scene((Obstacle("p", "sphere", position=(0.5, 0.0, 0.0), radius=0.0),))
    import coal

    def dist(i, point):
        geom, tf = scene.geometries()[i]
        return coal.distance(
            geom,
            tf,
            coal.Sphere(0.0),
            coal.Transform3s(np.eye(3), np.asarray(point, float)),
            coal.DistanceRequest(),
            coal.DistanceResult(),
        )

    # Rotated 90° about z the bar lies along y: (0.5, 0, 0) is 0.4 from it, not inside.
    assert dist(0, probe.obstacles[0].position) == pytest.approx(0.4, abs=1e-9)
    assert dist(1, (5.0, 0.0, 1.5)) == pytest.approx(0.4, abs=1e-9)  # capsule tip at z = 1.1
    assert dist(2, (0.0, 6.0, 0.0)) == pytest.approx(0.5, abs=1e-6)
    assert dist(3, (0.0, 0.0, 7.0)) == pytest.approx(1.0, abs=1e-6)
    assert len(scene.collision_objects()) == 4
    with pytest.raises(InvalidInputError, match="not spheres"):
        scene.spheres()


# ---------------------------------------------------------------------------------- IK points
def test_ik_curve_endpoints_are_straight_arm_and_tip_contact(ik):
    """The curve inside the box runs from q2 = 0 (arm straight up) to the tip touching (s = 1)."""
    assert ik.piece_sizes == (200,)
    np.testing.assert_allclose(ik.points[0], [np.pi / 2, 0.0], atol=1e-12)
    q1_end = np.pi / 2 - Q2_END / 2  # equal unit links: the elbow triangle is isosceles
    np.testing.assert_allclose(ik.points[-1], [q1_end, Q2_END], atol=1e-12)
    print(f"IK curve endpoints: {ik.points[0].tolist()} -> {ik.points[-1].tolist()}")


def test_every_ik_point_is_in_collision_by_pinocchio_fk(robot, ik):
    """An IK point off the collision set would make the distance meaningless (independent check)."""
    worst = 0.0
    for q in ik.points:
        base, elbow = robot.joint_positions(q)
        tip = robot.frame_positions(q, "tip")
        d = min(
            _point_segment_distance(OBSTACLE, base, elbow),
            _point_segment_distance(OBSTACLE, elbow, tip),
        )
        worst = max(worst, d)
    assert worst < 1e-12


def test_ik_points_are_equally_spaced_in_arc_length(ik):
    """The spacing guides the choice of ε; report it against the paper's 0.017-0.0235."""
    gaps = ik.spacing
    print(
        f"IK spacing (box q2 >= 0, 200 points): min {gaps.min():.6f}, max {gaps.max():.6f}, "
        f"arc step {ik.arc_step:.6f}; paper: 0.017-0.0235"
    )
    assert gaps.max() - gaps.min() < 1e-5 * gaps.mean()  # chord vs arc: curvature ~ h²/24
    assert gaps.max() <= ik.arc_step  # a chord never exceeds its arc
    assert ik.arc_step * 199 == pytest.approx(1.97459, abs=1e-4)  # curve length [rad]


def test_both_elbow_branches_give_the_papers_spacing():
    """With q2 < 0 allowed the curve doubles and the spacing lands in the paper's range, which
    suggests the paper sampled both elbow branches (our q2 ≥ 0 bound is a reconstruction)."""
    both = IKPointsDomain(lower=(-np.pi / 2, -np.pi))
    gaps = both.spacing
    print(f"IK spacing (both branches, 200 points): min {gaps.min():.6f}, max {gaps.max():.6f}")
    assert both.piece_sizes == (200,)
    assert 0.017 <= gaps.min() and gaps.max() <= 0.0235
    np.testing.assert_allclose(both.points[0], [np.pi / 2 + Q2_END / 2, -Q2_END], atol=1e-12)


def test_ik_clearance_is_within_the_spacing_of_the_dense_curve_distance(ik, dense, samples):
    """200 points stand in for the curve: the error must stay below one point spacing."""
    assert len(dense) >= 20_000
    d_dense = cKDTree(dense).query(samples)[0]
    d_ik = ik.clearance(samples)
    h = ik.spacing.max()
    # Both point sets lie on the curve, each within half its spacing (arc) of any curve point.
    h_dense = np.max(np.linalg.norm(np.diff(dense, axis=0), axis=1))
    assert np.all(d_ik >= d_dense - 0.5 * h_dense * (1 + 1e-6))
    assert np.all(d_ik <= d_dense + 0.5 * h * (1 + 1e-5))
    assert np.max(d_ik - d_dense) > 0.1 * h  # near the curve the gap is real


def test_conservative_ik_clearance_never_exceeds_curve_distance(dense, samples):
    """conservative=True must turn the paper's estimate into a certified lower bound."""
    cons = IKPointsDomain(conservative=True)
    d_dense = cKDTree(dense).query(samples)[0]
    # The true distance is at least d_dense minus half the dense spacing.
    slack = 0.5 * np.max(np.linalg.norm(np.diff(dense, axis=0), axis=1)) * (1 + 1e-6)
    assert np.all(cons.clearance(samples) <= d_dense - slack)
    assert np.max(cons.clearance(samples) - (d_dense - slack)) > -0.01  # still a useful bound
    assert cons.margin == pytest.approx(0.5 * cons.arc_step, rel=1e-6)


def _probes(dom, rng, n_random=100_000, n_near=50_000, n_ties=50_000):
    """Queries where a wrong candidate list would show: uniform in and around the box, on the grid
    lines and one ulp either side, near the points, and where the bisector of two Delaunay
    neighbours (a tie between them) crosses a grid line, one ulp either side too."""
    from scipy.spatial import Delaunay

    lo, hi = dom.lower, dom.upper
    cells = max(dom.cells, 1)
    lines = [lo[a] + np.arange(cells + 1) * (hi[a] - lo[a]) / cells for a in range(2)]
    grid = np.stack(np.meshgrid(*lines, indexing="ij"), axis=-1).reshape(-1, 2)
    n = len(dom.points)
    i, j = np.arange(n - 1), np.arange(1, n)
    if n >= 3:
        ptr, idx = Delaunay(dom.points, qhull_options="QJ").vertex_neighbor_vertices
        i, j = np.concatenate([i, np.repeat(np.arange(n), np.diff(ptr))]), np.concatenate([j, idx])
    pi, pj = dom.points[i], dom.points[j]
    mid, perp = 0.5 * (pi + pj), (pj - pi)[:, ::-1] * [-1.0, 1.0]
    ties = []
    for a in range(2):  # the bisector mid + t·perp meets the grid line q_a = c at t
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (lines[a][None, :] - mid[:, a, None]) / perp[:, a, None]
            q = mid[:, None, :] + t[..., None] * perp[:, None, :]
        q = q[np.isfinite(t)]
        ties.append(q[np.all((q >= lo) & (q <= hi), axis=1)])
    ties = np.vstack(ties)
    ties = ties[rng.choice(len(ties), min(n_ties, len(ties)), replace=False)]
    near = dom.points[rng.integers(0, len(dom.points), n_near)]
    return np.vstack([
        rng.uniform(lo - 0.5, hi + 0.5, size=(n_random, 2)),
        grid, np.nextafter(grid, np.inf), np.nextafter(grid, -np.inf),
        near + rng.normal(scale=0.01, size=near.shape),
        ties, np.nextafter(ties, np.inf), np.nextafter(ties, -np.inf),
        np.column_stack([np.nextafter(ties[:, 0], np.inf), np.nextafter(ties[:, 1], -np.inf)]),
    ])  # fmt: skip


@pytest.mark.parametrize("obstacle", [(0.0, 1.3), (0.0, 0.6)])
@pytest.mark.parametrize("conservative", [False, True])
def test_cell_list_search_gives_the_scan_of_every_point_bit_for_bit(obstacle, conservative):
    """The grid search must return exactly the brute-force minimum: the paths it makes are the
    paper's, walk for walk. Probed inside and outside the box, on and next to cell edges, near the
    points, and on the ties between neighbouring points, where the nearest one changes."""
    fast = IKPointsDomain(obstacle, conservative=conservative)
    scan = IKPointsDomain(obstacle, conservative=conservative, cells=0)
    assert fast.cells == 256 and fast.compiled.fn is not scan.compiled.fn
    q = _probes(fast, np.random.default_rng(5))
    assert len(q) > 400_000
    np.testing.assert_array_equal(fast.clearance(q), scan.clearance(q))


@pytest.mark.parametrize(
    "kwargs",
    [
        {"n_points": 300, "cells": 64},  # over 256 points: every cell lists coordinates
        {"n_points": 2, "cells": 16},  # too few points for a Delaunay triangulation
        {"cells": 37},  # a grid size that is no power of two
        {"cells": 1},
        {"lower": (-np.pi / 2, -np.pi), "cells": 128},  # both elbow branches
    ],
)
def test_cell_list_search_is_the_scan_for_other_sizes(kwargs):
    """The same bit-for-bit agreement off the default set-up, including the fallback layouts."""
    fast = IKPointsDomain(conservative=True, **kwargs)
    scan = IKPointsDomain(conservative=True, **{**kwargs, "cells": 0})
    q = _probes(fast, np.random.default_rng(6), 20_000, 20_000, 20_000)
    np.testing.assert_array_equal(fast.clearance(q), scan.clearance(q))


def test_cell_lists_hold_few_candidates():
    """The point of the Voronoi lists: most cells hold one to four points, so a query looks at a
    handful, not the ~25-60 that a distance bound alone keeps far from the curve."""
    dom = IKPointsDomain(conservative=True)
    data = dom.compiled.data
    g = 3 + 2 * dom.n_points
    words = data[g + 6 : g + 6 + dom.cells**2]
    assert np.mean(words < 0) < 0.02  # more than six candidates: under 2 % of the cells
    slots = (words[words >= 0].astype(np.int64)[:, None] >> (8 * np.arange(6))) & 0xFF
    count = np.array([len(set(row)) for row in slots])
    print(
        f"candidates per cell: mean {count.mean():.2f}, share with <= 4: {np.mean(count <= 4):.3f}"
    )
    assert count.mean() < 2.5 and np.mean(count <= 4) > 0.95


def test_ik_domain_errors_name_the_bad_setup():
    """Unreachable or degenerate obstacles have no collision curve; say why."""
    with pytest.raises(InvalidInputError, match="out of reach"):
        IKPointsDomain((0.0, 2.5))
    with pytest.raises(InvalidInputError, match="degenerate"):
        IKPointsDomain((1.0, 0.0))
    with pytest.raises(InvalidInputError, match="n_points"):
        IKPointsDomain(n_points=1)
    with pytest.raises(InvalidInputError, match="cells must be an integer >= 0, got -1"):
        IKPointsDomain(cells=-1)


def test_ik_curve_with_a_near_obstacle_includes_link_one():
    """For |p| < l1 link 1 also hits: its line q1 = θ_p must appear, each point in collision."""
    pieces = rr_collision_pieces((0.0, 0.6), n_points=2000)
    assert len(pieces) >= 2
    for pc in pieces:
        for q1, q2 in pc[::50]:
            elbow = np.array([np.cos(q1), np.sin(q1), 0.0])
            tip = elbow + np.array([np.cos(q1 + q2), np.sin(q1 + q2), 0.0])
            p = np.array([0.0, 0.6, 0.0])
            d = min(
                _point_segment_distance(p, np.zeros(3), elbow),
                _point_segment_distance(p, elbow, tip),
            )
            assert d < 1e-9


# ----------------------------------------------------------------------------------- Lipschitz
def test_lipschitz_clearance_never_exceeds_the_cspace_distance(lipschitz, dense, samples):
    """d_τ/K ≤ d_Q is what makes every walk ball obstacle-free (checked against the dense curve)."""
    d_lip = lipschitz.clearance(samples)
    d_dense = cKDTree(dense).query(samples)[0]  # ≥ the true distance (dense ⊂ collision set)
    assert np.all(d_lip <= d_dense + 1e-12)
    ratio = d_lip / np.maximum(d_dense, 1e-300)
    print(f"Lipschitz / C-space distance: median {np.median(ratio):.3f}, max {ratio.max():.3f}")


def test_lipschitz_clearance_is_positive_away_from_the_curve(lipschitz, dense, samples):
    """A zero clearance away from obstacles would stall the walk there."""
    d_dense = cKDTree(dense).query(samples)[0]
    away = d_dense > 1e-3
    assert away.sum() > 3000
    assert np.all(lipschitz.clearance(samples[away]) > 0)


def test_fast_compiled_distance_matches_exact_coal(lipschitz, samples):
    """The engine runs the compiled path; it must never exceed Coal's exact distance."""
    assert lipschitz.compiled is not None and len(samples) >= 2000
    fast = lipschitz.fast_task_distance(samples)
    exact = lipschitz.task_distance(samples)
    assert np.all(fast <= exact + 1e-12)
    assert np.max(np.abs(fast - exact)) < 1e-9
    np.testing.assert_allclose(lipschitz.clearance(samples), exact / np.sqrt(5.0), atol=1e-12)


def test_task_distance_is_the_point_segment_distance(robot, scene):
    """Spot values of d_τ [m]: along -x the tip is √(4 + 1.69) away; straight up it touches."""
    assert task_distance(robot, scene, np.array([np.pi, 0.0])) == pytest.approx(1.3, abs=1e-12)
    assert task_distance(robot, scene, np.array([0.0, np.pi / 2])) == pytest.approx(
        np.hypot(1.0, 0.3), abs=1e-12
    )  # elbow at (1, 0), link 2 up to (1, 1)
    assert task_distance(robot, scene, np.array([np.pi / 2, 0.0])) == pytest.approx(0.0, abs=1e-12)
    q = np.array([[0.0, np.pi / 2], [np.pi, 0.5]])
    np.testing.assert_allclose(
        task_distances(robot, scene, q), [task_distance(robot, scene, x) for x in q]
    )


def test_fast_path_is_conservative_for_thick_links_and_spheres(robot):
    """Cylinder links are measured as capsules, so the fast path may only underestimate."""
    thick = load_robot("rr")  # its own geometry objects: the module's robot stays thin
    for g in thick.collision_model.geometryObjects:
        g.geometry.radius = 0.05
    assert np.all(planar_chain(thick).segments[:, 6] == 0.05)
    scene = Scene(
        (
            Obstacle("a", "sphere", position=(0.0, 1.3, 0.0), radius=0.1),
            Obstacle("b", "sphere", position=(-1.0, -0.5, 0.2), radius=0.2),
        )
    )
    dom = LipschitzDomain(thick, scene)
    q = np.random.default_rng(5).uniform(robot.lower, robot.upper, size=(2000, 2))
    fast, exact = dom.fast_task_distance(q), dom.task_distance(q)
    thin = LipschitzDomain(robot, scene).task_distance(q)
    # Coal did see the radius: a cylinder lies between its axis and its capsule.
    assert np.all((exact <= thin + 1e-9) & (exact >= thin - 0.05 - 1e-9))
    assert np.median(thin - exact) == pytest.approx(0.05, abs=1e-6)
    assert np.all(fast <= exact + 1e-9)
    assert np.max(exact - fast) < 0.05 + 1e-6  # capsule vs cylinder differ by at most the radius


def _chain_fk_distance(chain, spheres, q):
    """Reference for the compiled planar distance: FK of the tree in numpy, then point-segment
    distances less the radii [m]; q (m, n) -> (m,)."""
    out = np.full(len(q), np.inf)
    for r, x in enumerate(q):
        pos, ang = {}, {}
        for i, p in enumerate(chain.parents):
            o, a = (pos[p], ang[p]) if p >= 0 else (np.zeros(3), 0.0)
            rot = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
            pos[i] = o + rot @ chain.offsets[i, :3]
            qi = chain.q_index[i]
            ang[i] = a + chain.offsets[i, 3] + (chain.signs[i] * x[qi] if qi >= 0 else 0.0)
        for seg, j in zip(chain.segments, chain.segment_joint, strict=True):
            o, a = (pos[j], ang[j]) if j >= 0 else (np.zeros(3), 0.0)
            rot = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
            pa, pb = o + rot @ seg[:3], o + rot @ seg[3:6]
            for c in spheres:
                d = (
                    _point_segment_distance(c[:3], pa, pb)
                    if np.any(pa != pb)
                    else np.linalg.norm(c[:3] - pa)
                )
                out[r] = min(out[r], d - seg[6] - c[3])
    return out


def test_serial_chain_kernel_is_the_general_one_bit_for_bit(robot, scene):
    """A serial chain gets the allocation-free kernel (one running frame); it must give the
    general kernel's values exactly, and both the FK of the tree. Covers the RR arm, a segment
    fixed to the world, a locked joint, a second root, unsorted segments, and a branching tree
    (which keeps the general kernel)."""
    from wosmanip.domains.base import CompiledDistance, batched
    from wosmanip.domains.lipschitz import (
        PlanarChain,
        _planar_chain_distance,
        _serial_chain_distance,
    )

    rr = LipschitzDomain(robot, scene)
    assert rr.compiled.fn is _serial_chain_distance
    q = np.random.default_rng(2).uniform(-10, 10, size=(20_000, 2))
    general = batched(CompiledDistance(_planar_chain_distance, rr.compiled.data))
    np.testing.assert_array_equal(rr.clearance(q), general(q))

    def chain(parents):
        nj = len(parents)
        rng = np.random.default_rng(len(parents))
        return PlanarChain(
            parents=np.array(parents), q_index=np.array([0, -1, 1, 2][:nj]),
            offsets=np.column_stack([rng.normal(size=(nj, 3)), rng.uniform(-1, 1, nj)]),
            signs=np.array([1.0, -1.0, 1.0, -1.0][:nj]),
            segments=np.column_stack([rng.normal(size=(5, 6)), [0.0, 0.05, 0.0, 0.1, 0.0]]),
            segment_joint=np.array([2, -1, 0, nj - 1, 1]),
        )  # fmt: skip

    spheres = np.array([[0.3, 1.2, 0.1, 0.0], [-1.0, 0.4, -0.2, 0.3]])
    q = np.random.default_rng(3).uniform(-4, 4, size=(2000, 3))

    def distance(fn, data):
        return batched(CompiledDistance(fn, data))(q)

    serial, tree = chain([-1, 0, 1, -1]), chain([-1, 0, 0])  # tree: 1 and 2 hang from 0
    assert serial.serial and not tree.serial
    # All segments, then each alone: a minimum could hide a wrong frame of a segment that is
    # never the nearest one.
    for k in [None, 0, 1, 2, 3, 4]:
        keep = slice(None) if k is None else [k]
        part = replace(
            serial, segments=serial.segments[keep], segment_joint=serial.segment_joint[keep]
        )
        data = part.pack(spheres, 2.0)
        fast = distance(_serial_chain_distance, data)
        np.testing.assert_array_equal(fast, distance(_planar_chain_distance, data))
        np.testing.assert_allclose(fast * 2.0, _chain_fk_distance(part, spheres, q), atol=1e-12)
        part = replace(
            tree, segments=tree.segments[keep], segment_joint=tree.segment_joint[keep] % 3
        )
        d = distance(_planar_chain_distance, part.pack(spheres, 2.0))
        np.testing.assert_allclose(d * 2.0, _chain_fk_distance(part, spheres, q), atol=1e-12)


def test_obstacle_built_directly_is_validated_like_a_file_entry():
    """Code-built scenes must not bypass the size checks of the file format."""
    with pytest.raises(InvalidInputError, match="missing"):
        Obstacle("p", "sphere", position=(0.0, 0.0, 0.0))
    with pytest.raises(InvalidInputError, match="not allowed"):
        Obstacle("p", "sphere", radius=0.1, length=1.0)
    with pytest.raises(InvalidInputError, match="'torus'"):
        Obstacle("p", "torus", radius=0.1)
    assert Obstacle("b", "box", half_extents=[1, 2, 3]).half_extents == (1.0, 2.0, 3.0)


def test_lipschitz_domain_falls_back_to_coal_without_a_planar_chain(robot, scene, samples):
    """Robots or scenes the compiled path cannot handle must still get a correct clearance."""
    slow = LipschitzDomain(robot, scene, fast=False)
    assert slow.compiled is None
    boxed = LipschitzDomain(
        robot,
        Scene((Obstacle("b", "box", position=(0.0, 1.3, 0.0), half_extents=(0.1, 0.1, 0.1)),)),
    )
    assert boxed.compiled is None
    np.testing.assert_allclose(
        slow.clearance(samples[:200]),
        LipschitzDomain(robot, scene).clearance(samples[:200]),
        atol=1e-12,
    )
    assert planar_chain(load_robot("panda")) is None


def test_engine_accepts_both_domains_with_the_joint_box(robot, scene, ik, lipschitz):
    """Both domains plug into the walk engine; the safe radius is min(clearance, box faces)."""
    q0 = np.array([0.785, 0.8])
    goal = w.GoalBall([2.042, 0.2], 0.05)
    box = robot.joint_box()
    for dom in (ik, lipschitz):
        r = w.safe_radius(dom, q0, goal, box=box)
        assert r == pytest.approx(min(dom.clearance(q0[None])[0], box.face_distance(q0)))
    est = w.estimate(lipschitz, q0, goal, w.WalkSettings(n_walks=2000, eps=0.02), box=box)
    assert est.stats.outcomes["killed"] == 0 and est.stats.outcomes["truncated"] == 0

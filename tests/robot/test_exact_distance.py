"""ExactDistance, the one exact Coal distance of wosmanip, against plain Coal and Pinocchio.

Every skip of ``ExactDistance`` (bounding spheres, mesh hulls, early exit) must leave the minimum
of plain ``coal.distance`` over the measured pairs unchanged, on every subset of pairs that
``SphereCoverDomain`` asks for; and its clearance must never exceed the plain one.
"""

from __future__ import annotations

import coal
import numpy as np
import pinocchio as pin
import pytest

from tests.robot.coal_reference import min_distance, pair_distances, placements
from wosmanip.errors import InvalidInputError
from wosmanip.planning import robot_in_scene
from wosmanip.robot import ROBOTS_DIR, ExactDistance, load_robot
from wosmanip.robot.distance import _hull
from wosmanip.scene import Scene, load_scene

SCENE = ROBOTS_DIR / "mbm" / "panda" / "box" / "scene0001.yaml"
#: Coal's GJK tolerance [m]: meshes and boxes are exact up to it (``wosmanip.robot.distance``).
GJK_TOLERANCE = 1e-6


@pytest.fixture(scope="module")
def scene():
    return load_scene(SCENE)


@pytest.fixture(scope="module")
def panda(scene):
    return robot_in_scene(load_robot("panda"), scene)


@pytest.fixture(scope="module")
def xarm7():
    return load_robot("xarm7")


def _samples(robot, n, seed):
    return np.random.default_rng(seed).uniform(robot.lower, robot.upper, size=(n, robot.dim))


def _collision_pairs(robot):
    return [(int(p.first), int(p.second)) for p in robot.collision_model.collisionPairs]


SUBSETS = {
    "every pair": {},
    "no self pairs": {"self_collision": False},
    "self pairs only": {"geometries": []},
    "some geometries, obstacles and self pairs": {
        "geometries": [0, 3, 5, 8, 12],
        "obstacles": [0, 2, 4],
        "self_pairs": "every third",
    },
}


@pytest.mark.parametrize("subset", SUBSETS)
def test_task_distance_is_the_plain_coal_minimum_over_the_chosen_pairs(panda, scene, subset):
    """The skips are exact: any subset measures the same minimum as calling Coal on its pairs."""
    kwargs = dict(SUBSETS[subset])
    if kwargs.get("self_pairs") == "every third":
        kwargs["self_pairs"] = _collision_pairs(panda)[::3]
    exact = ExactDistance(panda, scene, **kwargs)
    q = _samples(panda, 80, 1)
    ref = min_distance(
        panda,
        scene,
        q,
        geometries=kwargs.get("geometries"),
        obstacles=kwargs.get("obstacles"),
        self_pairs=[] if kwargs.get("self_collision") is False else kwargs.get("self_pairs"),
    )
    assert np.any(ref < 0) and np.any(ref > 0)  # contact and clearance both sampled
    # Equal up to rounding: a pair tied with the minimum to ~1e-16 m may be the one skipped.
    np.testing.assert_allclose(exact.task_distances(q), ref, rtol=0, atol=1e-12)


def test_task_distance_is_pinocchio_compute_distances_with_the_obstacles_added(panda, scene):
    """A second, independent placement: obstacles as universe geometry, all pairs in Pinocchio."""
    gmodel = panda.collision_model.copy()
    n_robot = gmodel.ngeoms
    gmodel.removeAllCollisionPairs()
    for o in scene.obstacles:
        tf = o.transform()
        placement = pin.SE3(tf.getRotation(), tf.getTranslation())
        gmodel.addGeometryObject(pin.GeometryObject(o.name, 0, 0, placement, o.geometry()))
    for g in range(n_robot):
        for k in range(len(scene.obstacles)):
            gmodel.addCollisionPair(pin.CollisionPair(g, n_robot + k))
    for a, b in _collision_pairs(panda):
        gmodel.addCollisionPair(pin.CollisionPair(a, b))
    gdata = pin.GeometryData(gmodel)
    data = panda.model.createData()
    exact = ExactDistance(panda, scene)
    for q in _samples(panda, 40, 2):
        pin.computeDistances(panda.model, data, gmodel, gdata, panda.configuration(q))
        ref = min(r.min_distance for r in gdata.distanceResults)
        assert exact.task_distance(q) == pytest.approx(ref, abs=1e-12)


@pytest.mark.parametrize("name", ["panda", "xarm7"])
def test_clearance_never_exceeds_the_plain_coal_clearance(panda, xarm7, scene, name):
    """The certificate: min over pairs of each pair's radius from Coal's mesh distance (d_p/K_p,
    or for an obstacle pair the larger local radius, module docstring) bounds it: skipping
    pairs and measuring hulls never raise it."""
    robot = {"panda": panda, "xarm7": xarm7}[name]
    exact = ExactDistance(robot, scene)
    q = _samples(robot, 40, 3)
    n_geoms = len(robot.collision_model.geometryObjects)
    d = pair_distances(
        robot, scene, q, range(n_geoms), range(len(scene.obstacles)), _collision_pairs(robot)
    )
    k = exact.pair_lipschitz
    with np.errstate(divide="ignore"):
        per_pair = np.where(k > 0, d / k, np.where(d > 0, np.inf, -np.inf))
    assert [tuple(p) for p in exact._pairs[: n_geoms * len(scene.obstacles)]] == [
        (g, o) for g in range(n_geoms) for o in range(len(scene.obstacles))]  # fmt: skip
    for i, row in enumerate(q):
        # the local radius of every obstacle pair at Coal's mesh distance (-inf: self pairs)
        local = exact._local_clearance(exact._state(row, speed=True), d[i])
        per_pair[i] = np.maximum(per_pair[i], local)
    plain = per_pair.min(axis=1)
    mine = exact.clearances(q)
    assert np.all(mine <= plain + GJK_TOLERANCE / k[k > 0].min())
    assert np.all(mine[plain > 0] > 0) and np.all(mine[plain <= 0] <= 0)


def test_mesh_hulls_are_lower_bounds_on_the_mesh_distance(xarm7):
    """The xArm7's links are not convex: their hull, not the mesh taken as convex, bounds them."""
    objs = xarm7.collision_model.geometryObjects
    hulls = [_hull(g.geometry) for g in objs]
    request = coal.DistanceRequest()
    request.enable_signed_distance = True
    pairs = [(a, b) for a, b in _collision_pairs(xarm7) if hulls[a] and hulls[b]]
    assert len(pairs) > 10
    for q in _samples(xarm7, 20, 4):
        tf = placements(xarm7, q)
        for a, b in pairs:
            mesh = coal.distance(
                objs[a].geometry, tf[a], objs[b].geometry, tf[b], request, coal.DistanceResult()
            )
            hull = coal.distance(hulls[a], tf[a], hulls[b], tf[b], request, coal.DistanceResult())
            assert hull <= mesh + GJK_TOLERANCE


def test_subsets_name_the_pairs_measured(panda, scene):
    """The subset given is the subset measured (and reported), obstacles keeping their index."""
    exact = ExactDistance(panda, scene, geometries=[4, 2], obstacles=[3], self_pairs=[(1, 7)])
    assert exact.geometries == (4, 2) and exact.obstacles == (3,)
    assert exact.self_pairs == ((1, 7),) and exact.n_pairs == 3
    c = exact.closest(panda.q_neutral[panda.q_index])
    assert c.second in (scene.obstacles[3].name, panda.collision_model.geometryObjects[7].name)
    empty = ExactDistance(panda, Scene(obstacles=()), self_pairs=[])
    assert empty.n_pairs == 0 and empty.task_distance(np.zeros(panda.dim)) == np.inf


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"geometries": [0, 99]}, "geometries"),
        ({"obstacles": [-1]}, "obstacles"),
        ({"self_pairs": [(2, 2)]}, "self_pairs"),
        ({"self_pairs": [(0, 99)]}, "self_pairs"),
        ({"self_pairs": [(1, 7)], "self_collision": False}, "self_pairs"),
    ],
)
def test_bad_subsets_are_rejected_naming_the_value(panda, scene, kwargs, name):
    """A wrong index would silently measure another pair (or crash inside Coal)."""
    with pytest.raises(InvalidInputError) as err:
        ExactDistance(panda, scene, **kwargs)
    assert err.value.name == name


def test_the_kept_state_answers_as_a_fresh_query(panda, scene):
    """``ExactDistance`` keeps the last configuration's placements and measured pairs; queries
    that alternate configurations, and other users of the robot's cached Pinocchio data in
    between, must not change an answer (the kept placements are copies, not views)."""
    kept = ExactDistance(panda, scene)
    qs = _samples(panda, 12, 5)

    def fresh() -> ExactDistance:  # no kept state: it places the geometry itself
        return ExactDistance(panda, scene)

    for k, q in enumerate(qs):
        panda.geometry_data(qs[(k + 5) % len(qs)])  # another user overwrites the shared data
        assert kept.clearance(q) == fresh().clearance(q)
        panda.geometry_data(qs[(k + 3) % len(qs)])
        # a wide band measures geometries the clearance did not place
        mine, ref = kept.witnesses(q, 1.0), fresh().witnesses(q, 1.0)
        assert [(w.first, w.second, w.distance) for w in mine] == [
            (w.first, w.second, w.distance) for w in ref
        ]
        for a, b in zip(mine, ref, strict=True):
            np.testing.assert_array_equal(a.point_first, b.point_first)
            np.testing.assert_array_equal(a.point_second, b.point_second)
        assert kept.task_distance(qs[k - 1]) == fresh().task_distance(qs[k - 1])


def test_hull_witnesses_bound_the_mesh_witnesses(xarm7, scene):
    """``witnesses(hull=True)`` measures a clear mesh by its hull: each distance is at most the
    mesh distance of its pair (plain Coal), its points are a hull pair (their gap is the
    distance), and the nearest is no farther than the nearest mesh pair. The xArm7's links are
    not convex, so hulls do read nearer there."""
    exact = ExactDistance(xarm7, scene)
    n_geoms = len(xarm7.collision_model.geometryObjects)
    used = 0
    for q in _samples(xarm7, 20, 6):
        plain = pair_distances(
            xarm7, scene, q, range(n_geoms), range(len(scene.obstacles)), _collision_pairs(xarm7)
        )[0]
        hull = exact.witnesses(q, 0.02, hull=True)
        mesh = exact.witnesses(q, 0.02)
        assert hull and mesh
        index = {(a, b, s): i for i, (a, b, s) in enumerate(
            [(g, o, False) for g in range(n_geoms) for o in range(len(scene.obstacles))]
            + [(a, b, True) for a, b in _collision_pairs(xarm7)])}  # fmt: skip
        for w in hull:
            ref = plain[index[(w.first, w.second, w.self_pair)]]
            assert w.distance <= ref + GJK_TOLERANCE
            gap = np.linalg.norm(w.point_first - w.point_second)
            if w.distance > 0:
                assert gap == pytest.approx(w.distance, abs=1e-9)
            used += w.distance < ref - 1e-9
        # the closest pair by mesh distance is within the hull band
        assert hull[0].distance <= mesh[0].distance + GJK_TOLERANCE
    assert used > 0  # some witnesses did come from hulls


@pytest.mark.parametrize("name", ["panda", "xarm7"])
def test_compiled_pair_bounds_and_speeds_are_the_numpy_formulas(panda, xarm7, scene, name):
    """The compiled per-configuration bookkeeping (``_exact_kernels``) against the formulas in
    numpy: each pair's bounding-sphere gap and each geometry's speed bound K_g(q) to rounding
    (1e-15 m, 2 ulp: numpy's einsum sums in its own order). A wrong index or sign in the loops
    is off by millimetres or more."""
    from wosmanip.scene.sdf import obstacle_signed_distance

    robot = {"panda": panda, "xarm7": xarm7}[name]
    exact = ExactDistance(robot, scene)
    a, b = exact._pairs[:, 0], exact._pairs[:, 1]
    obs, slf = exact._obstacle_pair, exact._self_pair
    for q in _samples(robot, 30, 7):
        state = exact._state(q, speed=True)
        pl = state.placements
        centres = np.einsum("gij,gj->gi", pl[:, :3, :3], exact._g_centre) + pl[:, :3, 3]
        gap = np.empty(exact.n_pairs)
        sd = obstacle_signed_distance(exact._obstacle_rows, centres)
        gap[obs] = sd[a[obs], b[obs]] - exact._g_radius[a[obs]]
        gap[slf] = (np.linalg.norm(centres[a[slf]] - centres[b[slf]], axis=1)
                    - exact._g_radius[a[slf]] - exact._g_radius[b[slf]])  # fmt: skip
        assert np.max(np.abs(state.gap - gap)) <= 1e-15
        oMi = robot._data.oMi
        frames = np.array([oMi[j].homogeneous for j in robot.joint_ids])
        axis = np.einsum("jab,jb->ja", frames[:, :3, :3], exact._axis_local)
        d = centres[:, None, :] - frames[None, :, :3, 3]
        arm = np.linalg.norm(np.cross(d, axis[None, :, :]), axis=2)
        rho = np.minimum(arm + exact._g_radius[:, None], exact._geom_r)
        rho = np.where(exact._revolute_moves, rho, exact._geom_r)
        speed = np.sqrt(np.einsum("gj,gj->g", rho, rho))
        assert np.all(np.abs(state.speed - speed) <= 2 * np.spacing(speed))

"""The sphere cover of any robot, built automatically from its collision meshes: the Panda's
statistical tests (``tests/robot/test_spheres.py``, ``tests/domains/test_sphere_cover_domain.py``)
on MotionBenchMaker's UR5 + Robotiq, Fetch, Panda and Baxter (``tests/robot/mbm_robots.py``), and
a first build that is stored and read back bit for bit. Its times against the issue's budgets
(60 s and 1 s on the 2-core machine) are measured by ``wosmanip bench covers``, not here.

Every check has a fixed seed. The only tolerance is Coal's GJK tolerance on meshes (1e-6 m): a
cover ball that misses part of its geometry shows as a fast distance above Coal's, by the size
of the miss (millimetres for a missing sub-triangle), far above it.
"""

from __future__ import annotations

import time

import coal
import numpy as np
import pytest

from tests.domains.test_sphere_cover_domain import _ball_points, _exact, _near_contact
from tests.robot.mbm_robots import mbm_robot, mbm_scene
from tests.robot.test_spheres import _check_cover, _surface_probes
from wosmanip.domains.spheres import SphereCoverDomain
from wosmanip.planning import make_domain
from wosmanip.robot import spheres
from wosmanip.robot.kinematics import pack_kinematics
from wosmanip.robot.meshes import mesh_triangles
from wosmanip.robot.model import CoverSettings, cover_settings
from wosmanip.robot.spheres import robot_sphere_cover

ROBOTS = ["ur5", "fetch", "panda-mbm", "baxter"]

N_RANDOM = 2000
N_NEAR = 500
N_BALLS = 300

_BUILT: dict[str, dict] = {}


@pytest.fixture(scope="module")
def cover_cache(tmp_path_factory):
    """An empty user cache for the module, and the package's shipped covers out of sight:
    every cover here is built from scratch once, as for a robot of the user's own."""
    from wosmanip.robot import cover_cache as cache

    with pytest.MonkeyPatch.context() as mp:
        path = tmp_path_factory.mktemp("cover-cache")
        mp.setenv("WOSMANIP_CACHE_DIR", str(path))
        mp.setattr(cache, "_shipped_dir", lambda: None)
        yield path


def _split(robot):
    objs = robot.collision_model.geometryObjects
    kin = pack_kinematics(robot.model, robot.joint_ids, robot.q_neutral)
    body = [kin.attach(int(g.parentJoint), g.placement)[0] for g in objs]
    return ([i for i in range(len(objs)) if body[i] >= 0],
            [i for i in range(len(objs)) if body[i] < 0])  # fmt: skip


def _covers(robot):
    """The covers SphereCoverDomain builds by default: 128 balls on the moving geometry, a
    quarter of that on the world-fixed geometry."""
    moving, fixed = _split(robot)
    out = robot_sphere_cover(robot, max_spheres=128, geometries=moving)
    if fixed:
        out += robot_sphere_cover(robot, max_spheres=max(len(fixed), 32), geometries=fixed)
    return out


def _refuse_rebuild(*args, **kwargs):
    raise AssertionError("the cached cover was rebuilt")


def built(name):
    """Robot, first-build and cached-load times and covers (built once per module)."""
    if name not in _BUILT:
        robot, fresh = mbm_robot(name), mbm_robot(name)  # loading meshes is not the cover's
        t0 = time.perf_counter()
        first = _covers(robot)
        t1 = time.perf_counter()
        with pytest.MonkeyPatch.context() as mp:  # read back from the disk cache, not rebuilt
            mp.setattr(spheres, "_allocate", _refuse_rebuild)
            again = _covers(fresh)  # another process would see this: a new robot, the disk cache
        t2 = time.perf_counter()
        _BUILT[name] = {"robot": robot, "first": first, "again": again,
                        "build_s": t1 - t0, "load_s": t2 - t1}  # fmt: skip
    return _BUILT[name]


@pytest.mark.slow
@pytest.mark.parametrize("name", ROBOTS)
def test_the_first_build_is_stored_and_read_back_bit_for_bit(cover_cache, name):
    """A new robot's cover is built, stored in the user cache, and read back by a new robot
    object with the same bits (its times: ``wosmanip bench covers``)."""
    b = built(name)
    print(f"\n{name}: {sum(len(c) for c in b['first'])} balls on {len(b['first'])} geometries, "
          f"first build {b['build_s']:.1f} s, cached load {b['load_s']:.3f} s")  # fmt: skip
    assert list((cover_cache / "covers").glob("*.npz"))
    for x, y in zip(b["first"], b["again"], strict=True):
        for f in ("centres", "radii", "excess"):
            assert getattr(x, f).tobytes() == getattr(y, f).tobytes()


def _primitive_probes(geometry, rng, n):
    geometry.computeLocalAABB()
    lo, hi = np.asarray(geometry.aabb_local.min_), np.asarray(geometry.aabb_local.max_)
    return rng.uniform(lo - 0.03, hi + 0.03, size=(n, 3))


@pytest.mark.slow
@pytest.mark.parametrize("name", ROBOTS)
def test_every_cover_is_never_farther_than_its_geometry(cover_cache, name):
    """Each geometry's balls hold it: at points on and near it the cover's distance never
    exceeds Coal's (meshes: their surface; primitives: the solid)."""
    b = built(name)
    objs = b["robot"].collision_model.geometryObjects
    rng = np.random.default_rng(8)
    for cov in b["first"]:
        gobj = objs[cov.geometry_index]
        rot, trans = np.asarray(gobj.placement.rotation), np.asarray(gobj.placement.translation)
        centres = (cov.centres - trans) @ rot  # into the geometry frame Coal measures in
        if isinstance(gobj.geometry, coal.BVHModelBase):
            points = _surface_probes(mesh_triangles(gobj.geometry), rng, 1200)
        else:
            points = _primitive_probes(gobj.geometry, rng, 1200)
        _check_cover(gobj.geometry, centres, cov.radii, points)


@pytest.fixture(scope="module")
def domains(cover_cache):
    memo = {}

    def get(name):
        if name not in memo:
            b = built(name)
            # The domain a plan uses: the robot's own cover settings (the UR5's are finer).
            memo[name] = make_domain(b["robot"], mbm_scene(name), "spheres")
        return memo[name]

    return get


@pytest.mark.slow
@pytest.mark.parametrize("name", ROBOTS)
def test_fast_task_distance_never_exceeds_coal(domains, name):
    """The certificate's premise on every robot: the cover's task distance is never above exact
    Coal (self pairs included), at random and near-contact configurations."""
    dom = domains(name)
    robot = dom.robot
    rng = np.random.default_rng(21)
    q = np.vstack([rng.uniform(robot.lower, robot.upper, size=(N_RANDOM, robot.dim)),
                   _near_contact(dom, rng, N_NEAR)])  # fmt: skip
    assert len(q) >= N_RANDOM + N_NEAR // 2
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
    print(f"\n{name}: {dom.n_spheres} balls, {len(q)} configurations ({free.sum()} free, "
          f"{near.sum()} within 5 cm); median gap "
          f"{1e3 * np.median(exact_moving[free] - fast_moving[free]):.1f} mm")  # fmt: skip
    assert near.sum() > 50  # near contact was really probed


@pytest.mark.slow
@pytest.mark.parametrize("name", ROBOTS)
def test_configurations_in_the_certified_ball_are_collision_free(domains, name):
    """Every configuration within clearance(q) of q, in the joint box, is free by exact Coal;
    balls a hundred times as large reach collisions (near contact the clearance is 30 to 100
    times below the nearest collision on MBM's Panda: its cover reaches ~17 mm out)."""
    dom = domains(name)
    robot = dom.robot
    rng = np.random.default_rng(13)
    pool = np.vstack([rng.uniform(robot.lower, robot.upper, size=(4 * N_BALLS, robot.dim)),
                      _near_contact(dom, rng, 2 * N_BALLS, width=0.02)])  # fmt: skip
    clear = dom.clearance(pool)
    pool, clear = pool[clear > 0], clear[clear > 0]
    assert len(pool) >= N_BALLS, f"only {len(pool)} configurations with a positive clearance"
    order = np.argsort(clear)
    n = N_BALLS
    pick = np.concatenate([order[: n // 2], rng.choice(order[n // 2 :], n - n // 2,
                                                       replace=False)])  # fmt: skip
    centres, radii = pool[pick], clear[pick]
    assert np.all(_exact(dom, centres)[1] > 0)
    points = np.vstack([_ball_points(rng, c, r, 2, 2) for c, r in zip(centres, radii, strict=True)])
    points = points[np.all((points >= robot.lower) & (points <= robot.upper), axis=1)]
    _, exact = _exact(dom, points)
    assert np.all(exact > 0), f"{np.sum(exact <= 0)} configurations in certified balls collide"
    near = np.argsort(radii)[: n // 3]
    wide = np.vstack([_ball_points(rng, centres[i], 100 * radii[i], 0, 3) for i in near])
    assert np.any(_exact(dom, wide)[1] <= 0)
    print(f"\n{name}: {len(centres)} free configurations, clearance median "
          f"{np.median(radii):.3f} (min {radii.min():.4f}), {len(points)} points checked")  # fmt: skip


@pytest.mark.slow
def test_pair_tables_give_the_ur5_positive_clearances_on_the_default_cover(cover_cache):
    """Why the UR5's ``CoverSettings`` measure its near self pairs by tables: on balls, the
    default cover reads contact everywhere, its long links getting candidate centres 34 mm
    apart (1/16 of 0.55 m), while its enabled pairs base / upper arm and forearm / wrist 2 stay
    14 to 16 mm apart. With those pairs (and the others that one or two joints move) measured
    by their tables, the same cover bounds most free configurations above zero, and never one
    that Coal finds in contact (every pair, the tables' included)."""
    robot = mbm_robot("ur5")
    scene = mbm_scene("ur5")
    assert cover_settings(robot) == CoverSettings(pair_tables=True)
    t0 = time.perf_counter()
    fine = SphereCoverDomain(robot, scene, pair_tables=True)
    build_s = time.perf_counter() - t0
    coarse = SphereCoverDomain(robot, scene)
    assert len(fine.table_pairs) == 6 and len(fine.pairs) < len(coarse.pairs)
    rng = np.random.default_rng(0)
    q = rng.uniform(robot.lower, robot.upper, size=(400, robot.dim))
    _, exact = _exact(coarse, q)
    free = exact > 0
    share = {}
    for what, dom in (("balls", coarse), ("tables", fine)):
        c = dom.clearance(q)
        assert not np.any(~free & (c > 0)), what
        share[what] = float(np.mean(c[free] > 0))
    print(f"\nur5: {fine.n_spheres} balls and {len(fine.pair_tables)} tables, built in "
          f"{build_s:.1f} s; share of {free.sum()} free configurations with a positive "
          f"clearance: balls {share['balls']:.2f}, tables {share['tables']:.2f}")  # fmt: skip
    assert share["balls"] == 0.0
    assert share["tables"] > 0.5

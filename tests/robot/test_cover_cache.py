"""The on-disk caches behind start-up: a hit returns what a build would, and anything the result
depends on changes the key."""

from __future__ import annotations

import numpy as np
import pytest

from wosmanip.domains import spheres as sphere_domain
from wosmanip.planning import make_domain
from wosmanip.robot import ROBOTS_DIR, load_robot
from wosmanip.robot.cover_cache import cached_arrays, cover_key
from wosmanip.robot.kinematics import axis_distance_bounds
from wosmanip.robot.model import cover_settings
from wosmanip.scene import load_scene


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("WOSMANIP_CACHE_DIR", str(tmp_path))
    return tmp_path


def test_cached_arrays_builds_once_per_key(cache):
    calls = []

    def build():
        calls.append(1)
        return [np.arange(6.0).reshape(2, 3) * len(calls), np.array([7], dtype=np.int64)]

    first = cached_arrays("test-v1", [b"a", b"b"], build)
    again = cached_arrays("test-v1", [b"a", b"b"], build)
    assert len(calls) == 1
    for x, y in zip(first, again, strict=True):
        np.testing.assert_array_equal(x, y)
        assert x.dtype == y.dtype
    # The parts are framed by their lengths: a different split is a different key.
    other = cached_arrays("test-v1", [b"ab", b""], build)
    assert len(calls) == 2 and not np.array_equal(other[0], first[0])
    cached_arrays("test-v2", [b"a", b"b"], build)  # a new version misses
    assert len(calls) == 3


def test_an_unreadable_cache_file_is_rebuilt(cache):
    cached_arrays("test-v1", [b"x"], lambda: [np.ones(3)])
    (path,) = (cache / "test-v1").glob("*.npz")
    good = path.read_bytes()
    for broken in (b"not an npz", good[: len(good) // 2]):  # garbage, and a truncated zip
        path.write_bytes(broken)
        out = cached_arrays("test-v1", [b"x"], lambda: [np.full(3, 2.0)])
        np.testing.assert_array_equal(out[0], np.full(3, 2.0))


def test_domain_bounds_from_the_cache_equal_a_fresh_computation(cache, monkeypatch):
    robot = load_robot("panda")
    scene = load_scene(ROBOTS_DIR / "scenes" / "table.yaml")
    built = sphere_domain.SphereCoverDomain(robot, scene)
    assert list((cache / sphere_domain._AXIS_BOUNDS_CACHE).glob("*.npz"))
    kin = built.kinematics
    for g in built.groups[:3]:
        fresh = np.array([axis_distance_bounds(kin, g.body, c) for c in g.centres])
        np.testing.assert_array_equal(g.rho, fresh)

    calls = []

    def counted(*args, **kwargs):
        calls.append(1)
        return axis_distance_bounds(*args, **kwargs)

    monkeypatch.setattr(sphere_domain, "axis_distance_bounds", counted)
    again = sphere_domain.SphereCoverDomain(load_robot("panda"), scene)  # reads the disk cache
    # Only the spot check's few balls are derived again, not the bounds of every ball.
    assert len(calls) <= sphere_domain._CHECK_FRESH
    for a, b in zip(built.groups, again.groups, strict=True):
        np.testing.assert_array_equal(a.rho, b.rho)
    np.testing.assert_array_equal(built._data["clearance"], again._data["clearance"])


def test_cover_key_changes_with_the_geometry_and_the_parameters():
    robot = load_robot("panda")
    base = cover_key(robot, [1, 2], {"max_spheres": 128, "tolerance": 0.0})
    assert cover_key(robot, [1, 2], {"max_spheres": 128, "tolerance": 0.0}) == base
    assert cover_key(robot, [1, 3], {"max_spheres": 128, "tolerance": 0.0}) != base
    assert cover_key(robot, [1, 2], {"max_spheres": 64, "tolerance": 0.0}) != base


# ------------------------------------------------------------------ caches cannot lie (issue 21)
def _restore(path, scale: float) -> None:
    """Rewrite a cache file with every array (but the record) times ``scale``, in the valid
    format and with a recomputed contents digest: only a spot check can catch it."""
    import json

    from wosmanip.robot.cover_cache import _load, _store

    key = json.loads(str(np.load(path)["_record"]))["inputs"]
    arrays = _load(path, key)
    assert arrays is not None
    _store(path, key, {k: v * scale for k, v in arrays.items()})
    assert _load(path, key) is not None  # well formed, digests valid


def test_a_contents_digest_mismatch_rebuilds_with_a_warning(cache, caplog):
    calls = []

    def build():
        calls.append(1)
        return [np.arange(4.0)]

    cached_arrays("test-v1", [b"x"], build)
    (path,) = (cache / "test-v1").glob("*.npz")
    with np.load(path) as data:
        arrays = {k: np.array(data[k]) for k in data.files}
    arrays["a0"] = arrays["a0"] * 0.001  # edited, the old record kept
    np.savez(path, **arrays)
    out = cached_arrays("test-v1", [b"x"], build)
    assert len(calls) == 2
    np.testing.assert_array_equal(out[0], np.arange(4.0))
    assert "do not match their digest" in caplog.text
    # A valid file copied under another key is not trusted either.
    cached_arrays("test-v1", [b"y"], build)
    (other,) = set((cache / "test-v1").glob("*.npz")) - {path}
    other.write_bytes(path.read_bytes())
    cached_arrays("test-v1", [b"y"], build)
    assert len(calls) == 4 and "written for other inputs" in caplog.text


def test_a_file_without_a_digest_record_is_rebuilt(cache):
    calls = []
    cached_arrays("test-v1", [b"x"], lambda: calls.append(1) or [np.ones(2)])
    (path,) = (cache / "test-v1").glob("*.npz")
    np.savez(path, a0=np.full(2, 9.0))  # the old layout: arrays only
    out = cached_arrays("test-v1", [b"x"], lambda: calls.append(1) or [np.ones(2)])
    assert len(calls) == 2 and np.array_equal(out[0], np.ones(2))


def test_a_scaled_axis_bounds_file_with_valid_digests_is_caught_by_the_spot_check(
    cache, caplog, monkeypatch
):
    """Issue 21 item 3: the axis-bounds file x 0.001, rewritten in a valid format with a
    recomputed digest, used to give certified paths in collision. The spot check rebuilds it:
    the domain gets the fresh bounds and the fresh clearance."""
    robot = load_robot("panda")
    scene = load_scene(ROBOTS_DIR / "scenes" / "table.yaml")
    fresh = sphere_domain.SphereCoverDomain(robot, scene)
    (path,) = (cache / sphere_domain._AXIS_BOUNDS_CACHE).glob("*.npz")
    q = np.array([0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8])
    expected = float(fresh.clearance(q[None])[0])
    assert expected > 0

    _restore(path, 0.001)
    # The robot that derived the bounds keeps them (``Robot.derived``): no file is read again.
    same = sphere_domain.SphereCoverDomain(robot, scene)
    assert "spot check" not in caplog.text and float(same.clearance(q[None])[0]) == expected
    # A robot loaded afresh (another process, say) reads the file: the spot check catches it.
    again = sphere_domain.SphereCoverDomain(load_robot("panda"), scene)
    assert "fails a spot check" in caplog.text
    for a, b in zip(fresh.groups, again.groups, strict=True):
        np.testing.assert_array_equal(a.rho, b.rho)
    assert float(again.clearance(q[None])[0]) == expected
    # The file was rewritten with the fresh bounds: a third load trusts it, with no warning.
    caplog.clear()
    third = sphere_domain.SphereCoverDomain(load_robot("panda"), scene)
    assert "spot check" not in caplog.text
    np.testing.assert_array_equal(third._data["clearance"], fresh._data["clearance"])

    # Without the spot check the tampered bounds would be used: a clearance ~1000x too large.
    _restore(path, 0.001)
    monkeypatch.setattr(sphere_domain, "axis_bounds_problem", lambda *a: None)
    trusting = sphere_domain.SphereCoverDomain(load_robot("panda"), scene)
    assert float(trusting.clearance(q[None])[0]) > 100 * expected


def test_a_shrunk_cover_file_with_valid_digests_is_caught_by_the_spot_check(cache, caplog):
    """A cached cover whose radii (and centres) are scaled no longer holds its geometry: the
    spot check rebuilds it."""
    from wosmanip.robot.spheres import robot_sphere_cover

    robot = load_robot("rr")
    fresh = robot_sphere_cover(robot, max_spheres=12)
    (path,) = (cache / "covers").glob("*.npz")
    _restore(path, 0.001)
    again = robot_sphere_cover(robot, max_spheres=12)
    assert "fails a spot check" in caplog.text
    for a, b in zip(fresh, again, strict=True):
        np.testing.assert_array_equal(a.centres, b.centres)
        np.testing.assert_array_equal(a.radii, b.radii)


def test_the_spot_checks_accept_what_was_built_and_catch_small_tampering():
    from wosmanip.robot.spheres import cover_problem

    robot = load_robot("panda")
    dom = sphere_domain.SphereCoverDomain(robot, load_scene(ROBOTS_DIR / "scenes" / "table.yaml"))
    bodies = [(g.body, g.centres) for g in dom.groups]
    covers = [{"centres": c.centres, "radii": c.radii, "excess": c.excess} for c in dom.covers]
    idx = [c.geometry_index for c in dom.covers]
    objs = robot.collision_model.geometryObjects
    assert sphere_domain.axis_bounds_problem(dom.kinematics, bodies, [g.rho for g in dom.groups]) \
        is None  # fmt: skip
    assert cover_problem(objs, idx, covers) is None
    # Small tampering is caught too: bounds x 0.99, radii x 0.9.
    assert sphere_domain.axis_bounds_problem(dom.kinematics, bodies,
                                             [0.99 * g.rho for g in dom.groups])  # fmt: skip
    assert cover_problem(objs, idx, [{**c, "radii": 0.9 * c["radii"]} for c in covers])


def test_the_shipped_covers_load_without_a_build(cache, monkeypatch):
    """The covers shipped for the named robots (re-keyed for the digest format) are found and
    pass their spot check: nothing is built."""
    from wosmanip.robot import spheres

    def refuse(*args, **kwargs):
        raise AssertionError("a shipped cover was rebuilt")

    monkeypatch.setattr(spheres, "_allocate", refuse)
    scene = load_scene(ROBOTS_DIR / "scenes" / "table.yaml")
    for name in ("panda", "xarm7"):
        # the walks' cover and the guided planner's guide cover (PlannerSettings.guide_spheres)
        sphere_domain.SphereCoverDomain(load_robot(name), scene).with_spheres(256)
    assert not (cache / "covers").exists()


def test_the_mbm_robots_covers_are_shipped_for_their_requests(cache, monkeypatch):
    """UR5, Fetch, MBM's Panda and Baxter as their MBM requests load them (the group planned,
    the other joints held): the covers a plan uses (the robot's ``CoverSettings``: the walks'
    and the guide's) come from the package, not a 10-30 s build, and so do the UR5's pair
    tables (a 50 s build)."""
    from wosmanip.bench.mbm import mbm_folder
    from wosmanip.domains import pair_tables
    from wosmanip.robot import spheres
    from wosmanip.scene import load_motion_request

    def refuse(*args, **kwargs):
        raise AssertionError("a shipped cover was rebuilt")

    def refuse_table(*args, **kwargs):
        raise AssertionError("a shipped pair table was rebuilt")

    monkeypatch.setattr(spheres, "_allocate", refuse)
    monkeypatch.setattr(pair_tables, "pair_table", refuse_table)
    monkeypatch.setattr(pair_tables, "_MEMO", {})
    scene = load_scene(ROBOTS_DIR / "scenes" / "table.yaml")
    for name in ("panda-mbm", "ur5", "fetch", "baxter"):
        request = load_motion_request(sorted(mbm_folder(name).glob("*/request0001.yaml"))[0])
        robot = load_robot(name, group=request.group_name, start_state=request.start)
        domain = make_domain(robot, scene, "spheres")
        domain.with_spheres(cover_settings(robot).guide_spheres)
        assert len(domain.pair_tables) == (4 if name == "ur5" else 0)
    assert not (cache / "covers").exists() and not (cache / "pair-table-v1").exists()


def test_a_vertex_that_no_triangle_uses_does_not_fail_the_spot_check(cache, monkeypatch, caplog):
    """Coal measures a mesh as its triangles, and the cover covers them; a vertex that no
    triangle uses is not part of the geometry (assimp leaves 597 in MBM's Panda link6.obj, up
    to 8 cm off). The spot check once tested every vertex: that cover failed it and was rebuilt
    at every load, with a warning. It loads now, and a point off the triangles still fails."""
    import logging
    from types import SimpleNamespace

    import coal
    import pinocchio as pin

    from wosmanip.robot import spheres

    mesh = coal.BVHModelOBBRSS()
    mesh.beginModel(4, 5)
    mesh.addVertices(np.array([[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0], [0, 0, 0.1], [1, 1, 1.0]]))
    mesh.addTriangles(np.array([[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]]))
    mesh.endModel()
    model = pin.GeometryModel()
    model.addGeometryObject(pin.GeometryObject("tet", 0, pin.SE3.Identity(), mesh))
    robot = SimpleNamespace(collision_model=model)
    first = spheres.robot_sphere_cover(robot, max_spheres=4)
    assert list((cache / "covers").glob("*.npz"))
    objs = model.geometryObjects
    as_dicts = [{"centres": c.centres, "radii": c.radii, "excess": c.excess} for c in first]
    assert spheres.cover_problem(objs, [0], as_dicts) is None

    def refuse(*args, **kwargs):
        raise AssertionError("the cached cover was rebuilt")

    monkeypatch.setattr(spheres, "_allocate", refuse)
    with caplog.at_level(logging.WARNING, logger="wosmanip.robot.cover_cache"):
        again = spheres.robot_sphere_cover(robot, max_spheres=4)
    assert not caplog.records
    np.testing.assert_array_equal(again[0].radii, first[0].radii)
    shrunk = [{**as_dicts[0], "radii": 0.5 * as_dicts[0]["radii"]}]
    assert "outside every ball" in spheres.cover_problem(objs, [0], shrunk)

"""The on-disk caches behind start-up: a hit returns what a build would, and anything the result
depends on changes the key."""

from __future__ import annotations

import numpy as np
import pytest

from wosmanip.domains import spheres as sphere_domain
from wosmanip.robot import ROBOTS_DIR, load_robot
from wosmanip.robot.cover_cache import cached_arrays, cover_key
from wosmanip.robot.kinematics import axis_distance_bounds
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

    def refuse(*args, **kwargs):
        raise AssertionError("the bounds were recomputed despite the cache")

    monkeypatch.setattr(sphere_domain, "axis_distance_bounds", refuse)
    again = sphere_domain.SphereCoverDomain(robot, scene)
    for a, b in zip(built.groups, again.groups, strict=True):
        np.testing.assert_array_equal(a.rho, b.rho)
    np.testing.assert_array_equal(built._data["clearance"], again._data["clearance"])


def test_cover_key_changes_with_the_geometry_and_the_parameters():
    robot = load_robot("panda")
    base = cover_key(robot, [1, 2], {"max_spheres": 128, "tolerance": 0.0})
    assert cover_key(robot, [1, 2], {"max_spheres": 128, "tolerance": 0.0}) == base
    assert cover_key(robot, [1, 3], {"max_spheres": 128, "tolerance": 0.0}) != base
    assert cover_key(robot, [1, 2], {"max_spheres": 64, "tolerance": 0.0}) != base

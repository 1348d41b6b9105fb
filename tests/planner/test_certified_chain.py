"""Certified chains: the compiled bisection is the Python one, bit for bit, and a chain certifies.

``certified_chain`` bisects in one compiled call when its ``RadiusFunction`` carries the
compiled distance and no exact one (``wosmanip.planner._chain``); the shortcut passes use it.
"""

from __future__ import annotations

import numpy as np
import pytest

from wosmanip.domains.spheres import SphereCoverDomain
from wosmanip.planner.certify import RadiusFunction, certified_chain, shortcut
from wosmanip.robot import load_robot
from wosmanip.scene import Obstacle, Scene


@pytest.fixture(scope="module")
def domain():
    robot = load_robot("panda")
    scene = Scene((
        Obstacle("table", "box", position=(0.45, 0.0, -0.03), half_extents=(0.6, 0.8, 0.025)),
        Obstacle("post", "box", position=(0.45, 0.2, 0.4), half_extents=(0.04, 0.04, 0.4)),
        Obstacle("ball", "sphere", position=(0.4, -0.3, 0.45), radius=0.08),
    ))  # fmt: skip
    return SphereCoverDomain(robot, scene)


def _free_points(domain, rng, m):
    robot = domain.robot
    q = rng.uniform(robot.lower, robot.upper, size=(20 * m, robot.dim))
    return q[domain.clearance(q) > 0.01][:m]


def test_the_compiled_chain_is_the_python_chain(domain):
    """200 segments between free configurations, with budgets of 6 to 512 points: certified,
    refuted (a point reads <= 0) and over budget alike, the compiled chain returns the Python
    chain's points and radii bit for bit, and counts the same queries."""
    rng = np.random.default_rng(4)
    pts = _free_points(domain, rng, 400)
    kinds = {"certified": 0, "refused": 0}
    for k in range(200):
        a, b = pts[2 * k], pts[2 * k + 1]
        if k % 3 == 0:  # short segments: most certify
            b = a + rng.uniform(0.05, 0.6) * (b - a)
        budget = (6, 32, 512)[k % 3]
        slow = RadiusFunction(domain.clearance)
        fast = RadiusFunction(domain.clearance, compiled=domain.compiled)
        got = certified_chain(fast, a, b, max_points=budget)
        want = certified_chain(slow, a, b, max_points=budget)
        assert slow.n_fast == fast.n_fast
        if want is None:
            assert got is None
            kinds["refused"] += 1
            continue
        kinds["certified"] += 1
        np.testing.assert_array_equal(got[0], want[0])
        np.testing.assert_array_equal(got[1], want[1])
        gaps = np.linalg.norm(np.diff(got[0], axis=0), axis=1)
        assert np.all(gaps < got[1][:-1] + got[1][1:])
    assert kinds["certified"] >= 30 and kinds["refused"] >= 30, kinds


def test_the_compiled_shortcut_pass_is_the_python_pass(domain):
    """A shortcut pass over a certified zig-zag path gives the same path and radii with the
    compiled chains as with the Python ones, and it is shorter than the path it started from."""
    rng = np.random.default_rng(8)
    pts = _free_points(domain, rng, 12)
    slow = RadiusFunction(domain.clearance)
    path, radii = [pts[0]], [float(domain.clearance(pts[:1])[0])]
    for q in pts[1:]:
        chain = certified_chain(slow, path[-1], q, radii[-1], max_points=4096)
        if chain is not None:
            path += list(chain[0][1:])
            radii += list(chain[1][1:])
    w, r = np.array(path), np.array(radii)
    assert len(w) > 20
    want = shortcut(RadiusFunction(domain.clearance), w, r, attempts=60, seed=2)
    got = shortcut(RadiusFunction(domain.clearance, compiled=domain.compiled), w, r,
                   attempts=60, seed=2)  # fmt: skip
    np.testing.assert_array_equal(got[0], want[0])
    np.testing.assert_array_equal(got[1], want[1])
    length = lambda p: np.linalg.norm(np.diff(p, axis=0), axis=1).sum()  # noqa: E731
    assert length(got[0]) < length(w)

"""Compiled calls without the dispatcher's typing (``domains.base.entry_point``) run the same code."""

from __future__ import annotations

import numba
import numpy as np

from wosmanip.domains.base import _batched_serial, batched, entry_point
from wosmanip.planning import make_domain
from wosmanip.robot import load_robot
from wosmanip.robot.model import ROBOTS_DIR
from wosmanip.scene import load_scene


def test_the_entry_point_gives_the_dispatchers_bits():
    robot = load_robot("panda")
    domain = make_domain(robot, load_scene(ROBOTS_DIR / "scenes" / "table.yaml"), "spheres")
    c = domain.compiled
    pts = np.random.default_rng(3).uniform(robot.lower, robot.upper, size=(40, robot.dim))
    direct = entry_point(_batched_serial)
    assert direct is not _batched_serial  # one declared signature: the overload's code
    through_dispatcher = _batched_serial(c.pointer, c.data, pts)
    assert np.array_equal(direct(c.pointer, c.data, pts), through_dispatcher)
    assert np.array_equal(batched(c)(pts), through_dispatcher)
    assert np.array_equal(domain.clearance(pts), through_dispatcher)


def test_a_lazy_or_overloaded_dispatcher_is_kept():
    @numba.njit
    def lazy(x):
        return x + 1

    assert entry_point(lazy) is lazy  # nothing compiled yet
    lazy(1)
    lazy(1.0)
    assert entry_point(lazy) is lazy  # two overloads: the dispatcher picks
    assert entry_point(len) is len  # not a dispatcher at all

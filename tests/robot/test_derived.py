"""What a robot derives once (``Robot.derived``) is shared exactly where it stays true."""

from __future__ import annotations

import dataclasses

import numpy as np

from wosmanip.robot import load_robot
from wosmanip.robot.lipschitz import geometry_lipschitz_radii


def test_a_derived_value_is_built_once_and_shared_by_allowed_collision_copies():
    robot = load_robot("panda")
    calls = []
    first = robot.derived("probe", lambda: calls.append(1) or 7)
    again = robot.derived("probe", lambda: calls.append(1) or 8)
    links = robot.geometry_links()
    pair = robot.collision_model.collisionPairs[0]
    copy = robot.allow_collisions([(links[pair.first], links[pair.second])])
    assert (
        copy is not robot
        and len(copy.collision_model.collisionPairs)
        == len(robot.collision_model.collisionPairs) - 1
    )
    # The copy changes pairs only: the value derived from geometry and kinematics holds.
    assert (first, again, copy.derived("probe", lambda: 9), len(calls)) == (7, 7, 7, 1)


def test_other_copies_derive_afresh():
    robot = load_robot("panda")
    robot.derived("probe", lambda: 7)
    other = dataclasses.replace(robot, name="other")  # could carry other geometry
    assert other.derived("probe", lambda: 9) == 9


def test_a_caller_cannot_change_the_shared_lipschitz_radii():
    robot = load_robot("panda")
    radii = geometry_lipschitz_radii(robot)
    radii[:] = 0.0
    fresh = geometry_lipschitz_radii(robot)
    assert np.all(fresh.max(axis=0) > 0)

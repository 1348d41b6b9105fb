"""The guided planner with a domain that has no compiled distance (issue 21): the exact
Lipschitz distance on a 7-joint arm grows the same certified trees through its Python clearance,
and that clearance counts the arm's self pairs, so every radius is a proven lower bound."""

from __future__ import annotations

import numpy as np
import pytest

from wosmanip.domains import Box, PlanarEnvironment
from wosmanip.planner import PlannerSettings, grow_trees
from wosmanip.robot.model import ROBOTS_DIR

ENV = PlanarEnvironment(k_r=0.3, dim=3)
BOX = Box([-10.0, -10.0, -1.0], [10.0, 10.0, 1.0])
START, GOAL = np.array([-8.0, 0.0, 0.0]), np.array([8.0, 0.0, 0.0])


def test_ball_trees_take_a_python_distance_with_the_same_bits():
    """A Python point distance runs the same compiled search: the same path, the same radii."""
    fn, data = ENV.compiled.fn, ENV.compiled.data
    calls = []

    def python_distance(q):
        calls.append(1)
        return float(fn(q, data))

    r0, r1 = (float(ENV.clearance(q[None])[0]) for q in (START, GOAL))
    args = (START, GOAL, BOX.lower, BOX.upper)
    kw = dict(start_radius=r0, goal_radius=r1, time_budget=20.0, seed=3)
    fast = grow_trees(ENV.compiled, *args, **kw)
    slow = grow_trees(python_distance, *args, **kw)
    assert fast.status == slow.status == "reached"
    np.testing.assert_array_equal(slow.path, fast.path)
    np.testing.assert_array_equal(slow.radii, fast.radii)
    assert slow.nodes == fast.nodes and len(calls) == slow.fast_queries > 0


@pytest.fixture(scope="module")
def panda():
    from wosmanip.robot import load_robot

    return load_robot("panda")


def test_lipschitz_clearance_counts_self_collision(panda):
    """Without obstacles the arm can still hit itself: d_τ/K must be finite, and no larger
    than the exact self clearance (main read +inf: every ball it certified ignored self pairs)."""
    from wosmanip.domains.lipschitz import LipschitzDomain
    from wosmanip.robot.distance import ExactDistance
    from wosmanip.scene import Scene

    empty = Scene(obstacles=())
    dom = LipschitzDomain(panda, empty)
    rng = np.random.default_rng(0)
    q = rng.uniform(panda.lower, panda.upper, size=(8, panda.dim))
    got = dom.clearance(q)
    exact = ExactDistance(panda, empty)
    bound = np.array([exact.clearance(x) for x in q])
    assert np.all(np.isfinite(got)) and np.all(np.sign(got) == np.sign(bound))
    free = bound > 0  # in collision both read < 0, scaled by different constants
    assert free.sum() >= 4 and np.all(got[free] <= bound[free] + 1e-12)
    assert dom.compiled is None


def test_guided_plan_with_the_lipschitz_distance_verifies(panda):
    """``--distance lipschitz`` on the Panda's default (guided) strategy used to crash in
    grow_trees (``domain.compiled`` is None); it now plans a certified path that verifies."""
    from wosmanip.planning import RobotProblem, plan_robot
    from wosmanip.robot.distance import ExactDistance
    from wosmanip.scene import load_scene
    from wosmanip.verify import verify_path

    scene_path = ROBOTS_DIR / "scenes" / "table.yaml"
    scene = load_scene(scene_path)
    start = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])  # MoveIt's "ready"
    goal = start + np.array([0.6, -0.3, 0.4, 0.3, -0.4, 0.3, 0.5])
    problem = RobotProblem(robot=panda, scene=scene, scene_path=scene_path, start=start,
                           goals=goal[None])  # fmt: skip
    planner = PlannerSettings(strategy="guided", time_budget=20.0, ascent=False,
                              simplify_attempts=20)  # fmt: skip
    result = plan_robot(problem, distance="lipschitz", goal_model="ball", planner=planner)
    assert result.success and result.certified, result.reason
    assert result.metadata["stats"]["tree_fast_queries"] > 0
    exact = ExactDistance(panda, scene)
    bound = np.array([exact.clearance(q) for q in result.waypoints])
    assert np.all(result.safe_radii <= bound + 1e-12), "a radius is not a proven lower bound"
    report = verify_path(result)
    assert report.ok, report.problems

"""The two-joint walk loop (``_engine2d``) gives the generic loop's block sums, bit for bit.

Every problem below (two joints, no reflecting axis) runs the same walks through
``CompiledBackend()`` (which picks ``run_compiled_2d`` for them) and
``CompiledBackend(specialize=False)`` (the generic ``run_compiled``), and the per-block sums
must be equal: values, squares, gradient sums, step counts and every walk outcome. Their
statistics are checked against exact solutions elsewhere (``test_estimators_exact.py``), and
these equalities carry that over.
"""

from __future__ import annotations

import numpy as np
import pytest

import wosmanip
from wosmanip.domains import distance_function
from wosmanip.domains.base import CompiledDistance, batched
from wosmanip.walk import Walker, WalkSettings
from wosmanip.walk import _engine as E
from wosmanip.walk._engine2d import run_compiled_2d
from wosmanip.walk.backends import BLOCK, CompiledBackend

OUTCOMES = {name: E.S_OUTCOMES + code for name, code in (
    ("boundary", E.BOUNDARY), ("goal", E.GOAL), ("truncated", E.TRUNCATED),
    ("escaped", E.ESCAPED), ("killed", E.KILLED), ("bad distance", E.BAD_DISTANCE),
)}  # fmt: skip


@distance_function
def _nan_beyond(x, data):
    # The unit disc's distance, but NaN beyond |x| = data[0]: a broken distance function.
    r = np.sqrt(x[0] * x[0] + x[1] * x[1])
    return np.nan if r > data[0] else 1.0 - r


class _NanBeyond:
    dim = 2

    def __init__(self, radius: float) -> None:
        self.compiled = CompiledDistance(_nan_beyond, np.array([radius]))

    def clearance(self, points):
        return batched(self.compiled)(points)


def _rr():
    from wosmanip.domains.ik_points import IKPointsDomain
    from wosmanip.robot import load_robot
    from wosmanip.robot.model import default_scene
    from wosmanip.scene import load_scene

    robot = load_robot("rr")
    domain = IKPointsDomain.from_robot(robot, load_scene(default_scene(robot)), conservative=True)
    source, box = wosmanip.PointSource([2.042, 0.2]), robot.joint_box()
    return domain, source, {"eps": 0.02}, box, [0.785, 0.8]


def _problem(kind: str):
    """(domain, goal, settings kwargs, box, x0, outcomes that must occur)."""
    if kind == "RR arm, IK points, point source, c=0":
        return (*_rr(), ["boundary"])
    if kind == "planar environment, point source, c=1":
        env = wosmanip.PlanarEnvironment(k_r=0.3)
        return (env, wosmanip.PointSource([8.0, 0.0]), {"eps": 0.01, "screening": 1.0}, None,
                [-8.0, 0.0], ["boundary"])  # fmt: skip
    if kind == "disc, goal balls, c=2, escape radius":
        goals = wosmanip.GoalBall(np.array([[0.4, 0.0], [-0.2, 0.5]]), 0.1, value=2.0)
        return (wosmanip.BallDomain([0.0, 0.0], 1.0), goals,
                {"eps": 1e-3, "screening": 2.0, "max_radius": 0.3}, None, [-0.75, -0.2],
                ["boundary", "goal", "escaped"])  # fmt: skip
    if kind == "box, a free and an absorbing axis, goal ball":
        box = wosmanip.Box([-np.inf, -0.3], [np.inf, 0.4])
        return (wosmanip.BallDomain([0.0, 0.0], 1.0), wosmanip.GoalBall([0.5, 0.0], 0.1),
                {"eps": 1e-3}, box, [-0.2, 0.1], ["boundary", "goal"])  # fmt: skip
    if kind == "disc, truncated walks":
        return (wosmanip.BallDomain([0.0, 0.0], 1.0), wosmanip.PointSource([0.3, 0.3]),
                {"eps": 1e-4, "max_steps": 4}, None, [0.1, 0.0], ["boundary", "truncated"])  # fmt: skip
    if kind == "disc, weights underflow at c=1e6":
        return (wosmanip.BallDomain([0.0, 0.0], 1.0), wosmanip.PointSource([0.3, 0.3]),
                {"eps": 1e-3, "screening": 1e6}, None, [0.0, 0.0], ["killed"])  # fmt: skip
    if kind == "a distance that turns NaN":
        return (_NanBeyond(0.4), wosmanip.PointSource([0.1, 0.1]), {"eps": 1e-3}, None,
                [0.0, 0.0], ["bad distance"])  # fmt: skip
    raise KeyError(kind)


KINDS = [
    "RR arm, IK points, point source, c=0",
    "planar environment, point source, c=1",
    "disc, goal balls, c=2, escape radius",
    "box, a free and an absorbing axis, goal ball",
    "disc, truncated walks",
    "disc, weights underflow at c=1e6",
    "a distance that turns NaN",
]


@pytest.mark.parametrize("kind", KINDS)
def test_two_joint_loop_gives_the_generic_loops_bits(kind):
    domain, goal, kwargs, box, x0, outcomes = _problem(kind)
    walker = Walker(domain, goal, WalkSettings(**kwargs), box=box)
    x0 = np.asarray(x0, dtype=float)
    assert CompiledBackend().loop(walker.problem) is run_compiled_2d
    rows = {}
    for specialize in (True, False):
        backend = CompiledBackend(specialize=specialize)
        rows[specialize] = backend.run(walker.problem, walker.distance, x0, 5 * BLOCK + 17, 7, 3)
    fast, generic = rows[True], rows[False]
    for name in outcomes:  # the comparison covers these outcomes
        assert generic[:, OUTCOMES[name]].sum() > 0, f"no walk ended as {name!r}"
    assert generic[:, E.S_STEPS].sum() > 0
    np.testing.assert_array_equal(fast, generic)


def test_stopped_walks_leave_the_same_sums():
    domain, goal, kwargs, box, x0, _ = _problem("planar environment, point source, c=1")
    walker = Walker(domain, goal, WalkSettings(**kwargs), box=box)
    c, x0 = domain.compiled, np.asarray(x0, dtype=float)
    stop = np.ones(1, dtype=np.int64)  # set before the first step: every walk is left active
    args = (c.fn, c.data, x0, 3 * BLOCK, BLOCK, np.uint64(0), 0, walker.problem.args, stop, 0)
    fast, generic = run_compiled_2d(*args), E.run_compiled(*args)
    assert fast[:, E.S_COUNT].sum() == 3 * BLOCK and fast[:, E.S_STEPS].sum() == 0
    np.testing.assert_array_equal(fast, generic)


def test_other_problems_stay_in_the_generic_loop():
    n = 3
    ball = Walker(wosmanip.BallDomain(np.zeros(n), 1.0), wosmanip.PointSource(np.zeros(n)))
    assert CompiledBackend().loop(ball.problem) is E.run_compiled
    disc, source = wosmanip.BallDomain([0.0, 0.0], 1.0), wosmanip.PointSource([0.0, 0.0])
    assert CompiledBackend(specialize=False).loop(Walker(disc, source).problem) is E.run_compiled
    box = wosmanip.Box([-0.5, -0.6], [0.5, 0.6], reflecting=[True, False])
    assert CompiledBackend().loop(Walker(disc, source, box=box).problem) is E.run_compiled


def test_estimates_are_the_same_through_the_walker():
    kind = "box, a free and an absorbing axis, goal ball"
    domain, goal, kwargs, box, x0, _ = _problem(kind)
    settings = WalkSettings(n_walks=20_000, seed=3, **kwargs)
    generic = CompiledBackend(specialize=False)
    a = Walker(domain, goal, settings, box=box).estimate(x0)
    b = Walker(domain, goal, settings, box=box, backend=generic).estimate(x0)
    assert (a.value, a.value_se, a.stats) == (b.value, b.value_se, b.stats)
    np.testing.assert_array_equal(a.gradient, b.gradient)
    np.testing.assert_array_equal(a.gradient_se, b.gradient_se)

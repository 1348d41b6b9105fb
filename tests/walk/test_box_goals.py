"""A union of boxes as a goal set, run on the compiled ``rounded_boxes`` kernel.

The model is ``tests/fixtures/box_goals.py``, written outside the package: planning with it is
its file plus one ``GOAL_MODELS`` entry. Its estimates are checked against the exact solution on
a slab (``tests.helpers.check_estimate``: 4 standard errors plus the ε-shell bias, fixed seeds),
and the kernel against the goal-ball kernel, which it must reproduce bit for bit.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np
import pytest

import wosmanip
from tests.fixtures.box_goals import ENTRY, BoxGoals
from tests.helpers import check_estimate, gradient_ratio
from wosmanip.goals import GoalModel
from wosmanip.walk import _goals

pytestmark = pytest.mark.filterwarnings("error::wosmanip.WosmanipWarning")

EPS = 1e-6


class _RoundedPoints(GoalModel):
    """Boxes of zero size rounded by ρ: the goal balls B(c_j, ρ), on the boxes' kernel."""

    kernel: ClassVar[str] = "rounded_boxes"

    def __init__(self, centers, rho):
        self.centers = np.atleast_2d(np.asarray(centers, dtype=float))
        self.rho = float(rho)

    def parameters(self):
        return np.array([self.rho, 1.0])

    def kernel_rows(self):
        return np.hstack([self.centers, np.zeros_like(self.centers)])


@pytest.mark.parametrize("c", [0.0, 2.0])
def test_rounded_points_give_the_goal_ball_estimate_bit_for_bit(c):
    centres = np.array([[0.3, 0.0, 0.1], [-0.2, 0.25, 0.0]])
    dom = wosmanip.BallDomain(np.zeros(3), 1.0)
    s = wosmanip.WalkSettings(n_walks=4000, eps=1e-4, screening=c, seed=3)
    x = np.array([0.0, -0.4, 0.2])
    a = wosmanip.estimate(dom, x, wosmanip.GoalBall(centres, 0.1), s)
    b = wosmanip.estimate(dom, x, _RoundedPoints(centres, 0.1), s)
    assert a.value == b.value and np.array_equal(a.gradient, b.gradient)
    assert a.stats.outcomes == b.stats.outcomes and 0 < a.value < 1


@pytest.mark.parametrize("n", [3, 5])
@pytest.mark.parametrize("c", [0.0, 4.0])
def test_a_slab_goal_matches_the_exact_solution(n, c):
    """Domain 0 < x_0 < 1, goal x_0 >= 0.7 (a box unbounded along the other axes): u depends on
    x_0 only, u = sinh(μ x_0)/sinh(0.7 μ) (x_0/0.7 at c = 0)."""
    mu, g = np.sqrt(c), 0.7
    dom = wosmanip.SlabDomain(n, 0, 0.0, 1.0)
    half = np.full(n, np.inf)
    half[0] = 10.0
    centre = np.zeros(n)
    centre[0] = g + 10.0
    goal = BoxGoals(centre, half)
    x = np.zeros(n)
    x[0], x[1] = 0.35, 0.2
    if c == 0.0:
        u, du, du_max = x[0] / g, 1.0 / g, 1.0 / g
    else:
        u = np.sinh(mu * x[0]) / np.sinh(mu * g)
        du = mu * np.cosh(mu * x[0]) / np.sinh(mu * g)
        du_max = mu * np.cosh(mu * g) / np.sinh(mu * g)
    grad = np.zeros(n)
    grad[0] = du
    s = wosmanip.WalkSettings(n_walks=20_000, eps=EPS, screening=c, seed=11 + n)
    est = wosmanip.estimate(dom, x, goal, s)
    bias = 2 * EPS * du_max
    check_estimate(est, u, grad, bias_u=bias,
                   bias_grad=gradient_ratio(est.safe_radius, n, c) * bias,
                   what=f"slab goal n={n} c={c}")  # fmt: skip
    assert est.stats.outcomes["goal"] > 0 and est.stats.outcomes["boundary"] > 0


def test_the_compiled_distance_is_the_signed_distance_to_the_boxes():
    rng = np.random.default_rng(5)
    goal = BoxGoals([[0.0, 0.0, 0.0, 0.0], [1.0, 0.5, -0.5, 0.2]], [[0.3, 0.1, 0.2, 0.4],
                                                                   [0.2, 0.2, 0.2, 0.2]])  # fmt: skip
    rows = np.ascontiguousarray(goal.kernel_rows())
    gp = np.zeros(_goals.N_GP)
    gp[:2] = goal.parameters()
    points = rng.uniform(-1.0, 2.0, size=(500, 4))
    points[:50] = goal.centers[0] + rng.uniform(-0.25, 0.25, size=(50, 4)) * [1, 0.3, 0.6, 1]
    got = np.array([_goals.goal_distance(_goals.ROUNDED_BOXES, p, rows, gp, 4) for p in points])
    want = np.array([goal.distance(p) for p in points])
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)
    assert np.sum(got < 0) >= 50 and np.sum(got > 0) > 300
    # Rounding by ρ moves the boundary out by exactly ρ.
    gp[0] = 0.05
    rounded = np.array([_goals.goal_distance(_goals.ROUNDED_BOXES, p, rows, gp, 4)
                        for p in points])  # fmt: skip
    np.testing.assert_allclose(rounded, want - 0.05, rtol=0, atol=1e-12)


def test_the_box_goals_plan_by_name_with_one_registry_entry(monkeypatch, tmp_path):
    from wosmanip.cli import main
    from wosmanip.errors import InvalidInputError
    from wosmanip.planning import GOAL_MODELS, STRATEGIES, RobotProblem, plan_robot, settings_for
    from wosmanip.robot import ROBOTS_DIR, load_robot
    from wosmanip.scene import load_scene

    monkeypatch.setitem(GOAL_MODELS, "boxes", ENTRY)  # the registry line
    rr = load_robot("rr")
    s = settings_for(rr, {"goal_model": "boxes", "goal_radius": 0.1, "n_walks": 4000,
                          "strategy": "ascent", "max_steps": 60})  # fmt: skip
    assert not s.walk.importance and not STRATEGIES["guided"].accepts("boxes")
    scene_path = ROBOTS_DIR / "rr_scene.yaml"
    start, goal = np.array([0.785, 0.8]), np.array([[2.042, 0.2]])
    problem = RobotProblem(robot=rr, scene=load_scene(scene_path), scene_path=scene_path,
                           start=start, goals=goal)  # fmt: skip
    result = plan_robot(problem, goal_model="boxes", goal_radius=0.1, walk=s.walk,
                        planner=s.planner)  # fmt: skip
    assert str(result.status) == "reached" and result.metadata["goal_model"] == "boxes"
    assert np.allclose(result.waypoints[-1], goal[0]) and len(result.waypoints) > 3
    guided = settings_for(rr, {"goal_model": "boxes", "strategy": "guided"})
    with pytest.raises(InvalidInputError, match="goal model 'boxes' needs one of \\['ascent'\\]"):
        plan_robot(problem, goal_model="boxes", walk=guided.walk, planner=guided.planner)
    out = tmp_path / "cli"
    code = main(["plan", "--robot", "rr", "--start", "0.785", "0.8", "--goal", "2.042", "0.2",
                 "--goal-model", "boxes", "--goal-radius", "0.1", "--walks", "4000",
                 "--max-steps", "60", "--quiet", "--out", str(out)])  # fmt: skip
    assert code == 0 and (out / "path.json").exists()

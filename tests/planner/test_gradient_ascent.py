"""Planner behaviour on analytic domains: certificates, statuses, serialization."""

from __future__ import annotations

import json

import numpy as np
import pytest

import wosmanip as wm
from wosmanip.planner import PlannerSettings, PlanResult, PlanStatus, plan

WALK = wm.WalkSettings(n_walks=4000, eps=1e-3, screening=1.0, seed=3)


def test_plan_in_a_ball_with_a_central_source_is_straight_and_reaches_the_goal():
    """With the source at the centre of a ball, u is radial, so the path must be the radius."""
    dom = wm.BallDomain(np.zeros(3), 1.0)
    start = np.array([0.7, 0.2, -0.1])
    result = plan(
        dom, start, wm.PointSource(np.zeros(3)), walk=WALK, planner=PlannerSettings(step_max=0.1)
    )
    assert result.status == PlanStatus.REACHED
    assert np.allclose(result.waypoints[-1], 0.0)
    straight = np.linalg.norm(start)
    assert straight <= result.length < 1.02 * straight
    assert result.certified


def test_every_segment_lies_inside_the_safe_ball_of_its_start():
    """The certificate: segment k is shorter than the safe radius at waypoint k."""
    env = wm.PlanarEnvironment(k_r=0.3)
    result = plan(
        env,
        [-8.0, 0.0],
        wm.PointSource([8.0, 0.0]),
        walk=wm.WalkSettings(n_walks=5000, eps=0.01, screening=1.0),
        planner=PlannerSettings(step_max=0.5),
    )
    assert result.status == PlanStatus.REACHED
    seg = result.segment_lengths
    assert np.all(seg < result.safe_radii[:-1])
    assert np.all(result.safe_radii > 0)
    # The independent check: dense points along the segments are in the free space.
    for a, b in zip(result.waypoints[:-1], result.waypoints[1:], strict=True):
        t = np.linspace(0, 1, 20)[:, None]
        assert np.all(env.clearance(a + t * (b - a)) > 0)
    # Around the obstacles: the straight line y = 0 runs through their contact point.
    assert result.length > 16.0


def test_goal_set_reaches_the_nearest_reachable_goal():
    """Several goal configurations: the planner stops at whichever enters the safe ball."""
    dom = wm.BallDomain(np.zeros(2), 1.0)
    goals = np.array([[0.6, 0.0], [-0.6, 0.0]])
    result = plan(dom, [0.3, 0.05], wm.GoalBall(goals, 0.05), walk=WALK)
    assert result.status == PlanStatus.REACHED
    assert result.goal_index == 0
    assert np.allclose(result.waypoints[-1], goals[0])


def _walled(points):
    # Disk of radius 2 cut by a wall |x0| < 0.1: two disconnected halves.
    p = np.atleast_2d(points)
    return np.minimum(2.0 - np.linalg.norm(p, axis=1), np.abs(p[:, 0]) - 0.1)


def test_unreachable_goal_fails_with_no_gradient_after_bounded_redraws():
    """u = 0 in a component without the goal: the gradient is exactly zero, and the planner says so."""
    result = plan(
        _walled,
        [-1.0, 0.0],
        wm.GoalBall([1.0, 0.0], 0.2),
        walk=wm.WalkSettings(n_walks=500, eps=1e-2),
        planner=PlannerSettings(gradient_retries=2),
    )
    assert result.status == PlanStatus.NO_GRADIENT
    assert "3 draws" in result.reason
    assert result.n_walks == 3 * 500


def test_step_and_time_budgets_end_the_plan_with_their_status():
    """Budgets are hard: max_steps and time_budget end the loop with a named status."""
    env = wm.PlanarEnvironment(k_r=0.3)
    src = wm.PointSource([-5.0, 2.0])
    walk = wm.WalkSettings(n_walks=500, eps=0.01, screening=1.0)
    r1 = plan(env, [-8.0, 0.0], src, walk=walk, planner=PlannerSettings(max_steps=3))
    assert r1.status == PlanStatus.MAX_STEPS and len(r1.waypoints) == 4
    r2 = plan(env, [-8.0, 0.0], src, walk=walk, planner=PlannerSettings(time_budget=1e-9))
    assert r2.status == PlanStatus.TIMEOUT


def test_stall_is_detected_when_the_goal_distance_stops_improving():
    """A stall window of one step with a huge tolerance must trip at once."""
    env = wm.PlanarEnvironment(k_r=0.3)
    r = plan(
        env,
        [-8.0, 0.0],
        wm.PointSource([-5.0, 2.0]),
        walk=wm.WalkSettings(n_walks=500, eps=0.01, screening=1.0),
        planner=PlannerSettings(stall_window=1, stall_tolerance=100.0),
    )
    assert r.status == PlanStatus.STALLED


def test_start_in_collision_or_outside_the_limits_is_rejected_with_its_value():
    """Bad input names the configuration and what is wrong with it."""
    env = wm.PlanarEnvironment(k_r=0.3)
    with pytest.raises(wm.InvalidInputError, match=r"start .* in collision"):
        plan(env, [0.0, 3.0], wm.PointSource([8.0, 0.0]))
    box = wm.Box([-9, -9], [9, 9])
    with pytest.raises(wm.InvalidInputError, match="outside the joint limits on axes \\[0\\]"):
        plan(env, [-9.5, 0.0], wm.PointSource([8.0, 0.0]), box=box)
    with pytest.raises(wm.InvalidInputError, match=r"goal .* in collision"):
        plan(env, [-8.0, 0.0], wm.PointSource([0.0, 3.0]))
    with pytest.raises(wm.InvalidInputError, match="expected 2"):
        plan(env, [-8.0, 0.0, 1.0], wm.PointSource([8.0, 0.0]))


def test_result_round_trips_through_json_with_every_field_documented(tmp_path):
    """path.json is the interface to replay and verify: it must load back unchanged."""
    dom = wm.BallDomain(np.zeros(2), 1.0)
    result = plan(
        dom, [0.5, 0.1], wm.PointSource(np.zeros(2)), walk=WALK, metadata={"robot": "none"}
    )
    path = result.to_json(tmp_path / "path.json")
    data = json.loads(path.read_text())
    for key in ("status", "length", "waypoints", "safe_radii", "settings"):
        assert key in data and key in data["fields"]
    back = PlanResult.from_json(path)
    assert back.status == result.status
    assert np.array_equal(back.waypoints, result.waypoints)
    assert back.length == pytest.approx(result.length)
    # plan adds whether the distance is a proven lower bound (the ball's is exact)
    assert back.metadata == result.metadata == {"robot": "none", "lower_bound": True}
    with pytest.raises(wm.InvalidInputError, match="not valid JSON"):
        (tmp_path / "bad.json").write_text("{oops")
        PlanResult.from_json(tmp_path / "bad.json")


def test_same_seed_gives_the_same_path():
    """Seeded reproducibility of a whole plan."""
    env = wm.PlanarEnvironment(k_r=0.3)
    kw = dict(
        walk=wm.WalkSettings(n_walks=2000, eps=0.01, screening=1.0, seed=5),
        planner=PlannerSettings(step_max=0.5),
    )
    a = plan(env, [-8.0, 0.0], wm.PointSource([8.0, 0.0]), **kw)
    b = plan(env, [-8.0, 0.0], wm.PointSource([8.0, 0.0]), **kw)
    assert np.array_equal(a.waypoints, b.waypoints)


def test_uncertain_directions_get_more_walks_up_to_the_budget():
    """Adaptive budgets: walks are added until the direction is certain or max_walks is spent."""
    dom = wm.BallDomain(np.zeros(3), 1.0)
    walk = wm.WalkSettings(n_walks=200, eps=1e-3, screening=1.0, seed=1)
    kw = dict(walk=walk, box=None)
    strict = plan(
        dom,
        [0.6, 0.1, 0.0],
        wm.PointSource(np.zeros(3)),
        **kw,
        planner=PlannerSettings(max_walks=1000, target_direction_se=1e-6),
    )
    loose = plan(
        dom,
        [0.6, 0.1, 0.0],
        wm.PointSource(np.zeros(3)),
        **kw,
        planner=PlannerSettings(max_walks=1000, target_direction_se=10.0),
    )
    n_strict, n_loose = len(strict.gradients), len(loose.gradients)
    assert strict.n_walks == 1000 * n_strict
    assert loose.n_walks == 200 * n_loose
    # More walks per step give more certain directions.
    assert np.median(strict.direction_se) < np.median(loose.direction_se)

"""Pose goals as goal sets: IK solutions filtered by exact Coal, and the one-goal planning loop."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from tests.helpers import make_result
from wosmanip.errors import InvalidInputError
from wosmanip.goal_set import GoalSetSettings, plan_goal_set, pose_goal_set
from wosmanip.planner import PlannerSettings
from wosmanip.planning import RobotProblem, plan_robot
from wosmanip.pose import PoseGoal
from wosmanip.robot import ExactDistance, load_robot
from wosmanip.robot.ik import IKSettings
from wosmanip.scene import load_scene

Q_REF = np.array([0.3, -0.4, 0.2, -2.1, 0.1, 1.9, 0.6])
START = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])


@pytest.fixture(scope="module")
def panda():
    return load_robot("panda")


def _pose_of(robot, q) -> PoseGoal:
    t = robot.fk_frames(q, ["panda_hand_tcp"])[0]
    return PoseGoal(position=t[:3, 3], quaternion=Rotation.from_matrix(t[:3, :3]).as_quat())


def _scene(tmp_path, obstacles: str):
    path = tmp_path / "scene.yaml"
    path.write_text(f"name: test\nobstacles:\n{obstacles}")
    return load_scene(path), path


def test_goal_set_keeps_the_collision_free_solutions_nearest_first(panda, tmp_path):
    """The kept solutions are the nearest first (or the clearest), with exact clearances."""
    scene, _ = _scene(tmp_path, "  []\n")
    exact = ExactDistance(panda, scene)
    settings = GoalSetSettings(ik=IKSettings(n_seeds=24, seed=0), max_goals=5)
    found = pose_goal_set(panda, exact, START, _pose_of(panda, Q_REF), settings)
    assert 1 <= len(found.goals) <= 5 and found.n_in_collision == 0
    assert np.all(np.diff(found.distances) >= 0)
    np.testing.assert_allclose(found.distances, np.linalg.norm(found.goals - START, axis=1))
    for q, clear in zip(found.goals, found.clearances, strict=True):
        assert exact.closest(q).distance == pytest.approx(clear, abs=1e-12) and clear > 1e-6
    by_clearance = pose_goal_set(
        panda,
        exact,
        START,
        _pose_of(panda, Q_REF),
        dataclasses.replace(settings, order="clearance"),
    )
    assert np.all(np.diff(by_clearance.clearances) <= 0)


def test_an_unreachable_pose_fails_with_the_best_residual(panda, tmp_path):
    scene, path = _scene(tmp_path, "  []\n")
    goal = PoseGoal(position=[2.0, 0.0, 0.5], quaternion=[1, 0, 0, 0])
    problem = RobotProblem(robot=panda, scene=scene, scene_path=path, start=START)
    with pytest.raises(InvalidInputError) as err:
        plan_robot(problem, goal_pose=goal, goal_set=GoalSetSettings(ik=IKSettings(n_seeds=8)))
    text = str(err.value)
    assert "is unreachable: no IK solution" in text and "best residual" in text
    # The arm reaches about 0.86 m from its shoulder at z = 0.333 m: the best miss is > 1 m.
    best = float(text.split("best residual ")[1].split(" m")[0])
    assert best > 1.0 and "\n" not in text


def test_a_pose_reachable_only_in_collision_says_so(panda, tmp_path):
    """A ball around the target point: every solution puts the hand inside it."""
    goal = _pose_of(panda, Q_REF)
    x, y, z = goal.position
    scene, path = _scene(
        tmp_path, f"  - {{name: ball, type: sphere, radius: 0.06, position: [{x}, {y}, {z}]}}\n"
    )
    problem = RobotProblem(robot=panda, scene=scene, scene_path=path, start=START)
    with pytest.raises(InvalidInputError) as err:
        plan_robot(problem, goal_pose=goal, goal_set=GoalSetSettings(ik=IKSettings(n_seeds=8)))
    text = str(err.value)
    assert "reachable only in collision" in text and "no collision-free solution" in text
    assert "'ball'" in text and "best residual" in text and "\n" not in text


def test_joint_goals_and_a_pose_goal_together_are_refused(panda, tmp_path):
    scene, path = _scene(tmp_path, "  []\n")
    problem = RobotProblem(robot=panda, scene=scene, scene_path=path, start=START, goals=Q_REF)
    with pytest.raises(InvalidInputError, match="not both"):
        plan_robot(problem, goal_pose=_pose_of(panda, Q_REF))
    empty = RobotProblem(robot=panda, scene=scene, scene_path=path, start=START)
    with pytest.raises(InvalidInputError, match="no goal"):
        plan_robot(empty)


def test_the_goal_set_loop_stops_at_the_first_goal_reached_and_shares_the_budget():
    goals = np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])
    budgets = []

    def plan_one(goal, settings):
        budgets.append(settings.time_budget)
        res = make_result([0.0, 0.0], goal[0], 3, {"robot": "rr"})
        res = dataclasses.replace(res, n_walks=10, timings={"total_s": 0.0})
        if np.allclose(goal[0], goals[0]):
            return dataclasses.replace(res, status="timeout", goal_index=-1)
        return res

    result, records = plan_goal_set(plan_one, goals, PlannerSettings(time_budget=30.0), attempts=3)
    assert result.success and result.goal_index == 1
    np.testing.assert_array_equal(result.goal, goals)
    np.testing.assert_array_equal(result.waypoints[-1], goals[1])
    assert [r["status"] for r in records] == ["timeout", "reached"]
    assert result.n_walks == 20  # both attempts count
    assert budgets[0] == pytest.approx(10.0, rel=1e-3) and budgets[1] == pytest.approx(
        15.0, rel=1e-2
    )
    assert "goal 1 of a set of 3" in result.reason


def test_the_goal_set_loop_reports_every_failed_attempt():
    goals = np.array([[1.0, 0.0], [0.0, 1.0]])

    def plan_one(goal, settings):
        res = make_result([0.0, 0.0], goal[0], 3, {"robot": "rr"})
        return dataclasses.replace(res, status="stalled", goal_index=-1, timings={})

    result, records = plan_goal_set(plan_one, goals, PlannerSettings(time_budget=5.0), attempts=5)
    assert not result.success and result.goal_index == -1 and len(records) == 2
    assert "none of the 2 goals tried was reached (0: stalled, 1: stalled)" in result.reason


@pytest.mark.slow
def test_panda_pose_goal_in_a_shelf_reaches_an_ik_solution_with_the_pose_exact(panda):
    """The issue's showcase: MotionBenchMaker bookshelf_small problem 1, its goal given as the
    pose of panda_hand_tcp; the reached configuration is checked by FK and by verify."""
    from wosmanip.robot.model import ROBOTS_DIR
    from wosmanip.scene import load_motion_request
    from wosmanip.verify import verify_path
    from wosmanip.walk import WalkSettings

    folder = ROBOTS_DIR / "mbm" / "panda" / "bookshelf_small"
    request = load_motion_request(folder / "request0001.yaml")
    start, goals = request.to_vectors(panda.planning_joints, ignore=panda.locked)
    goal = _pose_of(panda, goals[0])
    problem = RobotProblem(
        robot=panda,
        scene=load_scene(folder / "scene0001.yaml"),
        scene_path=folder / "scene0001.yaml",
        start=start,
    )
    result = plan_robot(
        problem,
        goal_model="ball",
        walk=WalkSettings(n_walks=64, eps=2e-3, screening=10.0, seed=0, importance=True),
        planner=PlannerSettings(
            strategy="guided", step_max=0.5, step_fraction=0.9, time_budget=60.0, progress=False
        ),
        goal_pose=goal,
        goal_set=GoalSetSettings(ik=IKSettings(n_seeds=32)),
    )
    assert result.success, result.reason
    info = result.metadata["pose_goal"]
    assert info["n_kept"] == len(result.goal) >= 1 and info["reached"] == result.goal_index
    np.testing.assert_array_equal(result.waypoints[-1], result.goal[result.goal_index])
    t = panda.fk_frames(result.waypoints[-1], ["panda_hand_tcp"])[0]
    assert np.linalg.norm(t[:3, 3] - goal.position) <= goal.position_tolerance
    assert Rotation.from_matrix(goal.rotation.T @ t[:3, :3]).magnitude() <= 1e-3
    assert result.timings["ik_s"] > 0
    assert verify_path(result).ok

"""``RobotProblem.from_request``: the one place a MoveIt motion request becomes a problem (the
CLI, ``bench mbm``, ``bench startup`` and the demo all go through it)."""

from __future__ import annotations

import numpy as np
import pytest

from wosmanip.errors import InvalidInputError
from wosmanip.planning import RobotProblem, plan_robot
from wosmanip.robot import ROBOTS_DIR, load_robot
from wosmanip.scene import load_motion_request, load_scene

SCENES = ROBOTS_DIR / "scenes"


@pytest.fixture(scope="module")
def panda():
    return load_robot("panda")


def test_joint_goals_carry_the_start_goals_and_tolerance_box(panda):
    request = load_motion_request(SCENES / "panda_request.yaml")
    scene = load_scene(SCENES / "table.yaml")
    problem = RobotProblem.from_request(request, panda, scene, scene_path=SCENES / "table.yaml")
    # the fingers of the start state are held by the robot, and dropped
    assert np.array_equal(problem.start, [-0.98, 1.15, 1.42, -2.25, -0.88, 1.85, -0.31])
    assert np.array_equal(problem.goals, [[-0.45, 0.89, -0.28, -1.34, 0.61, 2.16, 0.11]])
    assert problem.goal_tolerances.shape == (1, 7, 2)
    assert np.all(problem.goal_tolerances == 0.001)
    assert problem.goal_pose is None and problem.scene is scene
    region = problem.goal_region()
    assert np.allclose(region[0]["lower"], problem.goals[0] - 0.001)


def test_a_pose_goal_rides_on_the_problem_and_cannot_be_given_twice(panda):
    request = load_motion_request(SCENES / "panda_pose_request.yaml")
    problem = RobotProblem.from_request(request, panda, load_scene(SCENES / "table_moveit.yaml"))
    assert problem.goal_pose == request.pose_goal and problem.goal_pose is not None
    assert problem.goals.shape == (0, 7) and problem.goal_tolerances is None
    with pytest.raises(InvalidInputError, match="has a pose goal already"):
        plan_robot(problem, goal_pose=request.pose_goal)


def test_a_request_joint_the_robot_neither_plans_nor_holds_is_one_clear_error(panda, tmp_path):
    text = (SCENES / "panda_request.yaml").read_text().replace("panda_finger_joint2", "gripper_x")
    path = tmp_path / "request.yaml"
    path.write_text(text)
    with pytest.raises(InvalidInputError, match=r"\['gripper_x'\] are not planning joints"):
        RobotProblem.from_request(load_motion_request(path), panda,
                                  load_scene(SCENES / "table.yaml"))  # fmt: skip

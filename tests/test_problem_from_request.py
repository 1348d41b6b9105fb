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


def _request_with_goal_joint1(tmp_path, value: float):
    text = (SCENES / "panda_request.yaml").read_text()
    text = text.replace("{joint_name: panda_joint1, position: -0.45,",
                        f"{{joint_name: panda_joint1, position: {value!r},")  # fmt: skip
    path = tmp_path / "request.yaml"
    path.write_text(text)
    return load_motion_request(path)


def test_a_value_just_past_a_limit_is_moved_onto_it_and_said_so(panda, tmp_path):
    """URDF limits written to 5 decimals (Fetch's ±3.14159) put requests made with the exact
    value just outside: within LIMIT_TOLERANCE the value goes onto the limit, with a note in
    ``adjusted``; farther out it stays, and ``check_free`` refuses it in one line."""
    from wosmanip.planning import LIMIT_TOLERANCE, check_free

    scene = load_scene(SCENES / "table.yaml")
    upper = float(panda.upper[0])
    near = RobotProblem.from_request(_request_with_goal_joint1(tmp_path, upper + 2e-6), panda,
                                     scene)  # fmt: skip
    assert near.goals[0, 0] == upper
    assert np.array_equal(near.goals[0, 1:], [0.89, -0.28, -1.34, 0.61, 2.16, 0.11])
    (note,) = near.adjusted
    assert "goal[0] joint 'panda_joint1'" in note and "2e-06 past its limit" in note
    far_value = upper + 10 * LIMIT_TOLERANCE
    far = RobotProblem.from_request(_request_with_goal_joint1(tmp_path, far_value), panda, scene)
    assert far.goals[0, 0] == far_value and far.adjusted == ()
    with pytest.raises(InvalidInputError, match=r"'panda_joint1' = 2\.8974 is outside its limits"):
        check_free(far)


def test_the_plan_records_what_the_request_adjusted():
    """A Fetch goal 2.6e-6 rad past its roll limit (shipped MBM subset): the plan's metadata
    lists the move, whatever the plan's outcome (a 0.5 s budget here)."""
    from wosmanip.planner import PlannerSettings

    folder = ROBOTS_DIR / "mbm" / "fetch" / "bookshelf_small"
    request = load_motion_request(folder / "request0001.yaml")
    scene = load_scene(folder / "scene0001.yaml")
    robot = load_robot("fetch", group=request.group_name, start_state=request.start)
    problem = RobotProblem.from_request(request, robot, scene)
    assert len(problem.adjusted) == 1
    result = plan_robot(problem, goal_model="ball",
                        planner=PlannerSettings(strategy="guided", time_budget=0.5))  # fmt: skip
    assert result.metadata["request_adjusted"] == list(problem.adjusted)


def test_a_goal_pose_that_is_not_a_pose_goal_is_one_clear_error(panda):
    with pytest.raises(
        InvalidInputError, match=r"goal_pose must be a wosmanip\.PoseGoal, got list"
    ):
        RobotProblem(robot=panda, scene=load_scene(SCENES / "table.yaml"), scene_path=None,
                     start=np.zeros(7), goal_pose=[0.5, 0.0, 0.4])  # fmt: skip

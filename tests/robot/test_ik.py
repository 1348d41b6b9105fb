"""Pose goals: multi-start IK, its goal set, and the errors for poses that cannot be planned to."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from wosmanip.errors import InvalidInputError
from wosmanip.pose import PoseGoal
from wosmanip.robot import load_robot
from wosmanip.robot.ik import IKSettings, pose_residual, solve_ik

#: A Panda configuration with its hand over the table, away from the limits [rad].
Q_REF = np.array([0.3, -0.4, 0.2, -2.1, 0.1, 1.9, 0.6])


@pytest.fixture(scope="module")
def panda():
    return load_robot("panda")


def _pose_of(robot, q, frame="panda_hand_tcp", **kwargs) -> PoseGoal:
    t = robot.fk_frames(q, [frame])[0]
    quat = Rotation.from_matrix(t[:3, :3]).as_quat()
    return PoseGoal(position=t[:3, 3], quaternion=quat, frame=frame, **kwargs)


def test_every_ik_solution_puts_the_frame_on_the_pose_by_forward_kinematics(panda):
    """Checked independently of the solver: FK of each solution against the target pose."""
    goal = _pose_of(panda, Q_REF)
    result = solve_ik(panda, goal, seeds=np.zeros(7), settings=IKSettings(n_seeds=24, seed=1))
    assert len(result.solutions) >= 2  # a 7-DoF arm: several distinct configurations
    target = panda.fk_frames(Q_REF, ["panda_hand_tcp"])[0]
    for q, dp, angle in zip(
        result.solutions, result.position_errors, result.orientation_errors, strict=True
    ):
        assert panda.within_limits(q)
        t = panda.fk_frames(q, ["panda_hand_tcp"])[0]
        assert np.linalg.norm(t[:3, 3] - target[:3, 3]) == pytest.approx(dp, abs=1e-12)
        assert dp <= goal.position_tolerance
        rot = Rotation.from_matrix(target[:3, :3].T @ t[:3, :3]).magnitude()
        assert rot == pytest.approx(angle, abs=1e-9) and rot <= 1e-3
    gaps = np.linalg.norm(result.solutions[:, None] - result.solutions[None], axis=2)
    assert np.all(gaps[~np.eye(len(gaps), dtype=bool)] > IKSettings().distinct)


def test_ik_is_reproducible_for_a_seed(panda):
    goal = _pose_of(panda, Q_REF)
    a = solve_ik(panda, goal, settings=IKSettings(n_seeds=8, seed=3))
    b = solve_ik(panda, goal, settings=IKSettings(n_seeds=8, seed=3))
    np.testing.assert_array_equal(a.solutions, b.solutions)


def test_xyz_euler_tolerance_is_measured_as_moveit_does(panda):
    """MoveIt's default parameterization: intrinsic XYZ angles of R_target^T R."""
    goal = _pose_of(panda, Q_REF, orientation_error="xyz_euler")
    q = Q_REF.copy()
    q[6] += 0.01  # joint 7 turns the hand about its z axis (panda_hand_tcp's z)
    dp, do = pose_residual(panda, q, goal)
    assert dp < 1e-12
    np.testing.assert_allclose(np.abs(do), [0.0, 0.0, 0.01], atol=1e-9)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"quaternion": [0, 0, 0, 0]}, "goal pose quaternion must be a unit quaternion"),
        ({"quaternion": [0, 0, 0, 2]}, "of norm 2"),
        ({"position": [0.1, float("nan"), 0.2]}, "must be 3 finite numbers"),
        ({"position_tolerance": -1e-3}, "position tolerance [m] must be a finite number > 0"),
        ({"orientation_tolerance": 0.0}, "orientation tolerance [rad] must be a finite number > 0"),
        ({"orientation_error": "euler"}, "orientation_error must be one of"),
    ],
)
def test_bad_pose_goals_are_refused_in_one_line(kwargs, message):
    args = {"position": [0.3, 0.0, 0.5], "quaternion": [1, 0, 0, 0], **kwargs}
    with pytest.raises(InvalidInputError) as err:
        PoseGoal(**args)
    assert message in str(err.value) and "\n" not in str(err.value)


def test_an_unknown_goal_frame_lists_the_links(panda):
    goal = PoseGoal(position=[0.3, 0, 0.5], quaternion=[1, 0, 0, 0], frame="gripper")
    with pytest.raises(InvalidInputError, match="no frame 'gripper' for the goal pose; its links"):
        solve_ik(panda, goal)


def test_a_pose_in_another_reference_frame_is_refused(panda):
    goal = PoseGoal(position=[0.3, 0, 0.5], quaternion=[1, 0, 0, 0], reference_frame="camera")
    with pytest.raises(InvalidInputError, match="given in frame 'camera'"):
        solve_ik(panda, goal)

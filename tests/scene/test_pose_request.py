"""MoveIt requests whose goal is a pose: position and orientation constraints."""

from __future__ import annotations

import numpy as np
import pytest

from wosmanip.errors import InvalidInputError
from wosmanip.scene import load_motion_request

POSITION = """    position_constraints:
      - header: {frame_id: panda_link0}
        link_name: panda_hand_tcp
        target_point_offset: {x: 0, y: 0, z: 0}
        constraint_region:
          primitives: [{type: PRIM, dimensions: DIMS}]
          primitive_poses: [{position: {x: 0.4, y: -0.1, z: 0.5},
                             orientation: {x: 0, y: 0, z: 0, w: 1}}]
        weight: 1.0
"""
ORIENTATION = """    orientation_constraints:
      - header: {frame_id: panda_link0}
        link_name: LINK
        orientation: {x: 1, y: 0, z: 0, w: 0}
        absolute_x_axis_tolerance: 0.01
        absolute_y_axis_tolerance: 0.02
        absolute_z_axis_tolerance: 0.03
        PARAM
        weight: 1.0
"""
START = """start_state:
  joint_state:
    name: [panda_joint1]
    position: [0.0]
"""


def _request(tmp_path, prim=2, dims="[0.001]", link="panda_hand_tcp", param="", extra=""):
    body = (
        START
        + "goal_constraints:\n  - "
        + POSITION.replace("PRIM", str(prim)).replace("DIMS", dims).lstrip()
        + ORIENTATION.replace("LINK", link).replace("PARAM", param)
        + extra
    )
    path = tmp_path / "request.yaml"
    path.write_text(body)
    return path


def test_a_pose_goal_request_becomes_a_pose_goal(tmp_path):
    """Sphere radius -> position tolerance; per-axis tolerances; MoveIt's default XYZ Euler."""
    req = load_motion_request(_request(tmp_path))
    goal = req.pose_goal
    assert req.goals == () and goal is not None
    np.testing.assert_allclose(goal.position, [0.4, -0.1, 0.5])
    np.testing.assert_allclose(goal.quaternion, [1, 0, 0, 0])
    assert goal.frame == "panda_hand_tcp" and goal.reference_frame == "panda_link0"
    assert goal.position_tolerance == 0.001
    np.testing.assert_allclose(goal.orientation_tolerance, [0.01, 0.02, 0.03])
    assert goal.orientation_error == "xyz_euler"


def test_a_box_region_gives_its_inscribed_ball_and_parameterization_1_a_rotation_vector(tmp_path):
    """Conservative: a point within the smallest half-side lies in the box."""
    req = load_motion_request(
        _request(tmp_path, prim=1, dims="[0.004, 0.002, 0.01]", param="parameterization: 1")
    )
    assert req.pose_goal.position_tolerance == pytest.approx(0.001)
    assert req.pose_goal.orientation_error == "rotation_vector"


def test_to_vectors_of_a_pose_request_has_no_goal_configurations(tmp_path):
    start, goals = load_motion_request(_request(tmp_path)).to_vectors(["panda_joint1"])
    assert start.shape == (1,) and goals.shape == (0, 1)


@pytest.mark.parametrize(
    ("kwargs", "field", "words"),
    [
        ({"link": "panda_link7"}, "link_name", ["'panda_hand_tcp'", "'panda_link7'", "one link"]),
        ({"prim": 3, "dims": "[0.1, 0.01]"}, "type", ["type 3 is not supported", "SPHERE"]),
        ({"dims": "[0.1, 0.2]"}, "dimensions", ["a SPHERE takes 1 dimension"]),
        ({"param": "parameterization: 2"}, "parameterization", ["must be 0 (XYZ Euler"]),
        ({"dims": "[-0.1]"}, "position tolerance [m]", ["must be a finite number > 0"]),
        (
            {"extra": "  - joint_constraints: [{joint_name: panda_joint1, position: 0}]\n"},
            "goal_constraints",
            ["must be the only entry"],
        ),
    ],
)
def test_pose_request_errors_name_the_file_and_field(tmp_path, kwargs, field, words):
    path = _request(tmp_path, **kwargs)
    with pytest.raises(InvalidInputError) as err:
        load_motion_request(path)
    msg = str(err.value)
    assert str(path) in msg and err.value.name == field, (msg, err.value.name)
    for word in words:
        assert word in msg, f"{word!r} not in {msg!r}"


def test_a_position_constraint_without_an_orientation_constraint_is_refused(tmp_path):
    body = (
        START
        + "goal_constraints:\n  - "
        + POSITION.replace("PRIM", "2").replace("DIMS", "[0.001]").lstrip()
    )
    path = tmp_path / "request.yaml"
    path.write_text(body)
    with pytest.raises(InvalidInputError, match="'orientation_constraints' must hold exactly one"):
        load_motion_request(path)


def test_a_nonzero_target_point_offset_is_refused(tmp_path):
    path = _request(tmp_path)
    path.write_text(path.read_text().replace("{x: 0, y: 0, z: 0}", "{x: 0, y: 0, z: 0.1}"))
    with pytest.raises(InvalidInputError, match="'target_point_offset' must be zero"):
        load_motion_request(path)


def test_the_shipped_pose_request_is_the_fk_pose_of_the_mbm_goal():
    """robots/scenes/panda_pose_request.yaml is MotionBenchMaker's bookshelf_small problem 1
    with its goal configuration replaced by that configuration's hand pose."""

    from wosmanip.robot import ROBOTS_DIR, load_robot
    from wosmanip.robot.ik import pose_residual

    panda = load_robot("panda")
    req = load_motion_request(ROBOTS_DIR / "scenes" / "panda_pose_request.yaml")
    mbm = load_motion_request(ROBOTS_DIR / "mbm" / "panda" / "bookshelf_small" / "request0001.yaml")
    start, goals = mbm.to_vectors(panda.planning_joints, ignore=panda.locked)
    np.testing.assert_array_equal(
        req.to_vectors(panda.planning_joints, ignore=panda.locked)[0], start
    )
    dp, do = pose_residual(panda, goals[0], req.pose_goal)
    assert dp < 1e-12 and np.max(np.abs(do)) < 1e-9

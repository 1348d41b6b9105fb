"""Lifting a held object off its support (``wosmanip.lift``) on MBM Panda grasps."""

from __future__ import annotations

import numpy as np
import pytest

from wosmanip.errors import InvalidInputError
from wosmanip.lift import UP, lift_off
from wosmanip.planning import RobotProblem, robot_in_scene
from wosmanip.robot import ROBOTS_DIR, load_robot
from wosmanip.robot.attached import grasped_object, object_supports, take_from_scene
from wosmanip.robot.distance import COLLISION_TOLERANCE, ExactDistance
from wosmanip.scene import load_motion_request, load_scene

MBM = ROBOTS_DIR / "mbm" / "panda"


def _grasp(scene_name: str, index: int):
    """(robot holding the grasped object, scene without it, grasp, object name)."""
    scene = load_scene(MBM / scene_name / f"scene{index:04d}.yaml")
    request = load_motion_request(MBM / scene_name / f"request{index:04d}.yaml")
    robot = robot_in_scene(load_robot("panda", start_state=request.start), scene)
    problem = RobotProblem.from_request(request, robot, scene)
    grasp = problem.goals[0]
    name = grasped_object(robot, scene, grasp)
    held, rest = take_from_scene(robot, scene, name, grasp)
    return held, rest, grasp, name


@pytest.fixture(scope="module")
def sunk():
    """bookshelf_tall #3: Can6 stands 10 mm inside shelf_bottom (MBM's scene)."""
    return _grasp("bookshelf_tall", 3)


def test_a_can_sunk_in_its_board_is_lifted_straight_up_until_clear_and_certified(sunk):
    robot, scene, grasp, name = sunk
    assert object_supports(robot, scene, grasp, name, tolerance=COLLISION_TOLERANCE) == (
        "shelf_bottom/0",
    )
    assert ExactDistance(robot, scene).closest(grasp).distance < -0.009  # why a lift is needed
    lift = lift_off(robot, scene, grasp, name)
    assert lift.ok and lift.supports == ("shelf_bottom/0",)
    # 10 mm out of the board and 2 mm clear: 12 mm in steps of 2.
    assert lift.height == pytest.approx(0.012) and lift.clearance >= 0.002
    fid = robot.frame_id(robot.ee_frame)
    a = robot.forward(lift.waypoints[0]).oMf[fid]
    a_t, a_r = a.translation.copy(), a.rotation.copy()  # forward's data is reused
    b = robot.forward(lift.end).oMf[fid]
    move = b.translation - a_t
    assert move[2] == pytest.approx(lift.height, abs=5e-4)  # up, in a straight line
    assert np.linalg.norm(move[:2]) < 5e-4
    assert np.linalg.norm(b.rotation - a_r) < 2e-3  # the orientation kept
    # At its end the whole robot, object included, is free in the whole scene.
    assert object_supports(robot, scene, lift.end, name, tolerance=COLLISION_TOLERANCE) == ()
    assert ExactDistance(robot, scene).closest(lift.end).distance > 0


def test_a_lift_that_meets_the_board_above_is_not_certified_and_says_where():
    """bookshelf_small #2 asks 15 mm for 5 mm of clearance: straight up, the wrist meets the
    board above at 14 mm, and so it does up and back out along the approach (tried next: the
    lift returned is that one, and it moved back as well as up)."""
    robot, scene, grasp, name = _grasp("bookshelf_small", 2)
    up = lift_off(robot, scene, grasp, name, directions=[UP], clearance=0.005)
    assert not up.ok
    assert any("in collision" in p for p in up.reports[1].problems)  # the rest of the scene
    assert up.reports[0].ok  # the robot without the can clears the board it stood on
    both = lift_off(robot, scene, grasp, name, clearance=0.005)
    assert not both.ok
    fid = robot.frame_id(robot.ee_frame)
    a = robot.forward(both.waypoints[0]).oMf[fid].translation.copy()
    move = robot.forward(both.end).oMf[fid].translation - a
    assert np.linalg.norm(move[:2]) == pytest.approx(move[2], rel=0.05)  # 45° up and back
    # The default 2 mm of clearance is reached straight up before the wrist meets the board.
    assert lift_off(robot, scene, grasp, name).ok


def test_an_object_that_touches_nothing_needs_no_lift():
    robot, scene, grasp, name = _grasp("box", 1)
    assert object_supports(robot, scene, grasp, name, tolerance=COLLISION_TOLERANCE) == ()
    assert lift_off(robot, scene, grasp, name) is None


@pytest.mark.parametrize(
    ("kwargs", "words"),
    [({"max_height": 0.004}, ["'Can6'", "shelf_bottom/0", "needs 0.002 m"]),
     ({"directions": [(0.0, 0.0, 0.0)]}, ["lift direction [0.0, 0.0, 0.0]", "non-zero"]),
     ({"name": "Can9"}, ["holds no object named 'Can9'", "Can6"]),
     ({"step": 0.0}, ["step must be", "> 0"]),
     ({"clearance": float("nan")}, ["clearance must be"])],
)  # fmt: skip
def test_bad_lifts_are_one_clear_error(sunk, kwargs, words):
    robot, scene, grasp, name = sunk
    kwargs = {"name": name, **kwargs}
    with pytest.raises(InvalidInputError) as err:
        lift_off(robot, scene, grasp, **kwargs)
    message = str(err.value)
    assert "\n" not in message and all(w in message for w in words), message


def test_a_lowering_is_the_lift_run_down_onto_the_board(sunk):
    """``lower_onto`` from the top of the lift, by the lift's height, brings the hand back to
    its grasp pose (the can on its board again, to within the steps' Newton tolerance; the
    redundant arm's joints need not return) and is certified with that contact allowed; bad
    input is one line each."""
    from wosmanip.lift import lower_onto

    robot, scene, grasp, name = sunk
    up = lift_off(robot, scene, grasp, name)
    down = lower_onto(robot, scene, up.end, name, up.supports, up.height)
    assert down.ok and down.lowered and len(down.waypoints) == len(up.waypoints)
    fid = robot.model.getFrameId(robot.ee_frame)
    back, start = (robot.forward(q).oMf[fid].copy() for q in (down.end, grasp))
    assert np.linalg.norm(back.translation - start.translation) < 1e-6  # the 7th joint may
    assert np.allclose(back.rotation, start.rotation, atol=1e-6)  # differ: the hand may not
    assert object_supports(robot, scene, down.end, name, tolerance=COLLISION_TOLERANCE)
    assert up.reversed().lowered and np.array_equal(up.reversed().end, grasp)
    for kwargs, words in (({"height": 0.0}, "height must be"),
                          ({"supports": ["shelf_x"]}, "['shelf_x'] of 'Can6' are not obstacles")):  # fmt: skip
        args = {"supports": up.supports, "height": up.height, **kwargs}
        with pytest.raises(InvalidInputError) as err:
            lower_onto(robot, scene, up.end, name, args["supports"], args["height"])
        assert "\n" not in str(err.value) and words in str(err.value)

"""The retreat out of a grasp backs the gripper out along its own approach axis."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from wosmanip.planning.strategies import _retreat_guide
from wosmanip.robot import load_robot
from wosmanip.robot.model import ROBOTS_DIR
from wosmanip.scene import load_motion_request


@pytest.mark.parametrize("name, axis", [("panda", (0, 0, 1)), ("fetch", (1, 0, 0))])
def test_the_retreat_moves_the_gripper_back_along_its_approach_axis(name, axis):
    if name == "fetch":
        req = load_motion_request(ROBOTS_DIR / "mbm" / "fetch" / "box" / "request0001.yaml")
        robot = load_robot("fetch", group=req.group_name, start_state=req.start)
    else:
        robot = load_robot(name)
    assert robot.approach_axis == tuple(float(a) for a in axis)
    q = 0.5 * (robot.lower + robot.upper) + 0.1
    retreat = _retreat_guide(robot)
    v = retreat(q)
    fid = robot.frame_id(robot.ee_frame)
    before = robot.forward(q).oMf[fid].copy()
    after = robot.forward(q + 1e-4 * v / np.linalg.norm(v)).oMf[fid].copy()
    # The motion in the gripper's own frame: backward along the approach axis, nothing else.
    local = pin.log6(before.actInv(after)).vector
    move = local[:3] / np.linalg.norm(local[:3])
    assert move @ np.asarray(axis, dtype=float) < -0.999
    assert np.linalg.norm(local[3:]) < 1e-3 * np.linalg.norm(local[:3])

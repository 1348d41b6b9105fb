"""Requests keep their tolerances: the joint tolerance box is the goal region, recorded and
verified; what cannot be honoured is refused."""

from __future__ import annotations

import json

import numpy as np
import pytest
import yaml

from wosmanip.cli import main
from wosmanip.errors import InvalidInputError
from wosmanip.scene import load_motion_request
from wosmanip.scene.request import motion_request_from_dict
from wosmanip.verify import verify_path


def _rr_request(path, tolerance):
    doc = {
        "start_state": {"joint_state": {"name": ["joint1", "joint2"], "position": [0.785, 0.8]}},
        "goal_constraints": [
            {
                "joint_constraints": [
                    {"joint_name": "joint1", "position": 2.042, "tolerance_above": tolerance,
                     "tolerance_below": tolerance, "weight": 1.0},
                    {"joint_name": "joint2", "position": 0.2, "tolerance_above": 2 * tolerance,
                     "tolerance_below": tolerance, "weight": 1.0},
                ]
            }
        ],
    }  # fmt: skip
    path.write_text(yaml.safe_dump(doc))
    return path


def test_tolerances_become_per_joint_below_and_above_offsets(tmp_path):
    """Missing tolerances are 0 (the goal value exactly), as in moveit_msgs."""
    request = load_motion_request(_rr_request(tmp_path / "r.yaml", 0.05))
    tol = request.goal_tolerances(["joint1", "joint2"])
    np.testing.assert_array_equal(tol, [[[0.05, 0.05], [0.05, 0.1]]])
    bare = motion_request_from_dict(
        {"goal_constraints": [{"joint_constraints": [{"joint_name": "a", "position": 1.0}]}]}
    )
    np.testing.assert_array_equal(bare.goal_tolerances(["a"]), [[[0.0, 0.0]]])


def test_a_constraint_on_a_locked_joint_outside_its_tolerance_is_refused():
    """Panda's fingers are locked at 0.04 m: a goal asking 0.02 ± 0.001 cannot be honoured."""
    doc = {"goal_constraints": [{"joint_constraints": [
        {"joint_name": "j1", "position": 0.5},
        {"joint_name": "finger", "position": 0.02, "tolerance_above": 0.001,
         "tolerance_below": 0.001},
    ]}]}  # fmt: skip
    request = motion_request_from_dict(doc)
    with pytest.raises(InvalidInputError, match=r"'finger' is locked at 0.04, outside its goal "
                       r"tolerance \[0.019, 0.021\]"):  # fmt: skip
        request.goal_tolerances(["j1"], locked={"finger": 0.04})
    request.goal_tolerances(["j1"], locked={"finger": 0.0205})


def test_the_tolerance_box_is_the_goal_region_recorded_reached_and_verified(tmp_path):
    """The RR arm with a request of tolerance 0.15 rad: path.json records the box and the
    inscribed ball; the ascent stops on entering the ball, inside the box, and verifies."""
    request = _rr_request(tmp_path / "r.yaml", 0.15)
    out = tmp_path / "rr"
    code = main(["plan", "--robot", "rr", "--request", str(request), "--walks", "20000",
                 "--quiet", "--out", str(out)])  # fmt: skip
    assert code == 0
    doc = json.loads((out / "path.json").read_text())
    (region,) = doc["metadata"]["goal_region"]
    assert region["center"] == [2.042, 0.2]
    np.testing.assert_allclose(region["lower"], [1.892, 0.05])
    np.testing.assert_allclose(region["upper"], [2.192, 0.5])
    assert region["inscribed_radius"] == 0.15
    end = np.array(doc["waypoints"][-1])
    gap = np.linalg.norm(end - [2.042, 0.2])
    assert 0.149 < gap <= 0.15  # ended on entering the region, not at its centre
    assert "goal region 0 entered the safe ball" in doc["reason"]
    report = verify_path(out / "path.json")
    assert report.ok and report.reaches_goal and report.certified

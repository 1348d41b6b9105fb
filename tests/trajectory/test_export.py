"""Trajectory files: the MoveIt YAML read back keeps every sample within the limits; CSV; JSON."""

from __future__ import annotations

import csv
import dataclasses
import json

import numpy as np
import pytest
import yaml

from tests.helpers import make_result
from wosmanip.errors import InvalidInputError
from wosmanip.planner import PlanResult
from wosmanip.trajectory.export import read_moveit_yaml, write_csv, write_moveit_yaml
from wosmanip.trajectory.timing import DEFAULT_ACCELERATION_LIMITS, time_waypoints

VEL = np.array([2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61])
ACC = np.array(DEFAULT_ACCELERATION_LIMITS["panda"])
NAMES = tuple(f"panda_joint{j}" for j in range(1, 8))


@pytest.fixture(scope="module")
def trajectory():
    rng = np.random.default_rng(7)
    w = np.cumsum(rng.normal(scale=0.4, size=(6, 7)), axis=0)
    return time_waypoints(w, VEL, ACC, joint_names=NAMES)


def test_moveit_yaml_read_back_respects_every_limit_at_every_sample(trajectory, tmp_path):
    """What a MoveIt controller would execute: every point within the robot's limits."""
    path = write_moveit_yaml(trajectory, tmp_path / "trajectory.yaml", frame_id="panda_link0")
    back = read_moveit_yaml(path, velocity_limits=VEL, acceleration_limits=ACC)
    assert back.joint_names == NAMES
    assert len(back.times) == len(trajectory.times)
    dv, da = back.limit_excess()
    assert dv <= 1e-6 and da <= 1e-6, (dv, da)
    np.testing.assert_array_equal(back.positions, trajectory.positions)  # full precision
    np.testing.assert_array_equal(back.velocities, trajectory.velocities)
    np.testing.assert_array_equal(back.accelerations, trajectory.accelerations)
    np.testing.assert_allclose(back.times, trajectory.times, atol=1e-9)  # whole nanoseconds
    doc = yaml.safe_load(path.read_text())
    assert doc["joint_trajectory"]["header"]["frame_id"] == "panda_link0"
    point = doc["joint_trajectory"]["points"][1]
    assert set(point) == {"positions", "velocities", "accelerations", "effort", "time_from_start"}
    assert set(point["time_from_start"]) == {"sec", "nanosec"}


def test_moveit_yaml_reader_names_a_malformed_point(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text(
        "joint_trajectory:\n  joint_names: [a, b]\n  points:\n"
        "    - {positions: [0, 0], velocities: [0], accelerations: [0, 0],"
        " time_from_start: {secs: 0, nsecs: 0}}\n"
    )
    with pytest.raises(InvalidInputError, match=r"points\[0\]: field 'velocities' must hold 2"):
        read_moveit_yaml(bad, velocity_limits=[1, 1], acceleration_limits=[1, 1])


def test_csv_holds_one_row_per_sample_with_named_columns(trajectory, tmp_path):
    path = write_csv(trajectory, tmp_path / "trajectory.csv")
    rows = list(csv.reader(path.open()))
    assert rows[0][:3] == ["time_from_start", "panda_joint1_position", "panda_joint2_position"]
    assert rows[0][-1] == "panda_joint7_acceleration" and len(rows[0]) == 1 + 3 * 7
    values = np.array(rows[1:], dtype=float)
    assert values.shape == (len(trajectory.times), 22)
    np.testing.assert_array_equal(values[:, 0], trajectory.times)
    np.testing.assert_array_equal(values[:, 8:15], trajectory.velocities + 0.0)


def test_path_json_keeps_the_trajectory_as_strict_json(tmp_path):
    """path.json gains the timed samples, and they round-trip."""
    result = make_result(np.zeros(7), np.full(7, 0.5), 4, {"robot": "panda"})
    w = result.waypoints
    timed = time_waypoints(w, VEL, ACC, joint_names=NAMES)
    result = dataclasses.replace(result, trajectory=timed)
    path = result.to_json(tmp_path / "path.json")

    def refuse(name):
        raise AssertionError(f"non-strict JSON constant {name} in path.json")

    data = json.loads(path.read_text(), parse_constant=refuse)
    assert data["trajectory"]["duration"] == pytest.approx(timed.duration)
    back = PlanResult.from_json(path)
    np.testing.assert_array_equal(back.trajectory.times, timed.times)
    np.testing.assert_array_equal(back.trajectory.accelerations, timed.accelerations)
    assert back.trajectory.baseline_duration == timed.baseline_duration

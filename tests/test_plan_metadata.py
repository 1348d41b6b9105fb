"""verify and replay rebuild a path's robot and scene through one reader (plan_metadata)."""

from __future__ import annotations

import shutil

import pytest

from wosmanip.errors import InvalidInputError
from wosmanip.plan_metadata import metadata_robot, metadata_scene, resolve_file
from wosmanip.robot import ROBOTS_DIR


def test_the_recorded_locked_joints_are_held():
    locked = {"panda_finger_joint1": 0.01, "panda_finger_joint2": 0.02}
    robot = metadata_robot({"robot": "panda", "locked": locked})
    assert dict(robot.locked) == locked
    assert robot.dim == 7


def test_a_moved_scene_is_found_next_to_the_path_json(tmp_path):
    shutil.copy(ROBOTS_DIR / "rr_scene.yaml", tmp_path / "my_scene.yaml")
    gone = tmp_path / "elsewhere" / "my_scene.yaml"  # where it was when planned
    assert resolve_file(gone, tmp_path) == tmp_path / "my_scene.yaml"
    scene = metadata_scene({"scene": str(gone)}, source_dir=tmp_path)
    assert len(scene.obstacles) == 1


def test_a_shipped_scene_recorded_by_another_install_resolves_by_name(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    other = tmp_path / "old_env" / "wosmanip" / "robots" / "scenes" / "table.yaml"
    assert resolve_file(other) == ROBOTS_DIR / "scenes" / "table.yaml"
    assert resolve_file("robots/rr_scene.yaml") == ROBOTS_DIR / "rr_scene.yaml"


def test_a_missing_scene_of_the_users_own_is_not_replaced_by_a_shipped_one(tmp_path):
    mine = tmp_path / "my_scenes" / "rr_scene.yaml"  # same name as a shipped file, but gone
    assert resolve_file(mine) == mine


def test_missing_metadata_is_named():
    with pytest.raises(InvalidInputError, match=r"no metadata\['robot'\]"):
        metadata_robot({})
    with pytest.raises(InvalidInputError, match="robot name or URDF path, got 3"):
        metadata_robot({"robot": 3})
    with pytest.raises(InvalidInputError, match=r"no metadata\['scene'\]"):
        metadata_scene({})
    assert metadata_scene({}, required=False).obstacles == ()

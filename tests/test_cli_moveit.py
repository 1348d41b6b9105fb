"""`wosmanip plan` with MoveIt files (issue 22): --srdf, --group, --package-dir, --hold.

Each bad input is one line on stderr and exit 2, before anything is planned or written.
"""

from __future__ import annotations

import shutil

import pytest

from wosmanip.cli import main
from wosmanip.robot import ROBOTS_DIR

UR5 = ROBOTS_DIR / "ur5"
BOX = ROBOTS_DIR / "mbm" / "ur5" / "box"
SCENE, REQUEST = BOX / "scene0001.yaml", BOX / "request0001.yaml"


def _plan(tmp_path, capsys, *argv: str) -> tuple[int, str]:
    code = main(["plan", "--scene", str(SCENE), "--out", str(tmp_path / "out"), "--quiet",
                 *argv])  # fmt: skip
    return code, capsys.readouterr().err.strip()


@pytest.fixture
def moved_urdf(tmp_path):
    """The UR5's URDF alone in another folder: its package:// meshes are not beside it."""
    urdf = tmp_path / "urdf" / "ur5.urdf"
    urdf.parent.mkdir()
    shutil.copy(UR5 / "ur5.urdf", urdf)
    return urdf


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["--group", "arm"], ["no planning group 'arm'", "'manipulator'"]),
        (["--hold", "head_pan_joint=0.1"], ["'head_pan_joint' is not a joint of the model"]),
        (["--hold", "shoulder_pan_joint=0.1"], ["['shoulder_pan_joint'] are in group"]),
        (["--hold", "elbow_joint"], ["--hold 'elbow_joint': expected JOINT=VALUE"]),
    ],
)
def test_bad_moveit_input_is_one_line_and_exit_2(tmp_path, capsys, argv, words):
    code, err = _plan(tmp_path, capsys, "--robot", str(UR5 / "ur5.urdf"), "--srdf",
                      str(UR5 / "ur5.srdf"), "--request", str(REQUEST), *argv)  # fmt: skip
    assert code == 2
    assert "\n" not in err and "Traceback" not in err
    for w in words:
        assert w in err
    assert not (tmp_path / "out").exists()


def test_a_held_value_out_of_its_limits_is_named(tmp_path, capsys):
    code, err = _plan(tmp_path, capsys, "--robot", "panda", "--group", "arm", "--hold",
                      "panda_finger_joint1=0.05")  # fmt: skip
    assert code == 2 and "\n" not in err
    assert "locked joint 'panda_finger_joint1': value 0.05 is outside its limits [0, 0.04]" in err


def test_a_missing_mesh_names_the_folders_searched(tmp_path, capsys, moved_urdf):
    code, err = _plan(tmp_path, capsys, "--robot", str(moved_urdf), "--srdf",
                      str(UR5 / "ur5.srdf"), "--request", str(REQUEST))  # fmt: skip
    assert code == 2 and "\n" not in err and "Traceback" not in err
    assert "package://meshes/" in err and "could not be found" in err
    assert f"{moved_urdf.parent} and its parents" in err


def test_a_group_joint_missing_from_the_start_state_is_named(tmp_path, capsys):
    text = REQUEST.read_text().replace("shoulder_pan_joint, ", "", 1)
    text = text.replace("[1.57, ", "[", 1)
    request = tmp_path / "request.yaml"
    request.write_text(text)
    code, err = _plan(tmp_path, capsys, "--robot", "ur5", "--request", str(request))
    assert code == 2 and "\n" not in err
    assert "missing planning joint(s) ['shoulder_pan_joint']" in err


def test_an_srdf_for_another_robot_is_refused(tmp_path, capsys):
    code, err = _plan(tmp_path, capsys, "--robot", str(UR5 / "ur5.urdf"), "--srdf",
                      str(ROBOTS_DIR / "fetch" / "fetch.srdf"), "--request", str(REQUEST),
                      "--group", "arm")  # fmt: skip
    assert code == 2 and "\n" not in err
    assert "group 'arm' names joint 'upperarm_roll_joint', which the URDF does not have" in err


def test_hold_needs_a_group(tmp_path, capsys):
    code, err = _plan(tmp_path, capsys, "--robot", "rr", "--start", "0", "0", "--goal", "1",
                      "1", "--hold", "j1=0")  # fmt: skip
    assert code == 2 and "--hold holds joints outside a planning group" in err


def test_robots_lists_the_mbm_robots(capsys):
    assert main(["robots"]) == 0
    out = capsys.readouterr().out
    for name, group in (("panda-mbm", "panda_arm"), ("ur5", "manipulator"),
                        ("fetch", "arm_with_torso"), ("baxter", "both_arms")):  # fmt: skip
        assert f"{name}: " in out and f"group {group}" in out

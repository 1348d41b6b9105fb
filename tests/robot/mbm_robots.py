"""MotionBenchMaker's robot models (UR5 + Robotiq, Fetch, MBM's Panda, Baxter) for tests.

They are read from the archives of the shared folder (``../shared/robots/<name>-robot.tar.xz``
beside the checkout, or ``$WOSMANIP_SHARED_DIR/robots``), unpacked once per test session into a
temporary folder, and loaded with their own SRDF; a test that needs one skips when the archive is
not there. The planning joints are the SRDF group of the MBM problems (``GROUPS``): every other
joint is locked at its neutral value (in these URDFs they are fixed already).
"""

from __future__ import annotations

import atexit
import os
import shutil
import tarfile
import tempfile
from pathlib import Path

import pytest

from wosmanip.robot import load_robot

#: name -> (archive stem, folder and file stem inside it, planning joints of the MBM group).
GROUPS: dict[str, tuple[str, str, tuple[str, ...]]] = {
    "ur5": ("ur5", "ur5", ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint",
                           "wrist_1_joint", "wrist_2_joint", "wrist_3_joint")),
    "fetch": ("fetch", "fetch", ("torso_lift_joint", "shoulder_pan_joint", "shoulder_lift_joint",
                                 "upperarm_roll_joint", "elbow_flex_joint", "forearm_roll_joint",
                                 "wrist_flex_joint", "wrist_roll_joint")),
    "panda-mbm": ("panda-mbm", "panda", tuple(f"panda_joint{i}" for i in range(1, 8))),
    "baxter": ("baxter", "baxter", tuple(f"{side}_{j}" for side in ("left", "right")
                                         for j in ("s0", "s1", "e0", "e1", "w0", "w1", "w2"))),
}  # fmt: skip

#: A MotionBenchMaker scene of each robot (``../shared/mbm/<folder>/<scene>/scene0001.yaml``).
SCENES = {
    "ur5": ("ur5", "table_pick"),
    "fetch": ("fetch", "table_pick"),
    "panda-mbm": ("panda", "table_pick"),
    "baxter": ("baxter", "bookshelf_tall_both_arms_easy"),
}

_UNPACKED: dict[str, Path] = {}


def _shared(sub: str) -> Path | None:
    env = os.environ.get("WOSMANIP_SHARED_DIR")
    roots = [Path(env)] if env else []
    roots += [Path(__file__).resolve().parents[3] / "shared", Path("/work/shared")]
    for root in roots:
        if (root / sub).is_dir():
            return root / sub
    return None


def shared_robots_dir() -> Path | None:
    """The folder of the robot archives, or None."""
    return _shared("robots")


def mbm_scene(name: str):
    """Scene 1 of a MotionBenchMaker scene of the robot (skips when it is not there)."""
    from wosmanip.scene import load_scene

    folder, scene = SCENES[name]
    root = _shared("mbm")
    path = None if root is None else root / folder / scene / "scene0001.yaml"
    if path is None or not path.is_file():
        pytest.skip(f"the MBM scene {folder}/{scene} is not in the shared folder")
    return load_scene(path)


def robot_folder(name: str) -> Path:
    """The unpacked folder of an MBM robot (skips the test when its archive is missing)."""
    if name in _UNPACKED:
        return _UNPACKED[name]
    archive, folder, _ = GROUPS[name]
    shared = shared_robots_dir()
    path = None if shared is None else shared / f"{archive}-robot.tar.xz"
    if path is None or not path.is_file():
        pytest.skip(f"the MBM robot archive {archive}-robot.tar.xz is not in the shared folder")
    dest = Path(tempfile.mkdtemp(prefix=f"wosmanip-mbm-{name}-"))
    atexit.register(shutil.rmtree, dest, ignore_errors=True)
    with tarfile.open(path) as tar:
        tar.extractall(dest, filter="data")
    _UNPACKED[name] = dest / folder
    return dest / folder


def mbm_robot(name: str):
    """An MBM robot with its SRDF, planning the joints of its MBM group."""
    _, stem, joints = GROUPS[name]
    folder = robot_folder(name)
    urdf = folder / f"{stem}.urdf"
    probe = load_robot(urdf, package_dirs=[folder], srdf=False)
    locked = [j for j in probe.planning_joints if j not in joints]
    robot = load_robot(urdf, package_dirs=[folder], srdf=folder / f"{stem}.srdf", locked=locked)
    assert robot.planning_joints == joints, robot.planning_joints
    return robot

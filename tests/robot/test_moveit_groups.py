"""MoveIt semantics for any robot (issue 22): SRDF planning groups, held joints, package paths.

The group of each SRDF form is checked against the joints MoveIt plans for it: a ``<chain>``
(MBM's Panda ``panda_arm``, the UR5's ``manipulator``), a ``<joint>`` list (Fetch's
``arm_with_torso``), subgroups (Baxter's ``both_arms``) and ``<link>``s. Every other joint is
held at the request's start state; joints the model fixes or lacks are recorded, not refused.
"""

from __future__ import annotations

import shutil
import textwrap
from pathlib import Path

import numpy as np
import pytest

from wosmanip.errors import InvalidInputError
from wosmanip.planning import RobotProblem, check_free, robot_in_scene
from wosmanip.robot import ROBOTS_DIR, load_robot
from wosmanip.robot.groups import group_joints, srdf_groups
from wosmanip.scene import load_motion_request, load_scene

MBM = ROBOTS_DIR / "mbm"
PANDA = [f"panda_joint{i}" for i in range(1, 8)]
UR5 = ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint",
       "wrist_2_joint", "wrist_3_joint"]  # fmt: skip
FETCH_ARM = ["shoulder_pan_joint", "shoulder_lift_joint", "upperarm_roll_joint",
             "elbow_flex_joint", "forearm_roll_joint", "wrist_flex_joint", "wrist_roll_joint"]  # fmt: skip
BAXTER = [f"{side}_{j}" for side in ("left", "right")
          for j in ("s0", "s1", "e0", "e1", "w0", "w1", "w2")]  # fmt: skip


def _files(name: str, stem: str) -> tuple[Path, Path]:
    return ROBOTS_DIR / name / f"{stem}.urdf", ROBOTS_DIR / name / f"{stem}.srdf"


@pytest.mark.parametrize(
    ("robot", "stem", "group", "form", "expected"),
    [
        ("panda-mbm", "panda", "panda_arm", "chains", PANDA),
        ("ur5", "ur5", "manipulator", "chains", UR5),
        ("fetch", "fetch", "arm_with_torso", "joints", ["torso_lift_joint", *FETCH_ARM]),
        ("fetch", "fetch", "arm", "joints", FETCH_ARM),
        ("baxter", "baxter", "both_arms", "subgroups", BAXTER),
        ("baxter", "baxter", "right_arm", "links", BAXTER[7:]),
    ],
)
def test_each_srdf_form_gives_the_groups_joints(robot, stem, group, form, expected):
    urdf, srdf = _files(robot, stem)
    assert getattr(srdf_groups(srdf)[group], form)  # the form under test is the one written
    joints = group_joints(urdf, srdf, group)
    assert sorted(joints) == sorted(expected)
    loaded = load_robot(robot, group=group)
    assert list(loaded.planning_joints) == [j for j in loaded.model.names[1:] if j in expected]
    assert loaded.group == group


def test_a_chain_between_two_branches_takes_both_sides_up_to_the_common_link(tmp_path):
    # Baxter: from the left gripper across the torso to the right gripper, as MoveIt reads it
    urdf, srdf = _files("baxter", "baxter")
    text = srdf.read_text().replace(
        "</robot>", '<group name="across"><chain base_link="left_gripper" '
        'tip_link="right_gripper"/></group></robot>'
    )  # fmt: skip
    (tmp_path / "b.srdf").write_text(text)
    assert sorted(group_joints(urdf, tmp_path / "b.srdf", "across")) == sorted(BAXTER)


def test_a_link_group_takes_the_links_parent_joints():
    urdf, srdf = _files("baxter", "baxter")
    # left_arm lists links left_hand and left_gripper (fixed parent joints) and seven joints
    assert srdf_groups(srdf)["left_arm"].links == ("left_hand", "left_gripper")
    assert sorted(group_joints(urdf, srdf, "left_arm")) == sorted(BAXTER[:7])


# A small arm with a head and a finger outside its group, to hold them by value.
_URDF = """<?xml version="1.0"?>
<robot name="toy">
  <link name="base"><collision><geometry><box size="0.2 0.2 0.1"/></geometry></collision></link>
  <link name="l1"><collision><origin xyz="0 0 0.25"/><geometry><cylinder radius="0.04" length="0.4"/></geometry></collision></link>
  <link name="l2"><collision><origin xyz="0 0 0.2"/><geometry><cylinder radius="0.03" length="0.3"/></geometry></collision></link>
  <link name="head"><collision><geometry><sphere radius="0.05"/></geometry></collision></link>
  <link name="finger"><collision><geometry><box size="0.02 0.02 0.05"/></geometry></collision></link>
  <link name="cam"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><origin xyz="0 0 0.05"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0 0 0.45"/>
    <axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
  <joint name="head_pan" type="revolute"><parent link="base"/><child link="head"/>
    <origin xyz="0.3 0 0.3"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="finger_joint" type="prismatic"><parent link="l2"/><child link="finger"/>
    <origin xyz="0 0 0.35"/><axis xyz="1 0 0"/><limit lower="0" upper="0.04" effort="1" velocity="1"/></joint>
  <joint name="cam_joint" type="fixed"><parent link="head"/><child link="cam"/></joint>
</robot>
"""
_SRDF = """<?xml version="1.0"?>
<robot name="toy">
  <group name="arm"><chain base_link="base" tip_link="l2"/></group>
  <group name="head"><joint name="head_pan"/></group>
  <group name="everything"><group name="arm"/><group name="head"/></group>
  <group name="ghost"><joint name="no_such_joint"/></group>
  <disable_collisions link1="base" link2="l1" reason="Adjacent"/>
  <disable_collisions link1="l1" link2="l2" reason="Adjacent"/>
  <disable_collisions link1="base" link2="head" reason="Adjacent"/>
  <disable_collisions link1="l2" link2="finger" reason="Adjacent"/>
</robot>
"""


@pytest.fixture
def toy(tmp_path) -> tuple[Path, Path]:
    (tmp_path / "toy.urdf").write_text(_URDF)
    (tmp_path / "toy.srdf").write_text(_SRDF)
    return tmp_path / "toy.urdf", tmp_path / "toy.srdf"


def test_joints_outside_the_group_are_held_at_the_start_state(toy):
    urdf, srdf = toy
    state = {"j1": 0.1, "j2": 0.2, "head_pan": 0.7, "finger_joint": 0.03, "cam_joint": 0.0,
             "wheel": 1.0}  # fmt: skip
    robot = load_robot(urdf, srdf=srdf, group="arm", start_state=state)
    assert robot.planning_joints == ("j1", "j2")
    assert robot.locked == {"head_pan": 0.7, "finger_joint": 0.03}
    assert robot.state_notes == {"cam_joint": "fixed in the URDF: ignored",
                                 "wheel": "not a joint of the URDF: ignored"}  # fmt: skip
    # forward kinematics puts the held joints where the start state says
    q = np.array([0.1, 0.2])
    head = robot.fk_frames(q, ["head"])[0]
    assert np.arctan2(head[1, 0], head[0, 0]) == pytest.approx(0.7, abs=1e-12)
    l2, finger = robot.fk_frames(q, ["l2", "finger"])
    offset = np.linalg.inv(l2) @ finger
    assert offset[:3, 3] == pytest.approx([0.03, 0.0, 0.35], abs=1e-12)
    # a user's value wins over the start state's
    held = load_robot(urdf, srdf=srdf, group="arm", start_state=state, locked={"head_pan": -0.5})
    assert held.locked["head_pan"] == -0.5
    assert held.state_notes["head_pan"] == "held at -0.5, not at the start state's 0.7"
    # subgroups: the head plans too
    everything = load_robot(urdf, srdf=srdf, group="everything")
    assert (
        list(everything.planning_joints)
        == [  # in model order, as MoveIt sorts them
            j for j in everything.model.names[1:] if j in ("j1", "j2", "head_pan")
        ]
    )
    assert everything.locked == {"finger_joint": 0.0}  # no start state: the neutral value


@pytest.mark.parametrize(
    ("kwargs", "words"),
    [
        ({"group": "nope"}, ["no planning group 'nope'", "'arm'", "'everything'"]),
        ({"group": "ghost"}, ["'no_such_joint'", "URDF does not have"]),
        ({"group": "arm", "start_state": {"head_pan": 2.5}},
         ["held joint 'head_pan'", "value 2.5 (the start state's)", "limits [-1, 1]"]),
        ({"group": "arm", "locked": {"finger_joint": 0.1}},
         ["locked joint 'finger_joint'", "value 0.1", "limits [0, 0.04]"]),
        ({"group": "arm", "locked": {"elbow": 0.1}}, ["'elbow' is not a joint of the model"]),
        ({"group": "arm", "locked": {"j1": 0.1}}, ["['j1'] are in group 'arm'"]),
    ],
)  # fmt: skip
def test_bad_groups_and_held_values_are_one_clear_error(toy, kwargs, words):
    urdf, srdf = toy
    with pytest.raises(InvalidInputError) as info:
        load_robot(urdf, srdf=srdf, **kwargs)
    text = str(info.value)
    assert "\n" not in text
    for w in words:
        assert w in text


def test_a_group_needs_an_srdf(toy):
    urdf, _ = toy
    with pytest.raises(InvalidInputError, match="has no SRDF with planning groups"):
        load_robot(urdf, group="arm")


def test_package_paths_resolve_next_to_the_urdf_and_in_the_given_folders(tmp_path):
    # a copy of the UR5's URDF away from its meshes finds them only through package_dirs
    urdf = tmp_path / "elsewhere" / "ur5.urdf"
    urdf.parent.mkdir()
    shutil.copy(ROBOTS_DIR / "ur5" / "ur5.urdf", urdf)
    with pytest.raises(InvalidInputError) as info:
        load_robot(urdf, srdf=ROBOTS_DIR / "ur5" / "ur5.srdf")
    text = str(info.value)
    assert "could not be found" in text and f"{urdf.parent} and its parents" in text
    robot = load_robot(urdf, srdf=ROBOTS_DIR / "ur5" / "ur5.srdf",
                       package_dirs=[ROBOTS_DIR / "ur5"], group="manipulator")  # fmt: skip
    assert list(robot.planning_joints) == UR5
    # .obj (MBM's Panda), .stl (UR5) and primitives (Baxter) load from the URDF's folder
    shipped = load_robot(ROBOTS_DIR / "ur5" / "ur5.urdf", srdf=ROBOTS_DIR / "ur5" / "ur5.srdf")
    assert len(shipped.collision_model.geometryObjects) == len(
        robot.collision_model.geometryObjects
    )


def test_a_dae_mesh_loads(tmp_path):
    # Collada: the shipped models use .stl and .obj; a .dae beside a URDF loads as well.
    import coal

    dae = tmp_path / "meshes" / "cube.dae"
    dae.parent.mkdir()
    dae.write_text(_cube_dae())
    (tmp_path / "cube.urdf").write_text(textwrap.dedent("""\
        <robot name="cube"><link name="base"/><link name="l1"><collision><geometry>
        <mesh filename="package://meshes/cube.dae"/></geometry></collision></link>
        <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
        <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>
        """))  # fmt: skip
    robot = load_robot(tmp_path / "cube.urdf", srdf=False)
    geom = robot.collision_model.geometryObjects[0].geometry
    assert isinstance(geom, coal.BVHModelBase) and geom.num_tris == 12


def _cube_dae() -> str:
    v = [(x, y, z) for x in (-0.1, 0.1) for y in (-0.1, 0.1) for z in (-0.1, 0.1)]
    faces = [(0, 1, 3), (0, 3, 2), (4, 6, 7), (4, 7, 5), (0, 4, 5), (0, 5, 1),
             (2, 3, 7), (2, 7, 6), (0, 2, 6), (0, 6, 4), (1, 5, 7), (1, 7, 3)]  # fmt: skip
    pos = " ".join(f"{c}" for p in v for c in p)
    idx = " ".join(str(i) for f in faces for i in f)
    return f"""<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
 <asset><unit name="meter" meter="1"/><up_axis>Z_UP</up_axis></asset>
 <library_geometries><geometry id="cube" name="cube"><mesh>
  <source id="cube-pos"><float_array id="cube-pos-array" count="24">{pos}</float_array>
   <technique_common><accessor source="#cube-pos-array" count="8" stride="3">
    <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/>
   </accessor></technique_common></source>
  <vertices id="cube-vtx"><input semantic="POSITION" source="#cube-pos"/></vertices>
  <triangles count="12"><input semantic="VERTEX" source="#cube-vtx" offset="0"/><p>{idx}</p></triangles>
 </mesh></geometry></library_geometries>
 <library_visual_scenes><visual_scene id="s"><node id="n"><instance_geometry url="#cube"/></node>
 </visual_scene></library_visual_scenes>
 <scene><instance_visual_scene url="#s"/></scene>
</COLLADA>
"""


@pytest.mark.parametrize(
    ("robot", "folder", "scene", "ignored"),
    [
        ("ur5", "ur5", "box", 6),  # the Robotiq knuckles are fixed in the URDF
        ("fetch", "fetch", "box", 7),  # wheels (not in the URDF), bellows, head, fingers
        ("baxter", "baxter", "bookshelf_tall_both_arms_easy", 5),
        ("panda-mbm", "panda", "cage", 2),
    ],
)
def test_an_mbm_request_loads_and_its_start_is_free(robot, folder, scene, ignored):
    request = load_motion_request(MBM / folder / scene / "request0001.yaml")
    loaded = load_robot(robot, group=request.group_name, start_state=request.start)
    assert len(loaded.state_notes) == ignored
    start, goals = request.to_vectors(
        loaded.planning_joints, ignore=[*loaded.locked, *loaded.state_notes]
    )
    obstacles = load_scene(MBM / folder / scene / "scene0001.yaml")
    loaded = robot_in_scene(loaded, obstacles)
    assert len(loaded.collision_model.collisionPairs) > 0  # self collision is checked
    check_free(RobotProblem(robot=loaded, scene=obstacles, scene_path=None, start=start,
                            goals=goals))  # fmt: skip


def test_the_named_panda_plans_the_same_joints_through_the_request_group():
    # example-robot-data's SRDF calls MBM's panda_arm "arm"; its fingers stay at 0.04 m (MBM's
    # 0.065 is outside its limits), so the robot is the one loaded without a group.
    request = load_motion_request(MBM / "panda" / "box" / "request0001.yaml")
    by_group = load_robot("panda", group=request.group_name, start_state=request.start)
    plain = load_robot("panda")
    assert by_group.group == "arm"
    assert by_group.planning_joints == plain.planning_joints
    assert by_group.locked == plain.locked
    np.testing.assert_array_equal(by_group.q_neutral, plain.q_neutral)
    assert by_group.self_collision() == plain.self_collision()
    assert set(by_group.state_notes) == {"panda_finger_joint1", "panda_finger_joint2"}


def test_a_robot_planned_by_group_is_rebuilt_from_its_metadata(toy, tmp_path):
    # what plan_robot records (group, held joints, package folders) rebuilds the same robot
    from wosmanip.plan_metadata import metadata_robot
    from wosmanip.planning.run import _group_metadata

    urdf, srdf = toy
    robot = load_robot(urdf, srdf=srdf, group="arm", package_dirs=[tmp_path],
                       start_state={"j1": 0.0, "j2": 0.0, "head_pan": 0.4, "wheel": 1.0})  # fmt: skip
    meta = {"robot": str(urdf), "planning_joints": list(robot.planning_joints),
            "locked": dict(robot.locked), "self_collision": robot.self_collision(),
            **_group_metadata(robot)}  # fmt: skip
    assert meta["group"] == "arm" and meta["package_dirs"] == [str(tmp_path.resolve())]
    assert meta["start_state_ignored"] == {"wheel": "not a joint of the URDF: ignored"}
    again = metadata_robot(meta)
    assert again.planning_joints == robot.planning_joints and again.group == "arm"
    np.testing.assert_array_equal(again.q_neutral, robot.q_neutral)
    assert again.self_collision() == robot.self_collision()

"""MoveIt files: planning scenes (both layouts, auto-detected) and motion-plan requests."""

from __future__ import annotations

import dataclasses

import coal
import numpy as np
import pytest

from wosmanip.errors import InvalidInputError
from wosmanip.robot import ROBOTS_DIR
from wosmanip.scene import (
    DEFAULT_WORLD_FRAMES,
    PRIMITIVE_TYPES,
    MotionRequest,
    Obstacle,
    load_motion_request,
    load_moveit_scene,
    load_scene,
)

S = float(np.sqrt(0.5))
PANDA = tuple(f"panda_joint{i}" for i in range(1, 8))


def _write(tmp_path, text, name="file.yaml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def _same(a: Obstacle, b: Obstacle) -> None:
    """Same type, size and pose (quaternions up to sign)."""
    assert a.type == b.type
    for key in ("radius", "half_extents", "length"):
        va, vb = getattr(a, key), getattr(b, key)
        assert (va is None) == (vb is None), key
        if va is not None:
            np.testing.assert_allclose(va, vb, atol=1e-12, err_msg=key)
    np.testing.assert_allclose(a.position, b.position, atol=1e-12)
    np.testing.assert_allclose(a.rotation, b.rotation, atol=1e-12)


# --------------------------------------------------------------------------- planning scenes
PLANNING_SCENE = f"""
name: test_scene
robot_model_name: panda
robot_state:
  joint_state: {{name: [], position: []}}
  attached_collision_objects: []
  is_diff: true
allowed_collision_matrix: {{entry_names: [], entry_values: []}}
world:
  collision_objects:
    - id: table
      header: {{frame_id: world}}
      primitives:
        - {{type: BOX, dimensions: [0.6, 1.2, 0.04]}}
      primitive_poses:
        - position: {{x: 0.6, y: 0.0, z: -0.02}}
          orientation: {{x: 0.0, y: 0.0, z: 0.0, w: 1.0}}
      operation: ADD
    - id: stuff
      header: {{frame_id: panda_link0, stamp: {{sec: 0, nanosec: 0}}}}
      type: {{key: '', db: ''}}
      pose:
        position: {{x: 0.5, y: 0.1, z: 0.2}}
        orientation: {{x: 0.0, y: 0.0, z: {S}, w: {S}}}
      primitives:
        - {{type: 2, dimensions: [0.05]}}
        - {{type: 3, dimensions: [0.2, 0.03]}}
        - {{type: cone, dimensions: [0.1, 0.04]}}
        - {{type: 1, dimensions: [0.1, 0.2, 0.3]}}
      primitive_poses:
        - {{position: [0.1, 0.0, 0.0], orientation: [0, 0, 0, 1]}}
        - {{position: {{x: 0.0, y: 0.2, z: 0.0}}, orientation: {{x: {S}, y: 0, z: 0, w: {S}}}}}
        - {{position: {{x: 0.0, y: 0.0, z: 0.3}}, orientation: {{x: 0, y: 0, z: 0, w: 0}}}}
        - {{position: {{x: 0.0, y: 0.0, z: 0.0}}}}
      meshes: []
      mesh_poses: []
      planes: []
      plane_poses: []
      subframe_names: []
      subframe_poses: []
      operation: 0
  octomap:
    header: {{frame_id: ''}}
    octomap: {{binary: false, id: '', resolution: 0.0, data: []}}
is_diff: true
"""


def test_planning_scene_primitives_become_obstacles_at_their_world_pose(tmp_path):
    """Object pose ∘ primitive pose, dimension orders of SolidPrimitive, names "<id>/<k>"."""
    scene = load_moveit_scene(_write(tmp_path, PLANNING_SCENE))
    assert scene.name == "test_scene"
    assert [o.name for o in scene.obstacles] == [
        "table/0",
        "stuff/0",
        "stuff/1",
        "stuff/2",
        "stuff/3",
    ]
    o = {x.name: x for x in scene.obstacles}
    _same(
        o["table/0"],
        Obstacle("t", "box", half_extents=(0.3, 0.6, 0.02), position=(0.6, 0.0, -0.02)),
    )
    # The object frame is turned 90° about z: its local +x is world +y, its +y is world -x.
    yaw = (0.0, 0.0, S, S)
    _same(
        o["stuff/0"],
        Obstacle("s", "sphere", radius=0.05, position=(0.5, 0.2, 0.2), orientation=yaw),
    )
    _same(
        o["stuff/1"],
        Obstacle(
            "c",
            "cylinder",
            length=0.2,
            radius=0.03,
            position=(0.3, 0.1, 0.2),
            orientation=(0.5, 0.5, 0.5, 0.5),
        ),
    )
    # A zero quaternion is the identity (MoveIt's reading of an empty orientation).
    _same(
        o["stuff/2"],
        Obstacle("k", "cone", length=0.1, radius=0.04, position=(0.5, 0.1, 0.5), orientation=yaw),
    )
    _same(
        o["stuff/3"],
        Obstacle(
            "b", "box", half_extents=(0.05, 0.1, 0.15), position=(0.5, 0.1, 0.2), orientation=yaw
        ),
    )
    # The cylinder's axis (local z) was turned by the primitive's 90° about x, then the yaw.
    np.testing.assert_allclose(o["stuff/1"].rotation[:, 2], [1.0, 0.0, 0.0], atol=1e-12)


def test_top_level_collision_objects_and_list_poses(tmp_path):
    path = _write(
        tmp_path,
        """
collision_objects:
  - id: ball
    header: {frame_id: /world}
    primitives: [{type: SPHERE, dimensions: [0.1]}]
    primitive_poses: [{position: [1, 2, 3], orientation: [0, 0, 0, 1]}]
""",
        "loose.yaml",
    )
    scene = load_moveit_scene(path)
    assert scene.name == "loose" and scene.source == path
    _same(scene.obstacles[0], Obstacle("b", "sphere", radius=0.1, position=(1, 2, 3)))


def test_load_scene_detects_the_format(tmp_path):
    """``obstacles`` -> wosmanip format; ``world`` or ``collision_objects`` -> MoveIt."""
    ps = load_scene(_write(tmp_path, PLANNING_SCENE, "ps.yaml"))
    assert len(ps) == 5 and ps.obstacles[0].name == "table/0"
    loose = load_scene(
        _write(
            tmp_path,
            "collision_objects:\n  - {id: a, header: {frame_id: world},"
            " primitives: [{type: 2, dimensions: [0.1]}],"
            " primitive_poses: [{}]}\n",
            "co.yaml",
        )
    )
    assert loose.obstacles[0].name == "a/0" and loose.obstacles[0].position == (0.0, 0.0, 0.0)
    ours = load_scene(ROBOTS_DIR / "scenes" / "table.yaml")
    assert ours.obstacles[0].name == "table_top"
    moveit = load_scene(ROBOTS_DIR / "scenes" / "table_moveit.yaml")
    assert moveit.obstacles[0].name == "table_top/0"
    # Only MoveIt files go to the MoveIt reader.
    with pytest.raises(InvalidInputError, match="'world'"):
        load_moveit_scene(ROBOTS_DIR / "scenes" / "table.yaml")


def test_moveit_primitives_measure_like_the_same_wosmanip_shapes(tmp_path):
    """Coal distances of MoveIt's CYLINDER [h, r] and CONE [h, r] are those of our shapes."""
    scene = load_moveit_scene(
        _write(
            tmp_path,
            """
collision_objects:
  - id: o
    header: {frame_id: world}
    primitives: [{type: CYLINDER, dimensions: [0.4, 0.1]}, {type: CONE, dimensions: [0.4, 0.1]}]
    primitive_poses: [{position: [0, 0, 0]}, {position: [1, 0, 0]}]
""",
        )
    )
    req = coal.DistanceRequest()

    def dist(o, p):
        return coal.distance(
            o.geometry(),
            o.transform(),
            coal.Sphere(0.0),
            coal.Transform3s(np.eye(3), np.asarray(p, float)),
            req,
            coal.DistanceResult(),
        )

    cyl, cone = scene.obstacles
    assert dist(cyl, (0.0, 0.0, 0.5)) == pytest.approx(0.3, abs=1e-6)  # height 0.4 along z
    assert dist(cyl, (0.5, 0.0, 0.0)) == pytest.approx(0.4, abs=1e-6)  # radius 0.1
    assert dist(cone, (1.0, 0.0, 0.5)) == pytest.approx(0.3, abs=1e-6)  # apex at +h/2
    assert dist(cone, (1.0, 0.0, -0.5)) == pytest.approx(0.3, abs=1e-6)  # base at -h/2


def test_frames_world_frames_and_a_frame_map(tmp_path):
    path = _write(
        tmp_path,
        """
collision_objects:
  - id: cup
    header: {frame_id: camera}
    primitives: [{type: SPHERE, dimensions: [0.04]}]
    primitive_poses: [{position: [0, 0, 0.5]}]
""",
    )
    with pytest.raises(InvalidInputError) as err:
        load_moveit_scene(path)
    msg = str(err.value)
    assert str(path) in msg and "collision_objects[0] ('cup')" in msg and "'camera'" in msg
    assert err.value.name == "header.frame_id"
    for frame in DEFAULT_WORLD_FRAMES:
        assert f"'{frame}'" in msg
    # The camera as a world frame, or placed by a frame map (1 m up, looking down: turned 180°
    # about x, so its +z is world -z).
    assert load_moveit_scene(path, world_frames=["camera"]).obstacles[0].position == (0, 0, 0.5)
    tf = np.diag([1.0, -1.0, -1.0, 1.0])
    tf[:3, 3] = [0.5, 0.0, 1.0]
    cup = load_scene(path, frames={"camera": tf}).obstacles[0]
    np.testing.assert_allclose(cup.position, [0.5, 0.0, 0.5], atol=1e-12)
    np.testing.assert_allclose(cup.rotation, tf[:3, :3], atol=1e-12)
    with pytest.raises(InvalidInputError, match="rigid transform"):
        load_moveit_scene(path, frames={"camera": np.ones((4, 4))})


@pytest.mark.parametrize(
    ("obj", "field", "words"),
    [
        (
            "{id: a, header: {frame_id: world}, meshes: [{triangles: [], vertices: [[0, 0, 0],"
            " [1, 0, 0], [0, 1, 0]]}], mesh_poses: [{}]}",
            "triangles",
            ["('a').meshes[0]", "at least one triangle"],
        ),
        (
            "{id: a, header: {frame_id: world}, meshes: [{triangles: [[0, 1, 7]], vertices: ["
            "[0, 0, 0], [1, 0, 0], [0, 1, 0]]}], mesh_poses: [{}]}",
            "triangles",
            ["('a').meshes[0]", "indices into the 3 vertices"],
        ),
        (
            "{id: a, header: {frame_id: world}, meshes: [{triangles: [[0, 1, 2]], vertices: []}],"
            " mesh_poses: []}",
            "mesh_poses",
            ["('a')", "0 poses for 1 meshes"],
        ),
        (
            "{id: a, header: {frame_id: camera}, primitives: [{type: 2, dimensions: [0.1]}],"
            " primitive_poses: [{}]}",
            "header.frame_id",
            ["('a')", "'camera', which is not a known frame"],
        ),
        (
            "{id: a, header: {frame_id: world}, planes: [{coef: [0, 0, 1, 0]}],"
            " primitives: [{type: 2, dimensions: [0.1]}], primitive_poses: [{}]}",
            "planes",
            ["('a')", "not supported", "halfspace"],
        ),
        (
            "{id: a, header: {frame_id: world}, operation: REMOVE}",
            "operation",
            ["('a')", "REMOVE", "ADD"],
        ),
        ("{id: a, header: {frame_id: world}, operation: 2}", "operation", ["('a')", "APPEND"]),
        ("{id: a, header: {frame_id: world}, operation: 9}", "operation", ["('a')", "9"]),
        (
            "{id: a, header: {frame_id: world}, primitives: [{type: TORUS, dimensions: [1]}],"
            " primitive_poses: [{}]}",
            "type",
            ["('a').primitives[0]", "BOX (1)", "CONE (4)"],
        ),
        (
            "{id: a, header: {frame_id: world}, primitives: [{type: 7, dimensions: [1]}],"
            " primitive_poses: [{}]}",
            "type",
            ["('a').primitives[0]", "valid primitive types"],
        ),
        (
            "{id: a, header: {frame_id: world}, primitives: [{type: BOX, dimensions: [1, 1]}],"
            " primitive_poses: [{}]}",
            "dimensions",
            ["('a').primitives[0]", "[x, y, z]"],
        ),
        (
            "{id: a, header: {frame_id: world}, primitives: [{type: CYLINDER, dimensions: [1, -0.1]}],"
            " primitive_poses: [{}]}",
            "dimensions",
            ["('a').primitives[0]", "dimensions[1]' (radius)", "> 0"],
        ),
        (
            "{id: a, header: {frame_id: world}, primitives: [{type: SPHERE, dimensions: [0.1, 0.2]}],"
            " primitive_poses: [{}]}",
            "dimensions",
            ["('a').primitives[0]", "[radius]"],
        ),
        (
            "{id: a, header: {frame_id: world}, primitives: [{type: SPHERE}], primitive_poses: [{}]}",
            "dimensions",
            ["('a').primitives[0]", "dimensions"],
        ),
        (
            "{id: a, header: {frame_id: world}, primitives: [{type: 2, dimensions: [0.1]}]}",
            "primitive_poses",
            ["('a')", "0 poses for 1 primitives"],
        ),
        (
            "{id: a, header: {frame_id: world}, primitives: [], primitive_poses: []}",
            "primitives",
            ["('a')", "no shape"],
        ),
        (
            "{header: {frame_id: world}, primitives: [{type: 2, dimensions: [0.1]}]}",
            "id",
            ["collision_objects[0]", "'id'"],
        ),
        (
            "{id: a, header: {frame_id: world}, primitive: [{type: 2, dimensions: [0.1]}]}",
            "primitive",
            ["('a')", "unknown field", "primitives"],
        ),
        (
            "{id: a, header: {frame_id: world}, primitives: [{type: 2, dimensions: [0.1]}],"
            " primitive_poses: [{position: {x: 1, y: 2, zz: 3}}]}",
            "primitive_poses[0].position",
            ["('a')", "'zz'"],
        ),
        (
            "{id: a, header: {frame_id: world}, primitives: [{type: 2, dimensions: [0.1]}],"
            " primitive_poses: [{orientation: [0, 0, 0.5, 0.5]}]}",
            "primitive_poses[0].orientation",
            ["('a')", "unit quaternion"],
        ),
        (
            "{id: a, header: {frame_id: world}, pose: {position: [0, 0]},"
            " primitives: [{type: 2, dimensions: [0.1]}], primitive_poses: [{}]}",
            "pose.position",
            ["('a')", "3 finite numbers"],
        ),
        ("[1, 2]", "collision_objects", ["collision_objects[0] must be a mapping"]),
    ],
)
def test_collision_object_errors_name_the_file_object_and_field(tmp_path, obj, field, words):
    path = _write(tmp_path, f"world:\n  collision_objects:\n    - {obj}\n")
    with pytest.raises(InvalidInputError) as err:
        load_scene(path)
    msg = str(err.value)
    assert str(path) in msg and "world.collision_objects[0]" in msg
    assert err.value.name == field
    for word in words:
        assert word in msg, f"{word!r} not in {msg!r}"


@pytest.mark.parametrize(
    ("body", "field", "words"),
    [
        (
            "world: {collision_objects: [], octomap: {octomap: {data: [1, 2, 3]}}}\n",
            "octomap",
            ["octomaps are not read", "'points' obstacle", "point_radius"],
        ),
        (
            "robot_state: {attached_collision_objects: [{link_name: hand}]}\nworld: {}\n",
            "object",
            ["attached_collision_objects[0]", "field 'object' must be a mapping"],
        ),
        ("world: {collision_objects: []}\nrobot_pose: 1\n", "robot_pose", ["unknown field"]),
        (
            "world: {collision_object: []}\n",
            "collision_object",
            ["unknown field", "collision_objects"],
        ),
        ("world: [1]\n", "world", ["must be a mapping"]),
        ("world: {collision_objects: {a: 1}}\n", "collision_objects", ["must be a list"]),
        (
            "collision_objects:\n  - {id: a, header: {frame_id: world}, primitives: [{type: 2, "
            "dimensions: [0.1]}], primitive_poses: [{}]}\n  - {id: a, header: {frame_id: world}, "
            "primitives: [{type: 2, dimensions: [0.1]}], primitive_poses: [{}]}\n",
            "id",
            ["unique"],
        ),
    ],
)
def test_planning_scene_errors_name_the_file_and_field(tmp_path, body, field, words):
    path = _write(tmp_path, body)
    with pytest.raises(InvalidInputError) as err:
        load_scene(path)
    msg = str(err.value)
    assert str(path) in msg
    assert err.value.name == field
    for word in words:
        assert word in msg, f"{word!r} not in {msg!r}"


def test_empty_planning_scene_and_codes():
    assert PRIMITIVE_TYPES == {1: "BOX", 2: "SPHERE", 3: "CYLINDER", 4: "CONE"}


def test_empty_world_is_an_empty_scene(tmp_path):
    assert len(load_scene(_write(tmp_path, "name: ''\nworld: {collision_objects: []}\n"))) == 0


def test_ros2_byte_operation_and_trailing_zero_dimensions(tmp_path):
    """ROS 2 prints a byte as b'\\x00'; C++ code often sizes every dimension array to 3."""
    scene = load_scene(
        _write(
            tmp_path,
            """
collision_objects:
  - id: can
    header: {frame_id: base_link}
    primitives: [{type: 3, dimensions: [0.2, 0.05, 0.0]}]
    primitive_poses: [{}]
    operation: "b'\\\\x00'"
""",
        )
    )
    assert (scene.obstacles[0].length, scene.obstacles[0].radius) == (0.2, 0.05)


# ---------------------------------------------------------------------------- motion requests
REQUEST = (
    """
group_name: panda_arm
planner_id: ''
allowed_planning_time: 2.5
num_planning_attempts: 3
workspace_parameters: {min_corner: {x: -1, y: -1, z: -1}, max_corner: {x: 1, y: 1, z: 1}}
start_state:
  joint_state:
    header: {frame_id: panda_link0}
    name: [panda_joint7, panda_joint6, panda_joint5, panda_joint4, panda_joint3, panda_joint2,
           panda_joint1, panda_finger_joint1]
    position: [7, 6, 5, 4, 3, 2, 1, 0.04]
  multi_dof_joint_state: {joint_names: [], transforms: []}
  attached_collision_objects: []
  is_diff: false
goal_constraints:
  - name: first
    joint_constraints:
"""
    + "".join(
        f"      - {{joint_name: panda_joint{i}, position: {i / 10}, tolerance_above: 0.01,"
        f" tolerance_below: 0.02, weight: 1.0}}\n"
        for i in range(1, 8)
    )
    + """
    position_constraints: []
    orientation_constraints: []
  - joint_constraints:
"""
    + "".join(
        f"      - {{joint_name: panda_joint{i}, position: {-i}}}\n" for i in (3, 1, 2, 4, 5, 6, 7)
    )
    + """
path_constraints: {name: '', joint_constraints: [], position_constraints: []}
"""
)


def test_motion_request_reads_start_goals_and_tolerances(tmp_path):
    path = _write(tmp_path, REQUEST)
    req = load_motion_request(path)
    assert (req.group_name, req.planner_id, req.allowed_planning_time) == ("panda_arm", None, 2.5)
    assert req.source == path
    assert req.start["panda_joint3"] == 3.0 and req.start["panda_finger_joint1"] == 0.04
    assert len(req.goals) == 2 and req.goals[1]["panda_joint3"] == -3.0
    assert req.tolerances[0]["panda_joint2"] == (0.02, 0.01)  # (below, above)
    assert req.tolerances[1]["panda_joint2"] == (None, None)
    start, goals = req.to_vectors(PANDA, ignore=["panda_finger_joint1"])
    np.testing.assert_array_equal(start, np.arange(1.0, 8.0))
    np.testing.assert_allclose(goals, [np.arange(1, 8) / 10, -np.arange(1.0, 8.0)])
    # Any joint order: the vectors follow the given names.
    start_r, goals_r = req.to_vectors(PANDA[::-1], ignore=["panda_finger_joint1"])
    np.testing.assert_array_equal(start_r, start[::-1])
    np.testing.assert_array_equal(goals_r, goals[:, ::-1])
    with pytest.raises(dataclasses.FrozenInstanceError):
        req.group_name = "x"  # type: ignore[misc]
    with pytest.raises(TypeError):
        req.start["panda_joint1"] = 0.0  # type: ignore[index]


@pytest.mark.parametrize("wrapper", ["motion_plan_request", "request"])
def test_motion_request_wrappers(tmp_path, wrapper):
    body = "\n".join("  " + line for line in REQUEST.splitlines())
    extra = "planning_options: {plan_only: true}\n" if wrapper == "request" else ""
    req = load_motion_request(_write(tmp_path, f"{extra}{wrapper}:\n{body}\n"))
    assert req.group_name == "panda_arm" and len(req.goals) == 2


def test_to_vectors_names_missing_and_unknown_joints(tmp_path):
    req = load_motion_request(_write(tmp_path, REQUEST))
    with pytest.raises(InvalidInputError) as err:
        req.to_vectors(PANDA)  # the finger is not a planning joint and not ignored
    msg = str(err.value)
    assert "start_state" in msg and "'panda_finger_joint1'" in msg and "panda_joint7" in msg
    assert str(req.source) in msg
    with pytest.raises(InvalidInputError) as err:
        req.to_vectors((*PANDA, "panda_joint8"), ignore=["panda_finger_joint1"])
    assert "missing planning joint(s) ['panda_joint8']" in str(err.value)
    direct = MotionRequest(start={"a": 1.0, "b": 2.0}, goals=({"a": 0.0},))
    with pytest.raises(InvalidInputError, match=r"goal_constraints\[0\]: missing .*'b'"):
        direct.to_vectors(["a", "b"])
    with pytest.raises(InvalidInputError, match="at least one goal"):
        MotionRequest(start={}, goals=())


def test_example_request_file():
    req = load_motion_request(ROBOTS_DIR / "scenes" / "panda_request.yaml")
    start, goals = req.to_vectors(PANDA, ignore=["panda_finger_joint1", "panda_finger_joint2"])
    assert start.shape == (7,) and goals.shape == (1, 7)
    assert req.allowed_planning_time == 5.0


@pytest.mark.parametrize(
    ("body", "field", "words"),
    [
        ("group_name: arm\n", "goal_constraints", ["nonempty list"]),
        (
            "goal_constraints:\n  - {position_constraints: [{link_name: hand}], joint_constraints:"
            " [{joint_name: j, position: 0}]}\n",
            "joint_constraints",
            ["goal_constraints[0]", "cannot be combined with other constraints"],
        ),
        (
            "goal_constraints:\n  - {joint_constraints: []}\n",
            "joint_constraints",
            ["goal_constraints[0]", "nonempty list"],
        ),
        (
            "goal_constraints:\n  - {joint_constraints: [{joint_name: j}]}\n",
            "position",
            ["goal_constraints[0].joint_constraints[0] ('j')", "missing required field 'position'"],
        ),
        (
            "goal_constraints:\n  - {joint_constraints: [{joint_name: j, position: up}]}\n",
            "position",
            ["joint_constraints[0] ('j')", "finite number"],
        ),
        (
            "goal_constraints:\n  - {joint_constraints: [{joint_name: j, position: 0, tolerance_above:"
            " -1}]}\n",
            "tolerance_above",
            ["('j')", ">= 0"],
        ),
        (
            "goal_constraints:\n  - {joint_constraints: [{joint_name: j, position: 0},"
            " {joint_name: j, position: 1}]}\n",
            "joint_name",
            ["joint_constraints[1]", "twice"],
        ),
        (
            "goal_constraints:\n  - {joint_constraints: [{name: j, position: 0}]}\n",
            "name",
            ["joint_constraints[0]", "unknown field", "joint_name"],
        ),
        (
            "start_state: {joint_state: {name: [a, b], position: [1]}}\ngoal_constraints:\n"
            "  - {joint_constraints: [{joint_name: a, position: 0}]}\n",
            "position",
            ["start_state.joint_state", "2 numbers"],
        ),
        (
            "start_state: {joint_state: {name: [a, a], position: [1, 2]}}\ngoal_constraints:\n"
            "  - {joint_constraints: [{joint_name: a, position: 0}]}\n",
            "name",
            ["repeats"],
        ),
        (
            "start_state: {joint_state: {name: [a], position: [.nan]}}\ngoal_constraints:\n"
            "  - {joint_constraints: [{joint_name: a, position: 0}]}\n",
            "position[0]",
            ["start_state.joint_state", "finite number"],
        ),
        (
            "start_state: {multi_dof_joint_state: {joint_names: [base]}}\ngoal_constraints:\n"
            "  - {joint_constraints: [{joint_name: a, position: 0}]}\n",
            "multi_dof_joint_state",
            ["start_state.multi_dof_joint_state", "same length"],
        ),
        (
            "start_state: {multi_dof_joint_state: {joint_names: [virtual_joint], transforms: ["
            "{translation: [0, 0, 0.5], rotation: [0, 0, 0, 1]}]}}\ngoal_constraints:\n"
            "  - {joint_constraints: [{joint_name: a, position: 0}]}\n",
            "multi_dof_joint_state",
            ["'virtual_joint'", "translation [0.0, 0.0, 0.5]", "only the identity"],
        ),
        (
            "path_constraints: {joint_constraints: [{joint_name: a, position: 0}]}\ngoal_constraints:\n"
            "  - {joint_constraints: [{joint_name: a, position: 0}]}\n",
            "path_constraints",
            ["not supported"],
        ),
        (
            "allowed_planning_time: -1\ngoal_constraints:\n"
            "  - {joint_constraints: [{joint_name: a, position: 0}]}\n",
            "allowed_planning_time",
            [">= 0"],
        ),
        (
            "group_nam: arm\ngoal_constraints:\n  - {joint_constraints: [{joint_name: a, position: 0}]}\n",
            "group_nam",
            ["unknown field", "group_name"],
        ),
        ("- 1\n", "request", ["must be a mapping"]),
    ],
)
def test_motion_request_errors_name_the_file_entry_and_field(tmp_path, body, field, words):
    path = _write(tmp_path, body)
    with pytest.raises(InvalidInputError) as err:
        load_motion_request(path)
    msg = str(err.value)
    assert str(path) in msg
    assert err.value.name == field
    for word in words:
        assert word in msg, f"{word!r} not in {msg!r}"


def test_unreadable_request_file(tmp_path):
    with pytest.raises(InvalidInputError, match=r"cannot read motion request file .*nope\.yaml"):
        load_motion_request(tmp_path / "nope.yaml")
    with pytest.raises(InvalidInputError, match=r"invalid YAML at line"):
        load_motion_request(_write(tmp_path, "goal_constraints: [\n"))

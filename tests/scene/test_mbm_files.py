"""MotionBenchMaker's MoveIt files, as MoveIt writes them: every shared file loads, and each
reading rule (header-less objects, fixed frames, virtual joints, the allowed collision matrix,
inline meshes) is checked on the real files or on a minimal variant of one."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from wosmanip.errors import InvalidInputError
from wosmanip.planning import robot_in_scene
from wosmanip.robot import ROBOTS_DIR, load_robot
from wosmanip.robot.distance import ExactDistance
from wosmanip.scene import load_motion_request, load_scene
from wosmanip.scene.scene import Obstacle, Scene

MBM = ROBOTS_DIR / "mbm" / "panda"
SCENES = sorted(MBM.glob("*/scene*.yaml"))
REQUESTS = sorted(MBM.glob("*/request*.yaml"))


def _doc(path: Path) -> dict:
    return yaml.safe_load(path.read_text())


def _write(tmp_path: Path, doc: dict, name: str = "scene.yaml") -> Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump(doc))
    return path


def test_every_shared_scene_and_request_loads():
    """The 70 scenes and 70 requests of the development subset load with no edits."""
    assert len(SCENES) == 70 and len(REQUESTS) == 70
    panda = load_robot("panda")
    for path in SCENES:
        scene = load_scene(path)
        doc = _doc(path)
        n_primitives = sum(len(o["primitives"]) for o in doc["world"]["collision_objects"])
        assert len(scene) == n_primitives, path
    for path in REQUESTS:
        start, goals = load_motion_request(path).to_vectors(
            panda.planning_joints, ignore=panda.locked
        )
        assert start.shape == (7,) and goals.shape == (1, 7), path


def test_header_less_objects_are_posed_in_the_fixed_frame(tmp_path):
    """MoveIt writes objects with no header, in the frame of fixed_frame_transforms."""
    doc = _doc(MBM / "box" / "scene0001.yaml")
    plain = load_scene(MBM / "box" / "scene0001.yaml")
    first = doc["world"]["collision_objects"][0]
    # The shared file names the identity frame: positions are those of the file.
    np.testing.assert_allclose(plain.obstacles[0].position, first["primitive_poses"][0]["position"])
    # Move the fixed frame: every object moves with it.
    shift = [0.1, -0.2, 0.3]
    doc["fixed_frame_transforms"][0]["transform"]["translation"] = shift
    moved = load_scene(_write(tmp_path, doc))
    for a, b in zip(plain.obstacles, moved.obstacles, strict=True):
        np.testing.assert_allclose(np.subtract(b.position, a.position), shift, atol=1e-12)
    # An object with its own header keeps the header's frame (world, the robot's root).
    doc["world"]["collision_objects"][0]["header"] = {"frame_id": "world_root"}
    with pytest.raises(InvalidInputError, match="'world_root', which is not a known frame"):
        load_scene(_write(tmp_path, doc))
    doc["world"]["collision_objects"][0]["header"] = {"frame_id": "panda_link0"}
    own = load_scene(_write(tmp_path, doc))
    np.testing.assert_allclose(own.obstacles[0].position, plain.obstacles[0].position)


def test_header_less_objects_need_a_single_fixed_frame(tmp_path):
    """With two fixed frames an object without a header has no default frame: refused."""
    doc = _doc(MBM / "box" / "scene0001.yaml")
    extra = {"child_frame_id": "table", "transform": {"translation": [1, 0, 0]}}
    doc["fixed_frame_transforms"].append(extra)
    with pytest.raises(InvalidInputError, match="name several frames") as err:
        load_scene(_write(tmp_path, doc))
    assert err.value.name == "header.frame_id"
    # Named frames then resolve, including the extra fixed frame.
    for obj in doc["world"]["collision_objects"]:
        obj["header"] = {"frame_id": "table"}
    scene = load_scene(_write(tmp_path, doc))
    plain = load_scene(MBM / "box" / "scene0001.yaml")
    np.testing.assert_allclose(
        np.subtract(scene.obstacles[0].position, plain.obstacles[0].position), [1, 0, 0]
    )


def test_virtual_joint_identity_is_accepted_and_any_other_pose_refused(tmp_path):
    """The identity virtual joint of every shared file loads; a moved base is a one-line error."""
    doc = _doc(MBM / "box" / "scene0001.yaml")
    doc["robot_state"]["multi_dof_joint_state"]["transforms"][0]["translation"] = [0, 0, 0.5]
    with pytest.raises(InvalidInputError) as err:
        load_scene(_write(tmp_path, doc))
    msg = str(err.value)
    assert "virtual_joint" in msg and "only the identity" in msg and "\n" not in msg
    req = _doc(MBM / "box" / "request0001.yaml")
    req["start_state"]["multi_dof_joint_state"]["transforms"][0]["rotation"] = [0, 0, 1, 0]
    with pytest.raises(InvalidInputError, match=r"rotation \[0.0, 0.0, 1.0, 0.0\]"):
        load_motion_request(_write(tmp_path, req, "request.yaml"))


def test_allowed_planning_time_is_read():
    """The request's allowed_planning_time is kept (the CLI takes it as the time budget)."""
    request = load_motion_request(MBM / "box" / "request0001.yaml")
    assert request.allowed_planning_time == pytest.approx(60.0)
    assert request.planner_id == "BKPIECEGood"


def test_allowed_collision_matrix_removes_self_pairs_next_to_the_srdf():
    """A pair the ACM allows leaves the exact self check; the SRDF's pairs stay removed."""
    scene = load_scene(MBM / "box" / "scene0001.yaml")
    assert ("panda_hand", "panda_link4") in scene.allowed_collisions
    panda = load_robot("panda")
    robot = robot_in_scene(panda, scene)
    links = panda.geometry_links()

    def link_pairs(r):
        return {
            frozenset((links[p.first], links[p.second])) for p in r.collision_model.collisionPairs
        }

    before, after = link_pairs(panda), link_pairs(robot)
    assert after < before
    removed = before - after
    assert removed and all(tuple(sorted(p)) in scene.allowed_collisions for p in removed)
    assert len(panda.collision_model.collisionPairs) > len(robot.collision_model.collisionPairs)
    # The original robot is untouched.
    assert link_pairs(load_robot("panda")) == before


def test_allowed_collision_between_a_link_and_an_obstacle_is_refused():
    """Distances never skip an obstacle: an ACM entry letting a link touch one is an error."""
    box = Obstacle("Can1/0", "sphere", radius=0.1)
    scene = Scene(obstacles=(box,), allowed_collisions=frozenset({("panda_hand", "Can1")}))
    with pytest.raises(InvalidInputError, match="touch obstacles"):
        robot_in_scene(load_robot("panda"), scene)


def test_moveit_mesh_measures_like_the_box_it_describes(tmp_path):
    """An inline shape_msgs/Mesh cube reads as the same box: equal Coal distances outside."""
    v = [[x, y, z] for x in (-0.1, 0.1) for y in (-0.1, 0.1) for z in (-0.1, 0.1)]
    faces = [[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
             [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]]  # fmt: skip
    pose = {"position": [0.6, 0.3, 0.6], "orientation": [0, 0, 0.3826834, 0.9238795]}
    doc = {
        "world": {
            "collision_objects": [
                {
                    "id": "cube",
                    "meshes": [
                        {
                            "vertices": [dict(zip("xyz", p, strict=True)) for p in v],
                            "triangles": [{"vertex_indices": f} for f in faces],
                        }
                    ],
                    "mesh_poses": [pose],
                },
                {
                    "id": "box",
                    "primitives": [{"type": "box", "dimensions": [0.2, 0.2, 0.2]}],
                    "primitive_poses": [pose],
                },
            ]
        }
    }
    scene = load_scene(_write(tmp_path, doc))
    assert [o.name for o in scene.obstacles] == ["cube/mesh0", "box/0"]
    panda = load_robot("panda")
    q = np.array([0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8])
    d_mesh = ExactDistance(panda, Scene(obstacles=scene.obstacles[:1])).task_distance(q)
    d_box = ExactDistance(panda, Scene(obstacles=scene.obstacles[1:])).task_distance(q)
    assert d_mesh > 0.01 and d_mesh == pytest.approx(d_box, abs=1e-6)

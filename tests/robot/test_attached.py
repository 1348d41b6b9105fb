"""Attached objects (``wosmanip.robot.attached``): a held object is part of the robot for the
cover, the exact distances, the self pairs, the planner, ``verify`` and MoveIt's messages."""

from __future__ import annotations

import json

import numpy as np
import pytest

from wosmanip.domains.spheres import SphereCoverDomain
from wosmanip.errors import InvalidInputError
from wosmanip.plan_metadata import metadata_robot, metadata_scene
from wosmanip.planning import RobotProblem, plan_robot, settings_for
from wosmanip.robot import ROBOTS_DIR, load_robot
from wosmanip.robot.attached import (
    AttachedObject,
    finger_sides,
    grasped_object,
    hand_link,
    take_from_scene,
)
from wosmanip.scene import load_motion_request, load_scene
from wosmanip.scene.request import motion_request_from_dict
from wosmanip.scene.scene import Obstacle, Scene
from wosmanip.verify import verify_path, verify_waypoints

FINGERS = ("panda_leftfinger", "panda_rightfinger")
Q0 = np.array([-1.0, 0.3, 0.0, -1.8, 0.0, 2.1, 0.785])
Q1 = np.array([1.0, 0.3, 0.0, -1.8, 0.0, 2.1, 0.785])


@pytest.fixture(scope="module")
def panda():
    return load_robot("panda")


def _rod(panda):
    """The Panda holding a 24 cm rod that sticks out 0.2 m past the fingers."""
    rod = Obstacle(name="rod", type="box", half_extents=(0.01, 0.01, 0.12), position=(0, 0, 0.24))
    return panda.attach(AttachedObject(name="rod", link="panda_hand", shapes=(rod,),
                                       touch_links=FINGERS))  # fmt: skip


def _post_scene(held):
    """A ball where the rod's tip passes halfway along the straight line Q0 -> Q1."""
    gd = held.geometry_data(0.5 * (Q0 + Q1))
    tip = gd.oMg[held.collision_model.ngeoms - 1].act(np.array([0.0, 0.0, 0.12]))
    return Scene(obstacles=(Obstacle(name="post", type="sphere", radius=0.04,
                                     position=tuple(tip)),), name="post")  # fmt: skip


def test_the_object_joins_the_model_with_self_pairs_except_its_touch_links(panda):
    held = _rod(panda)
    n = panda.collision_model.ngeoms
    assert held.collision_model.ngeoms == n + 1 and held.attached[0].name == "rod"
    links = panda.geometry_links()
    new_pairs = [p for p in held.collision_model.collisionPairs if n in (p.first, p.second)]
    partners = {links[min(p.first, p.second)] for p in new_pairs}
    assert partners == set(links) - {"panda_hand", *FINGERS}
    assert len(new_pairs) == sum(link not in {"panda_hand", *FINGERS} for link in links)
    assert held.detach("rod") is panda and held.without_attached() is panda
    assert panda.attached == () and panda.collision_model.ngeoms == n  # unchanged


def test_the_cover_never_reads_more_than_exact_coal_with_the_object(panda):
    held = _rod(panda)
    scene = load_scene(ROBOTS_DIR / "mbm" / "panda" / "table_pick" / "scene0001.yaml")
    dom, bare = SphereCoverDomain(held, scene), SphereCoverDomain(panda, scene)
    qs = np.random.default_rng(4).uniform(panda.lower, panda.upper, size=(200, panda.dim))
    fast, exact = dom.task_distance(qs), dom.exact_task_distance(qs)
    free = exact > 0
    assert free.sum() > 100 and np.all(fast[free] <= exact[free] + 1e-12)
    assert np.all(fast[~free] <= 1e-12)  # every collision is seen
    # The object only adds geometry: never a larger certified radius, often a smaller one.
    c, c0 = dom.clearance(qs), bare.clearance(qs)
    assert np.all(c <= c0 + 1e-12) and np.mean(c < c0 - 1e-9) > 0.1
    # The robot's own balls are those it has without the object (and their disk cache).
    own = {cv.geometry_index: cv for cv in bare.covers}
    for cv in dom.covers:
        if cv.geometry_index in own:
            assert np.array_equal(cv.centres, own[cv.geometry_index].centres)


def test_the_planner_goes_around_a_post_only_the_held_rod_would_hit(panda, tmp_path):
    held = _rod(panda)
    scene = _post_scene(held)
    line = np.linspace(Q0, Q1, 60)
    assert verify_waypoints(panda, scene, line).ok  # the arm alone passes the post
    bad = verify_waypoints(held, scene, line)
    assert not bad.ok and bad.min_clearance < 0  # verify rejects a path that ignores the rod
    s = settings_for(held, {"time_budget": 30}, seed=1)
    result = plan_robot(RobotProblem(robot=held, scene=scene, scene_path=None, start=Q0,
                                     goals=Q1[None]),
                        walk=s.walk, planner=s.planner, goal_model=s.goal_model,
                        goal_radius=s.goal_radius)  # fmt: skip
    assert str(result.status) == "reached" and result.certified
    assert result.length > np.linalg.norm(Q1 - Q0) + 0.05  # around the post, not through it
    report = verify_waypoints(held, scene, result.waypoints)
    assert report.ok and report.min_clearance > 0
    assert result.metadata["attached"][0]["name"] == "rod"


def test_path_json_records_the_object_and_verify_rebuilds_it(panda, tmp_path):
    sp = ROBOTS_DIR / "mbm" / "panda" / "table_pick" / "scene0001.yaml"
    request = load_motion_request(sp.parent / "request0001.yaml")
    robot = load_robot("panda", start_state=request.start)
    problem = RobotProblem.from_request(request, robot, load_scene(sp), scene_path=sp)
    grasp = problem.goals[0]
    assert grasped_object(robot, problem.scene, grasp) == "Can1"
    held, scene = take_from_scene(robot, problem.scene, "Can1", grasp)
    assert "Can1/0" not in {o.name for o in scene.obstacles} and held.attached[0].from_scene
    # The can stays where it was in the world, now riding on the hand.
    gd = held.geometry_data(grasp)
    can = next(o for o in problem.scene.obstacles if o.name == "Can1/0")
    np.testing.assert_allclose(gd.oMg[held.collision_model.ngeoms - 1].translation,
                               can.position, atol=1e-12)  # fmt: skip
    s = settings_for(held, {"time_budget": 30}, seed=2)
    result = plan_robot(RobotProblem(robot=held, scene=scene, scene_path=sp, start=grasp,
                                     goals=problem.start[None]),
                        walk=s.walk, planner=s.planner, goal_model=s.goal_model,
                        goal_radius=s.goal_radius)  # fmt: skip
    path = tmp_path / "path.json"
    result.to_json(path)
    doc = json.loads(path.read_text())
    rebuilt = metadata_robot(doc["metadata"])
    assert [a.to_dict() for a in rebuilt.attached] == [a.to_dict() for a in held.attached]
    assert "Can1/0" not in {o.name for o in metadata_scene(doc["metadata"]).obstacles}
    assert verify_path(path).ok
    # Without the record, verify rebuilds the bare arm in the whole scene: the path then no
    # longer starts where it was planned to (the can is in the world again, between the
    # fingers), and the certified radii are not those of that robot.
    del doc["metadata"]["attached"]
    other = tmp_path / "bare.json"
    other.write_text(json.dumps(doc))
    assert not verify_path(other).ok


def test_moveit_start_states_attach_their_objects_in_the_link_or_world_frame(panda):
    def request(frame, position):
        return motion_request_from_dict({
            "group_name": "panda_arm",
            "start_state": {
                "joint_state": {"name": [f"panda_joint{i}" for i in range(1, 8)],
                                "position": Q0.tolist()},
                "attached_collision_objects": [{
                    "link_name": "panda_hand", "touch_links": list(FINGERS),
                    "object": {"id": "box", "header": {"frame_id": frame},
                               "primitives": [{"type": 1, "dimensions": [0.04, 0.04, 0.04]}],
                               "primitive_poses": [{"position": position,
                                                    "orientation": [0, 0, 0, 1]}]}}]},
            "goal_constraints": [{"joint_constraints": [
                {"joint_name": f"panda_joint{i}", "position": float(v)}
                for i, v in enumerate(Q1, start=1)]}],
        })  # fmt: skip

    on_link = RobotProblem.from_request(request("panda_hand", [0, 0, 0.25]), panda,
                                        Scene(obstacles=()))  # fmt: skip
    world_at = on_link.robot.geometry_data(Q0).oMg[panda.collision_model.ngeoms]
    in_world = RobotProblem.from_request(request("world", world_at.translation.tolist()),
                                         panda, Scene(obstacles=()))  # fmt: skip
    again = in_world.robot.geometry_data(Q0).oMg[panda.collision_model.ngeoms]
    np.testing.assert_allclose(again.translation, world_at.translation, atol=1e-12)
    assert in_world.robot.attached[0].touch_links == FINGERS
    with pytest.raises(InvalidInputError, match="frame 'nowhere'"):
        RobotProblem.from_request(request("nowhere", [0, 0, 0]), panda, Scene(obstacles=()))


@pytest.mark.parametrize(
    ("kwargs", "words"),
    [
        ({"link": "panda_wrist"}, "link 'panda_wrist' is not a link of robot"),
        ({"touch_links": ("finger",)}, "touch_links ['finger'] name no link"),
    ],
)
def test_bad_attachments_are_one_clear_line(panda, kwargs, words):
    box = Obstacle(name="b", type="box", half_extents=(0.02, 0.02, 0.02))
    obj = AttachedObject(**{"name": "b", "link": "panda_hand", "shapes": (box,), **kwargs})
    with pytest.raises(InvalidInputError) as err:
        panda.attach(obj)
    assert words in str(err.value) and "\n" not in str(err.value)


def test_other_bad_input_names_the_value(panda):
    box = Obstacle(name="b", type="box", half_extents=(0.02, 0.02, 0.02))
    with pytest.raises(InvalidInputError, match="has no shapes"):
        AttachedObject(name="b", link="panda_hand", shapes=())
    held = panda.attach(AttachedObject(name="b", link="panda_hand", shapes=(box,)))
    with pytest.raises(InvalidInputError, match="already holds an object named 'b'"):
        held.attach(AttachedObject(name="b", link="panda_hand", shapes=(box,)))
    with pytest.raises(InvalidInputError, match="holds no object named 'c'"):
        held.detach("c")
    with pytest.raises(InvalidInputError, match="has no object 'Mug'"):
        take_from_scene(panda, Scene(obstacles=(box,)), "Mug", Q0)
    assert hand_link(panda) == "panda_hand"


def test_the_replay_draws_the_held_object_in_its_own_colour(panda):
    from wosmanip.replay.geometry import robot_parts
    from wosmanip.replay.resolve import resolve_robot

    held = _rod(panda)
    parts = {p.name: p for p in robot_parts(held, "collision", 0.01)}
    assert "rod_0" in parts and len(parts) == len(robot_parts(panda, "collision", 0.01)) + 1
    assert parts["rod_0"].color != parts["panda_hand_0"].color
    visual = resolve_robot(held, {}, None, visual=True)
    assert "rod_0" in {p.name for p in robot_parts(visual, "visual", 0.01)}


def test_no_grasped_object_is_named_when_nothing_is_between_the_fingers(panda):
    scene = load_scene(ROBOTS_DIR / "mbm" / "panda" / "table_pick" / "scene0001.yaml")
    with pytest.raises(InvalidInputError, match="no object is between the fingers") as err:
        grasped_object(panda, scene, Q0)
    assert "mm from their sides" in str(err.value) and "\n" not in str(err.value)


def _mbm_grasp(robot_name: str, scene_name: str, index: int):
    folder = ROBOTS_DIR / "mbm" / robot_name / scene_name
    scene = load_scene(folder / f"scene{index:04d}.yaml")
    request = load_motion_request(folder / f"request{index:04d}.yaml")
    robot = load_robot(robot_name, group=request.group_name, start_state=request.start)
    problem = RobotProblem.from_request(request, robot, scene)
    return problem.robot, scene, problem.goals[0]


def test_the_robotiq_fingers_group_by_side_though_they_hang_from_different_knuckles():
    robot, _, grasp = _mbm_grasp("ur5", "cage", 1)
    sides = finger_sides(robot, hand_link(robot), grasp)
    assert sorted(sides) == [("robotiq_85_left_finger_tip_link", "robotiq_85_left_finger_link"),
                             ("robotiq_85_right_finger_tip_link",
                              "robotiq_85_right_finger_link")]  # fmt: skip


def test_the_object_between_the_fingers_is_held_not_the_board_nearer_one_finger():
    """Fetch's bookshelf_thin #3: one open finger lies nearer the shelf's upright than the can
    between both; the can is the grasped object (the upright was, by the nearest finger)."""
    robot, scene, grasp = _mbm_grasp("fetch", "bookshelf_thin", 3)
    assert grasped_object(robot, scene, grasp) == "Can5"
    with pytest.raises(InvalidInputError, match="within 5 mm"):
        grasped_object(robot, scene, grasp, within=0.005)

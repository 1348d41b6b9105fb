"""Pick and place (``wosmanip.planning.pick_place``, ``wosmanip pick-place``): three certified
legs, the object in the world, in the hand, then at its new place, each rebuilt by verify; and a
lift leg between the first two where the object rests on something."""

from __future__ import annotations

import json

import numpy as np
import pinocchio as pin
import pytest

from wosmanip.cli import main
from wosmanip.errors import InvalidInputError
from wosmanip.plan_metadata import metadata_scene
from wosmanip.planning import RobotProblem
from wosmanip.planning.pick_place import REQUIRED_LEGS, ObjectPose, pick_place
from wosmanip.robot import ROBOTS_DIR, load_robot
from wosmanip.scene import load_motion_request, load_scene
from wosmanip.trajectory.core import Trajectory
from wosmanip.trajectory.timing import TimingSettings
from wosmanip.verify import verify_path

SCENE = ROBOTS_DIR / "mbm" / "panda" / "table_pick" / "scene0003.yaml"
REQUEST = SCENE.parent / "request0003.yaml"
#: The grasp turned 0.6 rad about the base: the can in free space over the table.
TURN = 0.6


@pytest.fixture(scope="module")
def task():
    request = load_motion_request(REQUEST)
    robot = load_robot("panda", start_state=request.start)
    scene = load_scene(SCENE)
    problem = RobotProblem.from_request(request, robot, scene, scene_path=SCENE)
    place = problem.goals[0].copy()
    place[0] += TURN
    return robot, scene, problem.start, problem.goals[0], place


@pytest.fixture(scope="module")
def done(task, tmp_path_factory):
    robot, scene, start, grasp, place = task
    result = pick_place(robot, scene, start, grasp, "Can1", place, scene_path=SCENE,
                        overrides={"time_budget": 30}, timing=TimingSettings())  # fmt: skip
    folder = tmp_path_factory.mktemp("pp")
    result.write(folder)
    return result, folder


def _pose(obstacle):
    return pin.SE3(obstacle.rotation, np.asarray(obstacle.position))


def test_three_certified_legs_each_verified_from_its_path_json(done, task):
    result, folder = done
    _, _, start, grasp, place = task
    assert result.success and result.certified
    assert list(result.legs) == list(REQUIRED_LEGS)  # the can rests on nothing: no lift
    ends = [result.legs[leg].waypoints[[0, -1]] for leg in REQUIRED_LEGS]
    for (a, b), (c, d) in zip([(start, grasp), (grasp, place), (place, start)], ends, strict=True):
        np.testing.assert_allclose(c, a, atol=1e-9)
        np.testing.assert_allclose(d, b, atol=1e-9)
    for leg in REQUIRED_LEGS:
        assert verify_path(folder / leg / "path.json").ok, leg
    summary = json.loads((folder / "pick_place.json").read_text())
    assert summary["status"] == "reached" and summary["held"]["name"] == "Can1"


def test_the_object_is_in_the_world_then_in_the_hand_then_at_its_place(done, task):
    _, folder = done
    _, scene, _, _, _ = task
    docs = {leg: json.loads((folder / leg / "path.json").read_text()) for leg in REQUIRED_LEGS}
    worlds = {leg: {o.name: o for o in metadata_scene(docs[leg]["metadata"]).obstacles}
              for leg in REQUIRED_LEGS}  # fmt: skip
    picked = next(o for o in scene.obstacles if o.name == "Can1/0")
    assert worlds["approach"]["Can1/0"] == picked
    assert "Can1/0" not in worlds["carry"] and docs["carry"]["metadata"]["attached"]
    # Where the retreat finds the can: where the hand left it, the grasp turned by TURN.
    left = worlds["retreat"]["Can1/0"]
    turn = pin.SE3(pin.utils.rpyToMatrix(0, 0, TURN), np.zeros(3))
    expected = turn * _pose(picked)  # joint 1 turns about the base's z axis through 0
    assert np.allclose(_pose(left).translation, expected.translation, atol=1e-6)
    assert np.allclose(_pose(left).rotation, expected.rotation, atol=1e-6)
    others = set(worlds["approach"]) - {"Can1/0"}
    assert others <= set(worlds["retreat"]) and others <= set(worlds["carry"])


def test_the_sequence_is_timed_at_rest_at_the_grasp_and_the_place(done):
    result, folder = done
    traj = result.trajectory
    legs = [result.legs[leg] for leg in REQUIRED_LEGS]
    seq = result.sequence()
    assert traj.positions.shape[1] == 7 and len(traj.waypoint_times) == len(seq)
    for k in result.junctions():
        i = int(np.flatnonzero(np.isclose(traj.times, traj.waypoint_times[k]))[0])
        assert np.allclose(traj.velocities[i], 0.0) and np.allclose(traj.positions[i], seq[k])
    assert traj.limit_excess()[0] <= 1e-9 and traj.limit_excess()[1] <= 1e-9
    assert (folder / "trajectory.yaml").exists() and (folder / "trajectory.csv").exists()
    assert sum(len(r.waypoints) - 1 for r in legs) == len(seq) - 1


def test_a_place_pose_puts_the_object_there(task):
    robot, scene, start, grasp, _ = task
    target = ObjectPose(position=(0.91375, 0.15922, 0.30418), quaternion=(0, 0, 0.06495, 0.99789),
                        position_tolerance=1e-3, orientation_tolerance=1e-2)  # fmt: skip
    result = pick_place(robot, scene, start, grasp, "Can1", target, scene_path=SCENE,
                        overrides={"time_budget": 30})  # fmt: skip
    assert result.success and result.certified
    left = next(o for o in result.placed if o.name == "Can1/0")
    assert np.linalg.norm(np.asarray(left.position) - target.position) <= 1e-3 + 1e-9


def test_the_replay_carries_the_object_only_between_grasp_and_place(done, tmp_path):
    from wosmanip.replay import write_pick_place_replay
    from wosmanip.replay.builder import Carried, ReplayBuilder

    result, _ = done
    robot = result.problems["approach"].robot
    seq = result.sequence()
    grasp, place = result.junctions()
    times = result.trajectory.waypoint_times
    held = result.held
    builder = ReplayBuilder(robot, result.problems["carry"].scene, seq, np.zeros(len(seq)),
                            geometry="collision", fps=10.0, duration=None, safe_balls=False,
                            safe_ball_samples=3, max_triangles=1000,
                            trajectory=result.trajectory,
                            carried=Carried(shapes=held.shapes, link=held.link,
                                            span=(float(times[grasp]), float(times[place]))))  # fmt: skip
    poses = builder._carried_poses()
    fid = robot.model.getFrameId(held.link)
    at = {k: robot.forward(seq[k]).oMf[fid].homogeneous for k in (grasp, place)}
    assert np.allclose(poses[0], at[grasp], atol=1e-9)  # waits at the pick
    assert np.allclose(poses[-1], at[place], atol=1e-9)  # stays at the place
    assert len({p.tobytes() for p in poses}) > 10  # and rides in between
    out = write_pick_place_replay(result, tmp_path / "replay.html")
    assert out.stat().st_size > 10_000


def test_concatenation_refuses_trajectories_that_do_not_meet():
    def line(a, b):
        from wosmanip.trajectory.timing import time_waypoints

        return time_waypoints(np.array([a, b]), [1.0, 1.0], [2.0, 2.0])

    one, two = line([0, 0], [1, 0]), line([1, 0], [1, 1])
    both = Trajectory.concatenate([one, two])
    assert both.duration == pytest.approx(one.duration + two.duration)
    np.testing.assert_allclose(both.at(one.duration), [1, 0], atol=1e-12)
    with pytest.raises(InvalidInputError, match="starts 1 rad from where trajectory 0 ends"):
        Trajectory.concatenate([one, line([2, 0], [1, 1])])


def test_the_cli_plans_the_sequence_and_bad_input_is_one_line(tmp_path, capsys, task):
    _, _, _, _, place = task
    base = ["pick-place", "--robot", "panda", "--scene", str(SCENE), "--request", str(REQUEST),
            "--out", str(tmp_path / "pp")]  # fmt: skip
    assert main([*base, "--place", *map(str, place), "--quiet"]) == 0
    assert "pick-place reached" in capsys.readouterr().out
    assert {p.name for p in (tmp_path / "pp").iterdir()} >= {*REQUIRED_LEGS, "pick_place.json"}
    assert main([*base, "--place", *map(str, place), "--object", "Mug"]) == 2
    err = capsys.readouterr().err.strip()
    assert "has no object 'Mug'" in err and len(err.splitlines()) == 1
    assert main([*base, "--place", "0", "1"]) == 2
    err = capsys.readouterr().err.strip()
    assert "place must be 7 finite joint values" in err and len(err.splitlines()) == 1


SHELF = ROBOTS_DIR / "mbm" / "panda" / "bookshelf_tall" / "scene0003.yaml"


@pytest.fixture(scope="module")
def shelf():
    """bookshelf_tall #3: its Can6 stands 10 mm inside shelf_bottom, so held, the carry would
    start in collision."""
    scene = load_scene(SHELF)
    request = load_motion_request(SHELF.parent / "request0003.yaml")
    robot = load_robot("panda", start_state=request.start)
    return robot, scene, RobotProblem.from_request(request, robot, scene, scene_path=SHELF)


@pytest.fixture(scope="module")
def lifted(shelf, tmp_path_factory):
    """Can6 picked and placed at the request's start, the hand then turned 0.3 rad."""
    robot, scene, problem = shelf
    path = SHELF
    away = problem.start + np.r_[0.3, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    result = pick_place(robot, scene, problem.start, problem.goals[0], "Can6", problem.start,
                        retreat=away, scene_path=path, overrides={"time_budget": 30},
                        timing=TimingSettings())  # fmt: skip
    out = tmp_path_factory.mktemp("lifted")
    result.write(out)
    return result, out, problem


def test_an_object_on_a_board_is_lifted_off_it_before_the_carry(lifted):
    result, _, problem = lifted
    assert result.success and result.certified
    assert list(result.legs) == ["approach", "lift", "carry", "retreat"]
    up, carry = result.legs["lift"], result.legs["carry"]
    assert up.method == "lift" and up.certified
    np.testing.assert_allclose(up.waypoints[0], problem.goals[0], atol=1e-9)
    np.testing.assert_array_equal(carry.waypoints[0], up.waypoints[-1])
    robot = result.problems["lift"].robot
    fid = robot.model.getFrameId(robot.ee_frame)
    z = [robot.forward(q).oMf[fid].translation[2] for q in up.waypoints]
    assert np.all(np.diff(z) > 0) and 0.002 <= z[-1] - z[0] <= 0.1  # straight up, off the board
    contact = up.metadata["allowed_contact"]
    assert contact == {"object": "Can6", "supports": ["shelf_bottom/0"]}
    # The grasp and the place stay where the object is taken and let go.
    grasp, place = result.junctions()
    seq = result.sequence()
    np.testing.assert_allclose(seq[grasp], problem.goals[0], atol=1e-9)
    np.testing.assert_allclose(seq[place], carry.waypoints[-1], atol=1e-12)


def test_verify_allows_the_lift_its_contact_and_nothing_more(lifted, tmp_path):
    """The lift's path.json verifies; without its allowed contact the same waypoints are in
    collision (the can inside the board) and its radii are refused; an allowed contact that
    names no obstacle of the scene is one line."""
    _, out, _ = lifted
    for leg in ("approach", "lift", "carry", "retreat"):
        assert verify_path(out / leg / "path.json").ok, leg
    allowed = verify_path(out / "lift" / "path.json").allowed_contact
    assert allowed == {"object": "Can6", "supports": ["shelf_bottom/0"]}
    assert verify_path(out / "carry" / "path.json").allowed_contact is None
    doc = json.loads((out / "lift" / "path.json").read_text())
    bare = {**doc, "metadata": {k: v for k, v in doc["metadata"].items() if k != "allowed_contact"}}
    (tmp_path / "bare.json").write_text(json.dumps(bare))
    report = verify_path(tmp_path / "bare.json")
    assert not report.collision_free and report.min_clearance < -0.005
    assert any("stored safe radii exceed the recomputed" in p for p in report.problems)
    contact = {"object": "Can6", "supports": ["shelf_x"]}
    wrong = {**doc, "metadata": {**doc["metadata"], "allowed_contact": contact}}
    (tmp_path / "wrong.json").write_text(json.dumps(wrong))
    with pytest.raises(InvalidInputError) as err:
        verify_path(tmp_path / "wrong.json")
    message = str(err.value)
    assert "\n" not in message and "['shelf_x'] of 'Can6' are not obstacles" in message


def test_the_lifted_sequence_is_timed_and_replayed_with_the_object_in_the_hand(lifted):
    result, out, _ = lifted
    seq = result.sequence()
    assert len(result.trajectory.waypoint_times) == len(seq)
    assert sum(len(r.waypoints) - 1 for r in result.legs.values()) == len(seq) - 1
    assert (out / "lift" / "path.json").exists()
    from wosmanip.replay import write_pick_place_replay

    html = write_pick_place_replay(result, out / "replay.html")
    assert html.stat().st_size > 10_000


def _ee_heights(result, leg):
    robot = result.problems[leg].robot
    fid = robot.model.getFrameId(robot.ee_frame)
    return np.array([robot.forward(q).oMf[fid].translation.copy()
                     for q in result.legs[leg].waypoints])  # fmt: skip


def test_a_place_on_a_board_is_reached_by_the_lift_off_it_run_backwards(shelf, tmp_path):
    """Placed as joints 0.05 rad beside the grasp, Can6 would again sink into shelf_bottom: the
    carry ends at the top of the lift off the place, and the lowering runs that lift down to
    the place itself, certified with the can-board contact allowed."""
    robot, scene, problem = shelf
    path = SHELF
    place = problem.goals[0] + np.r_[0.05, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    result = pick_place(robot, scene, problem.start, problem.goals[0], "Can6", place,
                        scene_path=path, overrides={"time_budget": 30})  # fmt: skip
    assert result.success and result.certified
    assert list(result.legs) == ["approach", "lift", "carry", "lower", "retreat"]
    low = result.legs["lower"]
    np.testing.assert_array_equal(low.waypoints[-1], place)
    np.testing.assert_array_equal(result.legs["carry"].waypoints[-1], low.waypoints[0])
    z = _ee_heights(result, "lower")[:, 2]
    assert np.all(np.diff(z) < 0)  # down onto the board
    assert low.metadata["allowed_contact"] == {"object": "Can6", "supports": ["shelf_bottom/0"]}
    result.write(tmp_path)
    assert verify_path(tmp_path / "lower" / "path.json").ok
    np.testing.assert_array_equal(result.sequence()[result.junctions()[1]], place)


def test_a_place_pose_on_the_table_is_carried_above_it_and_lowered_straight_down(
    task, tmp_path, monkeypatch
):
    """The can placed 1 mm into the table top (turned about the base as the joint place is):
    the carry ends 2 mm clear above the place, and the hand lowers it straight down; the can is
    let go within the pose's 1 mm of its place. A place that the largest rise cannot clear is
    refused in one line."""
    import coal

    robot, scene, start, grasp, _ = task
    obs = {o.name: o for o in scene.obstacles}
    can, top = obs["Can1/0"], obs["table_top/0"]
    request = coal.DistanceRequest()
    gap = coal.distance(can.geometry(), can.transform(), top.geometry(), top.transform(), request,
                        coal.DistanceResult())  # fmt: skip
    at = pin.SE3(pin.utils.rpyToMatrix(0, 0, TURN), np.zeros(3)) * _pose(can)
    quat = tuple(pin.Quaternion(at.rotation).coeffs())
    target = ObjectPose(position=tuple(at.translation - [0, 0, gap + 0.001]), quaternion=quat)
    result = pick_place(robot, scene, start, grasp, "Can1", target, scene_path=SCENE,
                        overrides={"time_budget": 30})  # fmt: skip
    assert result.success and result.certified
    assert list(result.legs) == ["approach", "carry", "lower", "retreat"]
    ee = _ee_heights(result, "lower")
    assert np.all(np.diff(ee[:, 2]) < 0) and 0.003 <= ee[0, 2] - ee[-1, 2] <= 0.0041
    assert np.linalg.norm(ee[-1, :2] - ee[0, :2]) < 1e-4  # straight down
    left = next(o for o in result.placed if o.name == "Can1/0")
    assert np.linalg.norm(np.asarray(left.position) - target.position) <= 1e-3 + 1e-9
    result.write(tmp_path)
    assert verify_path(tmp_path / "lower" / "path.json").ok
    import wosmanip.planning.pick_place as module

    with monkeypatch.context() as patch:  # a rise of 2 mm at most cannot clear 1 mm + 2 mm
        patch.setattr(module, "_PLACE_MAX_RISE", 0.002)
        with pytest.raises(InvalidInputError) as err:
            pick_place(robot, scene, start, grasp, "Can1", target, scene_path=SCENE,
                       overrides={"time_budget": 30})  # fmt: skip
    message = str(err.value)
    assert "\n" not in message and "the place puts 'Can1' into ['table_top/0']" in message


def test_a_place_whose_lowering_is_not_certified_stops_before_the_carry(shelf, monkeypatch):
    """A way down onto the place that the checks reject ends the sequence at the lower leg,
    with the checks' words, before a carry to its top is planned."""
    import dataclasses

    import wosmanip.planning.pick_place as module

    class Rejected:
        ok = False
        problems = ("in collision on segments [2] (clearance -0.003 m)",)

    real = module.lift_off

    def rejecting(robot, scene, q, name, **kw):
        lift = real(robot, scene, q, name, **kw)
        at_place = np.allclose(q, place)
        return dataclasses.replace(lift, reports=(Rejected(), Rejected())) if at_place else lift

    robot, scene, problem = shelf
    place = problem.goals[0] + np.r_[0.05, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    monkeypatch.setattr(module, "lift_off", rejecting)
    result = pick_place(robot, scene, problem.start, problem.goals[0], "Can6", place,
                        scene_path=SHELF, overrides={"time_budget": 30})  # fmt: skip
    assert not result.success and "carry" not in result.legs
    assert list(result.legs) == ["approach", "lift", "lower"]
    assert result.reason.startswith("lower: the leg onto ['shelf_bottom/0'] is not certified")
    assert "segments [2]" in result.reason

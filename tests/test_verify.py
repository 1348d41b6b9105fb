"""`wosmanip verify`: the independent dense re-check of a path."""

from __future__ import annotations

import json

import numpy as np
import pytest

from tests.helpers import path_doc
from wosmanip.cli import main
from wosmanip.errors import InvalidInputError
from wosmanip.robot.model import ROBOTS_DIR
from wosmanip.verify import verify_path


def _path_json(tmp_path, waypoints, robot="rr"):
    doc = path_doc(waypoints, {"robot": robot, "scene": str(ROBOTS_DIR / "rr_scene.yaml")})
    path = tmp_path / "path.json"
    path.write_text(json.dumps(doc))
    return path


def test_a_path_around_the_obstacle_verifies_free_with_its_clearance(tmp_path):
    """A path that stays clear is accepted and its minimum clearance is the exact one."""
    path = _path_json(tmp_path, [[0.2, 0.3], [0.3, 0.3]])
    report = verify_path(path)
    assert report.collision_free
    # At q = (0.3, 0.3), the end nearest the obstacle, compare with the closed form (both links).
    q1, q2 = 0.3, 0.3
    elbow = np.array([np.cos(q1), np.sin(q1)])
    tip = elbow + np.array([np.cos(q1 + q2), np.sin(q1 + q2)])
    obstacle = np.array([0.0, 1.3])

    def seg(a, b):
        t = np.clip(np.dot(obstacle - a, b - a) / np.dot(b - a, b - a), 0, 1)
        return np.linalg.norm(a + t * (b - a) - obstacle)

    exact = min(seg(np.zeros(2), elbow), seg(elbow, tip))
    assert report.min_clearance == pytest.approx(exact, abs=1e-9)


def test_a_segment_through_the_collision_curve_is_caught(tmp_path):
    """A segment crossing the collision curve is caught although no sample touches the point."""
    # (1.2, 0.2) -> (1.2, 1.2) sweeps link 2 across the point (0, 1.3) at q1 = 1.2.
    path = _path_json(tmp_path, [[1.0, 0.2], [1.2, 0.2], [1.2, 1.2]])
    report = verify_path(path, resolution=0.002)
    assert not report.collision_free
    assert report.collisions == (1,)
    assert report.pair == ("link2_0", "point")
    assert main(["verify", str(path)]) == 1
    assert main(["verify", str(path.parent)]) == 1  # the folder plan wrote names its path.json


def test_verify_rejects_a_path_for_another_robot(tmp_path):
    """Joint counts must match the robot named in the path."""
    path = _path_json(tmp_path, [[0.1, 0.2, 0.3], [0.2, 0.2, 0.3]])
    with pytest.raises(InvalidInputError, match="3 joints but robot 'rr' plans 2"):
        verify_path(path)


def test_verify_cli_errors_are_one_line_with_exit_2(tmp_path, capsys):
    """Missing and corrupt path.json give one line and exit code 2."""
    assert main(["verify", str(tmp_path / "missing.json")]) == 2
    (tmp_path / "bad.json").write_text("{not json")
    assert main(["verify", str(tmp_path / "bad.json")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and all(line.startswith("wosmanip: error:") for line in err)


def test_a_timed_out_plan_does_not_verify_and_the_report_names_it(tmp_path, capsys):
    """A plan that ran out of time promises no path to the goal: exit 1, status and reason."""
    out = tmp_path / "rr"
    code = main(["plan", "--robot", "rr", "--start", "0.785", "0.8", "--goal", "2.042", "0.2",
                 "--walks", "1e7", "--time-budget", "0.5", "--quiet", "--out", str(out)])  # fmt: skip
    assert code == 1
    capsys.readouterr()
    assert main(["verify", str(out / "path.json")]) == 1
    printed = capsys.readouterr().out
    assert "the plan did not reach its goal (status 'timeout': time budget 0.5 s spent" in printed


def test_a_waypoint_outside_the_joint_limits_is_named(tmp_path, capsys):
    """q2 = 9.0 is outside the RR arm's [0, π]: the report names the waypoint, joint and limits."""
    path = _path_json(tmp_path, [[0.2, 0.3], [0.2, 9.0], [0.3, 0.3]])
    assert main(["verify", str(path)]) == 1
    printed = capsys.readouterr().out
    assert (
        "1 waypoint(s) outside the joint limits, first 1: joint 'joint2' = 9.0000 not in "
        "[0.0000, 3.1416]"
    ) in printed


def test_a_nan_waypoint_is_named_as_nan(tmp_path, capsys):
    """A NaN (or a null in strict JSON) is not a configuration, and the message says NaN."""
    path = _path_json(tmp_path, [[0.2, 0.3], [0.3, 0.3]])
    path.write_text(path.read_text().replace("[0.3, 0.3]]", "[0.3, NaN]]", 1))
    assert main(["verify", str(path)]) == 2
    err = capsys.readouterr().err
    assert "waypoint 1 joint 'joint2' is NaN (or null): not a configuration" in err


def test_a_path_with_an_approximate_distance_claims_and_is_asked_no_certificate(tmp_path, capsys):
    """The paper's IK points prove nothing: the verdict rests on the dense check alone."""
    path = _path_json(tmp_path, [[0.2, 0.3], [0.3, 0.3]])
    doc = json.loads(path.read_text())
    doc["metadata"].update(distance="ik", lower_bound=False)
    doc["safe_radii"] = [0.01, 0.01]  # balls that do not cover the segment
    path.write_text(json.dumps(doc))
    report = verify_path(path)
    assert report.ok and report.certified is False and report.lower_bound is False
    assert main(["verify", str(path)]) == 0
    assert "certified: False (approximate distance, none claimed)" in capsys.readouterr().out
    doc["metadata"]["lower_bound"] = True  # the same balls under a proven bound: a problem
    path.write_text(json.dumps(doc))
    assert verify_path(path).problems == ("the stored safe radii do not certify every segment",)


def _certified_rr(tmp_path, waypoints, *, radii=None):
    """An RR path whose safe radii are the ones verify recomputes (or ``radii``)."""
    from wosmanip.planner.result import PlanResult
    from wosmanip.verify import _robot_and_scene, recomputed_radii

    path = _path_json(tmp_path, waypoints)
    doc = json.loads(path.read_text())
    doc["metadata"].update(distance="ik-conservative", lower_bound=True)
    path.write_text(json.dumps(doc))
    result = PlanResult.from_json(path)
    fresh, _ = recomputed_radii(result, *_robot_and_scene(result, path.parent))
    doc["safe_radii"] = (fresh if radii is None else np.broadcast_to(radii, fresh.shape)).tolist()
    path.write_text(json.dumps(doc))
    return path, fresh


def test_verify_recomputes_every_safe_radius_and_fails_a_stored_one_above_it(tmp_path, capsys):
    """Issue 21 item 4: stored radii of 5 rad used to print "certified: True" (the balls of the
    stored radii cover the path). verify recomputes them with the path's certified distance: a
    stored radius above the recomputed one fails the certificate, naming the waypoint, its
    segments and both radii."""
    path, fresh = _certified_rr(tmp_path, [[0.2, 0.3], [0.25, 0.3], [0.3, 0.3]])
    report = verify_path(path)
    assert report.ok and report.certified and report.uncertified_reason is None, report.problems
    assert main(["verify", str(path)]) == 0
    assert "certified: True" in capsys.readouterr().out

    path, fresh = _certified_rr(tmp_path, [[0.2, 0.3], [0.25, 0.3], [0.3, 0.3]], radii=5.0)
    report = verify_path(path)
    assert not report.ok and report.certified is False
    assert main(["verify", str(path)]) == 1
    out = capsys.readouterr().out
    assert "certified: False" in out and "certified: True" not in out
    (line,) = [x for x in out.splitlines() if "the certificate fails" in x]
    assert (f"3 stored safe radii exceed the recomputed ones (the 'ik-conservative' distance and "
            f"the exact clearance), first at waypoint 0 (segment 0): stored 5 rad > recomputed "
            f"{fresh[0]:.6g} rad") in line  # fmt: skip


def test_a_colliding_path_with_inflated_radii_is_not_certified(tmp_path, capsys):
    """The issue's case: "FAILED: IN COLLISION ... certified: True" with radii of 5."""
    path = _path_json(tmp_path, [[1.0, 0.2], [1.2, 0.2], [1.2, 1.2]])
    doc = json.loads(path.read_text())
    doc["safe_radii"] = [5.0, 5.0, 5.0]
    doc["metadata"].update(distance="ik-conservative", lower_bound=True)
    path.write_text(json.dumps(doc))
    assert main(["verify", str(path)]) == 1
    out = capsys.readouterr().out
    assert "IN COLLISION" in out and "certified: False" in out and "certified: True" not in out
    assert "the certificate fails" in out


def test_a_result_of_zero_segments_is_never_certified(tmp_path):
    """Issue 21 item 4: an empty or failed result (one waypoint) printed "certified: True"."""
    from wosmanip.planner.result import PlanResult

    doc = path_doc([[0.2, 0.3]], {"robot": "rr", "scene": str(ROBOTS_DIR / "rr_scene.yaml")})
    for status in ("reached", "timeout", "stalled", "interrupted"):
        result = PlanResult.from_dict({**doc, "status": status})
        assert result.certified is False
        assert "0 segments" in result.uncertified_reason
        assert result.to_dict()["certified"] is False
    path = tmp_path / "path.json"
    path.write_text(json.dumps(doc))
    report = verify_path(path)
    assert not report.ok and report.certified is False and "0 segments" in report.uncertified_reason


def test_a_timed_out_plan_of_zero_segments_prints_certified_false(tmp_path, capsys):
    """`wosmanip plan` out of time before its first step: 0 segments, "certified: False" and why."""
    out = tmp_path / "rr"
    code = main(["plan", "--robot", "rr", "--start", "0.785", "0.8", "--goal", "2.042", "0.2",
                 "--walks", "1e7", "--time-budget", "0.5", "--quiet", "--out", str(out)])  # fmt: skip
    printed = capsys.readouterr().out
    assert code == 1
    assert "over 0 segments (certified: False, the path has no segment (0 segments)" in printed
    assert json.loads((out / "path.json").read_text())["certified"] is False


@pytest.mark.slow
def test_radii_from_the_guide_cover_verify_and_fail_without_it():
    """The guided planner certifies on its finer guide cover (``guide_spheres``): verify
    rebuilds that cover from the stored settings, and the same path read as planned on the
    walks' cover alone fails (some stored radii are above what that cover and Coal give)."""
    import copy
    import dataclasses

    from wosmanip.planning import RobotProblem, plan_robot, settings_for
    from wosmanip.robot import load_robot
    from wosmanip.scene import load_motion_request, load_scene

    robot = load_robot("panda")
    folder = ROBOTS_DIR / "mbm" / "panda" / "bookshelf_tall"
    request = load_motion_request(folder / "request0009.yaml")
    start, goals = request.to_vectors(robot.planning_joints, ignore=robot.locked)
    problem = RobotProblem(robot=robot, scene=load_scene(folder / "scene0009.yaml"),
                           scene_path=folder / "scene0009.yaml", start=start, goals=goals)  # fmt: skip
    s = settings_for(robot, {"time_budget": 60.0}, seed=9)
    result = plan_robot(problem, walk=s.walk, planner=s.planner, goal_model="ball", goal_radius=0.1)
    assert result.settings["planner"]["guide_spheres"] == 256
    assert verify_path(result).ok
    coarse = copy.deepcopy(result.settings)
    coarse["planner"]["guide_spheres"] = 0
    report = verify_path(dataclasses.replace(result, settings=coarse))
    assert not report.ok
    assert "stored safe radii exceed the recomputed ones" in report.problems[0]

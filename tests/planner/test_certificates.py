"""A certificate is a proof or it is not claimed: backends declare lower bounds, goals are sane."""

from __future__ import annotations

import json

import numpy as np
import pytest

import wosmanip as wm
from tests.helpers import path_doc
from wosmanip.cli import main
from wosmanip.domains import IKPointsDomain
from wosmanip.errors import InvalidInputError
from wosmanip.planner import PlannerSettings, PlanResult, plan
from wosmanip.planning import (
    DISTANCES,
    RobotProblem,
    check_goal_radius,
    default_distance,
    make_domain,
    plan_robot,
)
from wosmanip.robot import load_robot
from wosmanip.robot.model import ROBOTS_DIR
from wosmanip.scene import load_scene

START = np.array([0.785, 0.8])
GOAL = np.array([2.042, 0.2])
SCENE = ROBOTS_DIR / "rr_scene.yaml"
#: The issue's straight-line case: a goal ball that holds the start, planned with the paper's
#: approximate IK distance, claimed "certified: True" while `wosmanip verify` found a collision.
STRAIGHT = ["plan", "--robot", "rr", "--start", "0.785", "0.8", "--goal", "2.042", "0.2",
            "--goal-model", "ball", "--goal-radius", "50", "--walks", "20000", "--threads", "1",
            "--quiet"]  # fmt: skip


def test_the_straight_line_case_is_refused_in_one_line_and_writes_nothing(tmp_path, capsys):
    """A goal ball of 50 rad holds the start: refused (exit 2) instead of a false certificate."""
    out = tmp_path / "straight"
    code = main([*STRAIGHT, "--out", str(out)])
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert err.startswith("wosmanip: error: --goal-radius 50 rad holds the start")
    assert "\n" not in err
    assert not out.exists()


def test_goal_balls_that_hold_the_start_or_outgrow_the_joint_box_are_refused():
    """Both are named with the bound they break; a ball inside both limits is accepted."""
    lo, hi = np.array([0.0, 0.0]), np.array([10.0, 1.0])
    start, goals = np.array([1.0, 0.5]), np.array([[5.0, 0.5]])
    with pytest.raises(InvalidInputError, match="holds the start"):
        check_goal_radius(4.0, start, goals, lo, hi)
    with pytest.raises(InvalidInputError, match=r"wider than the joint box .* 1 rad"):
        check_goal_radius(0.6, start, goals, lo, hi)
    check_goal_radius(0.5, start, goals, lo, hi)


def _dense_collision_set(robot, scene, spacing: float = 5e-4) -> np.ndarray:
    """Configurations in the joint box where link 2 touches the point obstacle, found without
    the IK-points code: on grid lines in q1 and in q2 ``spacing`` apart, the side of the link
    the point lies on changes sign; bisection finds the root, kept when the point's foot lies
    on the link. Forward kinematics from Pinocchio (link lengths, checked at the roots)."""
    p = np.asarray(scene.obstacles[0].position[:2], float)
    q0 = np.zeros(2)
    elbow0 = robot.joint_positions(q0)[1][:2]
    l1 = float(np.linalg.norm(elbow0))
    l2 = float(np.linalg.norm(robot.frame_positions(q0, "tip")[:2] - elbow0))
    lo, hi = robot.lower, robot.upper

    def side(q1, q2):  # (cross, foot) of p against link 2, arrays of any shape
        ex, ey = l1 * np.cos(q1), l1 * np.sin(q1)
        ux, uy = np.cos(q1 + q2), np.sin(q1 + q2)
        dx, dy = p[0] - ex, p[1] - ey
        return ux * dy - uy * dx, ux * dx + uy * dy

    roots = []
    for axis in (0, 1):  # lines along q1 (q2 fixed), then along q2 (q1 fixed)
        fixed = np.arange(lo[1 - axis], hi[1 - axis], spacing)
        moving = np.linspace(lo[axis], hi[axis], 801)
        a, b = np.meshgrid(moving, fixed)  # a moves along the line, b is the line
        q1, q2 = (a, b) if axis == 0 else (b, a)
        s = side(q1, q2)[0]
        i, j = np.nonzero(np.sign(s[:, :-1]) != np.sign(s[:, 1:]))
        left, right, line = moving[j], moving[j + 1], fixed[i]
        for _ in range(60):
            mid = 0.5 * (left + right)
            sm = side(*((mid, line) if axis == 0 else (line, mid)))[0]
            sl = side(*((left, line) if axis == 0 else (line, left)))[0]
            same = np.sign(sm) == np.sign(sl)
            left, right = np.where(same, mid, left), np.where(same, right, mid)
        q = np.stack([left, line] if axis == 0 else [line, left], axis=1)
        foot = side(q[:, 0], q[:, 1])[1]
        roots.append(q[(foot >= 0.0) & (foot <= l2)])
    coll = np.vstack(roots)
    # An independent check of the geometry: Pinocchio's link 2 passes through p at the roots.
    for q in coll[:: max(len(coll) // 20, 1)]:
        elbow, tip = robot.joint_positions(q)[1][:2], robot.frame_positions(q, "tip")[:2]
        u = (tip - elbow) / np.linalg.norm(tip - elbow)
        assert abs(u[0] * (p - elbow)[1] - u[1] * (p - elbow)[0]) < 1e-9
    return coll


def test_conservative_ik_points_are_a_lower_bound_against_a_dense_ground_truth():
    """Every colliding configuration found densely (about 10^4, 5e-4 rad apart) lies at least
    the conservative radius away from each sample, near the curve and far from it; the paper's
    IK points overestimate by up to half their spacing, so they fail the same check."""
    from scipy.spatial import cKDTree

    robot, scene = load_robot("rr"), load_scene(SCENE)
    coll = _dense_collision_set(robot, scene)
    assert len(coll) > 5000
    rng = np.random.default_rng(11)
    near = coll[rng.integers(len(coll), size=3000)] + rng.normal(scale=0.004, size=(3000, 2))
    far = rng.uniform(robot.lower, robot.upper, size=(2000, 2))
    samples = np.clip(np.vstack([near, far]), robot.lower, robot.upper)
    true_upper = cKDTree(coll).query(samples)[0]  # >= the true distance to collision
    cons = make_domain(robot, scene, "ik-conservative").clearance(samples)
    paper = make_domain(robot, scene, "ik").clearance(samples)
    assert np.all(cons <= true_upper), np.max(cons - true_upper)
    assert np.max(true_upper - cons) < 0.015  # and still a useful bound (margin ~0.0055 rad)
    assert np.max(paper - true_upper) > 1e-3  # the approximate one is not a bound


def test_every_backend_declares_whether_it_is_a_lower_bound():
    """The registry flag and the domain's own flag agree; only the paper's IK points are
    approximate."""
    assert {k: v.lower_bound for k, v in DISTANCES.items()} == {
        "ik": False,
        "ik-conservative": True,
        "lipschitz": True,
        "spheres": True,
    }
    robot, scene = load_robot("rr"), load_scene(SCENE)
    for name in ("ik", "ik-conservative", "lipschitz"):
        assert make_domain(robot, scene, name).lower_bound is DISTANCES[name].lower_bound


def test_the_registry_builds_each_backend_and_says_which_apply():
    """make_domain and default_distance read DISTANCES; a backend that does not apply names
    what it needs and the backends that do."""
    rr, rr_scene = load_robot("rr"), load_scene(SCENE)
    assert all(DISTANCES[k].applies(rr, rr_scene) for k in DISTANCES)
    assert default_distance(rr, rr_scene) == "ik-conservative"
    table = load_scene(ROBOTS_DIR / "scenes" / "table.yaml")
    panda = load_robot("panda")
    assert [k for k in DISTANCES if DISTANCES[k].applies(panda, table)] == ["lipschitz", "spheres"]
    assert default_distance(panda, table) == "spheres"
    with pytest.raises(InvalidInputError, match=r"distance 'ik' needs a planar 2-joint arm.*"
                       r"use one of \['lipschitz', 'spheres'\]"):  # fmt: skip
        make_domain(panda, table, "ik")
    with pytest.raises(InvalidInputError, match=r"unknown distance 'exact'; choose one of"):
        make_domain(rr, rr_scene, "exact")


def test_a_path_planned_with_the_approximate_ik_distance_is_not_certified():
    """The same balls certify the path only when the radii are proven lower bounds."""
    walk = wm.WalkSettings(n_walks=2000, eps=0.02, seed=0)
    box = load_robot("rr").joint_box()
    settings = PlannerSettings(step_max=0.1, max_steps=3)
    approx = plan(IKPointsDomain(), START, wm.PointSource(GOAL), walk=walk, planner=settings,
                  box=box)  # fmt: skip
    proven = plan(IKPointsDomain(conservative=True), START, wm.PointSource(GOAL), walk=walk,
                  planner=settings, box=box)  # fmt: skip
    assert approx.balls_cover and not approx.lower_bound and not approx.certified
    assert proven.balls_cover and proven.lower_bound and proven.certified
    assert approx.metadata["lower_bound"] is False and proven.metadata["lower_bound"] is True
    assert json.loads(json.dumps(approx.to_dict()))["certified"] is False


def test_an_old_ik_path_without_the_flag_is_not_certified():
    """path.json files written before the flag existed: "ik" was never a proof."""
    doc = PlanResult.from_dict(_doc({"distance": "ik"}))
    assert doc.balls_cover and not doc.certified
    assert PlanResult.from_dict(_doc({"distance": "lipschitz"})).certified


def test_plan_robot_records_the_backend_and_its_flag(tmp_path):
    """The RR arm's default backend is the conservative IK points, by name or by URDF path."""
    scene = load_scene(SCENE)
    by_name, by_path = load_robot("rr"), load_robot(ROBOTS_DIR / "rr.urdf")
    assert by_path.name == "rr" and by_path.ee_frame == by_name.ee_frame == "tip"
    assert default_distance(by_name, scene) == default_distance(by_path, scene)
    assert default_distance(by_path, scene) == "ik-conservative"
    problem = RobotProblem(robot=by_path, scene=scene, scene_path=SCENE, start=START,
                           goals=GOAL[None])  # fmt: skip
    result = plan_robot(
        problem,
        walk=wm.WalkSettings(n_walks=2000, eps=0.02, seed=0),
        planner=PlannerSettings(step_max=0.1, max_steps=2),
    )
    assert result.metadata["distance"] == "ik-conservative"
    assert result.metadata["lower_bound"] is True and result.certified


def test_the_cli_says_approximate_distance_not_certified(tmp_path, capsys):
    """`--distance ik` plans (the reproduction) but the summary says it proves nothing."""
    code = main(["plan", "--robot", "rr", "--start", "0.785", "0.8", "--goal", "2.042", "0.2",
                 "--distance", "ik", "--walks", "2000", "--max-steps", "2", "--quiet", "--out",
                 str(tmp_path / "ik")])  # fmt: skip
    printed = capsys.readouterr().out
    assert code == 1  # max_steps
    assert "approximate distance 'ik', not certified" in printed
    data = json.loads((tmp_path / "ik" / "path.json").read_text())
    assert data["certified"] is False and data["metadata"]["lower_bound"] is False


def _doc(metadata: dict) -> dict:
    return path_doc([START, START + 0.05], metadata)

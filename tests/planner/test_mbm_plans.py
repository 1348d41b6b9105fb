"""Real pick-and-place problems (MotionBenchMaker, the shipped development subset): validity is
decided by exact Coal, near-contact and on-limit configurations are accepted, and the default
7-DoF planner returns paths that the independent verifier passes."""

from __future__ import annotations

import coal
import numpy as np
import pytest

from wosmanip.domains.spheres import SphereCoverDomain
from wosmanip.errors import InvalidInputError
from wosmanip.planner import PlannerSettings, PlanStatus
from wosmanip.planning import (
    COLLISION_TOLERANCE,
    RobotProblem,
    check_free,
    default_settings,
    plan_robot,
    robot_in_scene,
)
from wosmanip.robot import ROBOTS_DIR, load_robot
from wosmanip.scene import load_motion_request, load_scene
from wosmanip.verify import verify_path
from wosmanip.walk import WalkSettings

MBM = ROBOTS_DIR / "mbm" / "panda"


def _problem(panda, scene_file):
    scene = load_scene(scene_file)
    request = load_motion_request(scene_file.with_name(scene_file.name.replace("scene", "request")))
    start, goals = request.to_vectors(panda.planning_joints, ignore=panda.locked)
    robot = robot_in_scene(panda, scene)
    return RobotProblem(robot=robot, scene=scene, scene_path=scene_file, start=start, goals=goals)


def _brute_force_distance(robot, scene, q) -> float:
    """Every robot-obstacle pair and every allowed self pair, with plain Coal calls."""
    gdata = robot.geometry_data(q)
    objs = robot.collision_model.geometryObjects
    req = coal.DistanceRequest()
    req.enable_signed_distance = True
    res = coal.DistanceResult()

    def tf(i):
        return coal.Transform3s(gdata.oMg[i].rotation, gdata.oMg[i].translation)

    best = np.inf
    for i, g in enumerate(objs):
        for obs, obs_tf in scene.geometries():
            res.clear()
            best = min(best, coal.distance(g.geometry, tf(i), obs, obs_tf, req, res))
    for p in robot.collision_model.collisionPairs:
        a, b = int(p.first), int(p.second)
        res.clear()
        best = min(best, coal.distance(objs[a].geometry, tf(a), objs[b].geometry, tf(b), req, res))
    return best


@pytest.mark.slow
def test_validity_is_exact_coal_in_the_closed_limits_for_every_shared_problem():
    """A problem is refused iff brute-force Coal finds contact or a value lies outside the closed
    limits; near-contact goals (the compiled cover reads <= 0) and values on a limit are valid."""
    panda = load_robot("panda")
    covers = None
    n_valid = near_contact = on_limit = 0
    for scene_file in sorted(MBM.glob("*/scene*.yaml")):
        problem = _problem(panda, scene_file)
        robot = problem.robot
        qs = [problem.start, problem.goals[0]]
        expected = all(
            robot.within_limits(q)
            and _brute_force_distance(robot, problem.scene, q) > COLLISION_TOLERANCE
            for q in qs
        )
        try:
            check_free(problem)
            accepted = True
        except InvalidInputError:
            accepted = False
        assert accepted == expected, scene_file
        if accepted:
            n_valid += 1
            dom = SphereCoverDomain(robot, problem.scene, covers=covers)
            covers = dom.covers
            near_contact += int(dom.clearance(problem.goals)[0] <= 1e-3)
            on_limit += int(
                np.any(
                    np.isclose(qs, robot.lower, atol=1e-4) | np.isclose(qs, robot.upper, atol=1e-4)
                )
            )
    assert n_valid > 0 and near_contact > 0 and on_limit > 0


@pytest.mark.slow
@pytest.mark.parametrize("name", ["bookshelf_small/scene0009", "table_under_pick/scene0008"])
def test_default_7dof_planner_solves_shared_problems_and_verify_passes(name):
    """With the robot's defaults (no tuning flag) a shelf grasp whose goal the cover reads in
    collision, and a start under a table on a joint limit, are planned; the independent
    verifier passes (limits, dense exact check, certificate, goal)."""
    panda = load_robot("panda")
    problem = _problem(panda, MBM / f"{name}.yaml")
    d = default_settings(panda)
    walk = WalkSettings(n_walks=d["n_walks"], eps=d["eps"], screening=d["screening"],
                        importance=True, seed=0)  # fmt: skip
    planner = PlannerSettings(strategy=d["strategy"], step_max=d["step_max"],
                              step_fraction=d["step_fraction"], time_budget=d["time_budget"])  # fmt: skip
    result = plan_robot(problem, goal_model="ball", walk=walk, planner=planner)
    assert result.status == PlanStatus.REACHED, result.reason
    assert result.certified
    report = verify_path(result, resolution=0.01)
    assert report.ok, report.problems
    assert report.min_clearance > 0


@pytest.mark.slow
def test_escape_stops_at_the_first_chain_out_and_the_plan_stays_certified():
    """``escape_first_open``: a shelf grasp's escape chains are grown in order until one
    reaches open space; the chains after it (each up to ``escape_steps`` exact queries) are
    not grown, and the plan is still reached, certified and verified."""
    panda = load_robot("panda")
    problem = _problem(panda, MBM / "bookshelf_small/scene0001.yaml")
    d = default_settings(panda)
    walk = WalkSettings(n_walks=d["n_walks"], eps=d["eps"], screening=d["screening"],
                        importance=True, seed=1)  # fmt: skip
    results = {}
    for first_open in (True, False):
        planner = PlannerSettings(strategy=d["strategy"], step_max=d["step_max"],
                                  step_fraction=d["step_fraction"], time_budget=60.0,
                                  escape_first_open=first_open)  # fmt: skip
        results[first_open] = plan_robot(problem, goal_model="ball", walk=walk, planner=planner)
    for result in results.values():
        assert result.status == PlanStatus.REACHED, result.reason
        assert result.certified
        assert verify_path(result, resolution=0.01).ok
    fewer, every = (results[k].metadata for k in (True, False))
    # the goal side: the retreat chain opens, so the chain toward the start is not grown
    assert fewer["stats"]["escape_chains"][1] < every["stats"]["escape_chains"][1]
    assert fewer["exact_queries"] < every["exact_queries"]


def test_two_ball_escape_steps_are_certified_and_need_fewer_queries():
    """``step_radii``: the retreat chain out of a shelf grasp tries steps of 1.9 safe radii and
    keeps those that the balls of both ends certify. Every edge of the chain holds
    |q_{k+1} - q_k| < r_k + r_{k+1} with radii that the exact distance recomputes (never
    above them), some edges leave their start ball (the long steps are taken), the chain opens,
    and it costs fewer exact queries than the chain of one-ball steps."""
    from wosmanip.planner.escape import escape_chain
    from wosmanip.planning import make_domain
    from wosmanip.planning.strategies import _retreat_guide

    panda = load_robot("panda")
    problem = _problem(panda, MBM / "bookshelf_small/scene0001.yaml")
    exact = check_free(problem)
    robot, q = problem.robot, problem.goals[0]
    domain = make_domain(robot, problem.scene, "spheres")
    r0 = max(float(domain.clearance(q[None])[0]), exact.clearance(q))
    chains = {}
    for step_radii in (0.0, 1.9):
        chains[step_radii] = escape_chain(exact, domain.clearance, q, robot.lower, robot.upper,
                                          radius0=r0, guide=_retreat_guide(robot),
                                          open_radius=0.1, max_steps=400,
                                          step_radii=step_radii)  # fmt: skip
    one, two = chains[0.0], chains[1.9]
    assert one.reason == two.reason == "open"
    gaps = np.linalg.norm(np.diff(two.nodes, axis=0), axis=1)
    assert np.all(gaps < two.radii[:-1] + two.radii[1:])
    assert np.sum(gaps >= two.radii[:-1]) >= len(gaps) // 2
    fresh = np.maximum(domain.clearance(two.nodes), [exact.clearance(x) for x in two.nodes])
    assert np.all(two.radii <= fresh + 1e-12)
    assert all(robot.within_limits(x) for x in two.nodes)
    assert two.exact_queries < one.exact_queries


def test_escape_pair_gradients_match_finite_differences_of_the_witness_points():
    """The escape's ∂d/∂q of each witnessed pair (obstacle and self pairs) is n·(∂p/∂q - ∂p'/∂q)
    with p, p' the closest points carried rigidly by their links: it equals that expression
    with ∂p/∂q from central differences of the points' world positions (h = 1e-6 rad) near a
    shelf grasp and at random configurations. Points move smoothly, so the difference is exact to O(h²) and
    rounding (1e-8 here); a sign, frame or column error is off by O(0.1)."""
    import pinocchio as pin

    from wosmanip.planner.escape import _pair_gradients
    from wosmanip.robot import ExactDistance

    panda = load_robot("panda")
    problem = _problem(panda, MBM / "bookshelf_small/scene0001.yaml")
    robot = problem.robot
    exact = ExactDistance(robot, problem.scene)
    objs = robot.collision_model.geometryObjects

    def carried(q, g, local):
        """World position at q of the point with coordinates ``local`` in geometry g's frame."""
        if int(objs[g].parentJoint) == 0:
            return local  # world-fixed geometry: placements in the world are the identity here
        return robot.geometry_data(q).oMg[g].act(local)

    rng = np.random.default_rng(3)
    data = robot.model.createData()
    checked = {"self": 0, "obstacle": 0}
    h = 1e-6
    near = problem.goals[0] + rng.normal(0.0, 0.05, size=(4, robot.dim))
    for q in np.vstack([near, rng.uniform(robot.lower, robot.upper, size=(4, robot.dim))]):
        witnesses = exact.witnesses(q, 0.3)  # a wide band: self pairs too
        pin.computeJointJacobians(robot.model, data, robot.configuration(q))
        grads = _pair_gradients(robot, data, witnesses)
        gdata = robot.geometry_data(q)
        for w, g in zip(witnesses, grads, strict=True):
            n = (w.point_first - w.point_second) / np.linalg.norm(w.point_first - w.point_second)
            local1 = gdata.oMg[w.first].actInv(w.point_first)
            fd = np.zeros(robot.dim)
            for i, e in enumerate(np.eye(robot.dim)):
                dp = carried(q + h * e, w.first, local1) - carried(q - h * e, w.first, local1)
                if w.self_pair:
                    local2 = gdata.oMg[w.second].actInv(w.point_second)
                    dp = dp - (carried(q + h * e, w.second, local2)
                               - carried(q - h * e, w.second, local2))  # fmt: skip
                fd[i] = n @ dp / (2 * h)
            assert np.allclose(g, fd, atol=1e-6), (w, g, fd)
            checked["self" if w.self_pair else "obstacle"] += 1
    assert checked["obstacle"] >= 5 and checked["self"] >= 1, checked

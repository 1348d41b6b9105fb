"""``Planner(robot, scene)``: built once, it plans as ``plan_robot`` does, bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

from wosmanip import Planner
from wosmanip.errors import InvalidInputError
from wosmanip.planner import PlannerSettings, PlanStatus
from wosmanip.planning import RobotProblem, default_settings, plan_robot
from wosmanip.robot import ROBOTS_DIR, load_robot
from wosmanip.scene import load_motion_request, load_scene
from wosmanip.walk import WalkSettings

SCENE = ROBOTS_DIR / "mbm" / "panda" / "bookshelf_tall" / "scene0004.yaml"


@pytest.fixture(scope="module")
def setup():
    panda = load_robot("panda")
    scene = load_scene(SCENE)
    request = load_motion_request(SCENE.with_name("request0004.yaml"))
    start, goals = request.to_vectors(panda.planning_joints, ignore=panda.locked)
    return panda, scene, start, goals[0]


def _plan_robot(panda, scene, start, goal, seed):
    """What ``wosmanip bench mbm`` runs: plan_robot with the robot's defaults."""
    d = default_settings(panda)
    walk = WalkSettings(n_walks=d["n_walks"], eps=d["eps"], screening=d["screening"], seed=seed,
                        importance=True)  # fmt: skip
    planner = PlannerSettings(strategy=d["strategy"], step_max=d["step_max"],
                              step_fraction=d["step_fraction"], time_budget=60.0)  # fmt: skip
    problem = RobotProblem(robot=panda, scene=scene, scene_path=SCENE, start=start, goals=goal)
    return plan_robot(problem, goal_model=d["goal_model"], goal_radius=d["goal_radius"],
                      walk=walk, planner=planner)  # fmt: skip


def test_a_prepared_planner_plans_as_plan_robot_bit_for_bit(setup):
    """Two plans in a row (the second after the first has used the domain and the exact
    distance: start -> goal, then back), and ``plan_many`` over both: the waypoints and safe
    radii equal those of fresh ``plan_robot`` calls, and every plan is reached and certified."""
    panda, scene, start, goal = setup
    planner = Planner(panda, scene, scene_path=SCENE, seed=4)
    queries = [(start, goal), (goal, start)]
    got = [planner.plan(s, g) for s, g in queries]
    many = planner.plan_many(queries)
    for (s, g), a, b in zip(queries, got, many, strict=True):
        want = _plan_robot(panda, scene, s, g, seed=4)
        assert want.status == PlanStatus.REACHED and want.certified
        for result in (a, b):
            np.testing.assert_array_equal(result.waypoints, want.waypoints)
            np.testing.assert_array_equal(result.safe_radii, want.safe_radii)
            assert result.metadata["scene"] == want.metadata["scene"]
    other = planner.plan(start, goal, seed=5)
    assert not np.array_equal(other.waypoints, got[0].waypoints)  # the seed is the plan's


def test_bad_queries_are_refused_in_one_line_naming_the_query(setup):
    panda, scene, start, goal = setup
    planner = Planner(panda, scene, planner=PlannerSettings(strategy="guided", time_budget=5.0))
    with pytest.raises(InvalidInputError, match="start has 6 joint values"):
        planner.plan(start[:6], goal)
    far = goal.copy()
    far[0] = 10.0
    with pytest.raises(InvalidInputError, match=r"query 1: goal joint 'panda_joint1' = 10\.0+ is "
                       "outside its limits"):  # fmt: skip
        planner.plan_many([(start, goal), (start, far)][:2], seeds=[0, 1])
    with pytest.raises(InvalidInputError, match="one entry per query"):
        planner.plan_many([(start, goal)], seeds=[0, 1])
    with pytest.raises(InvalidInputError, match="scene must be a wosmanip Scene"):
        Planner(panda, "scene.yaml")

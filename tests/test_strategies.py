"""The strategy registry (``wosmanip.planning.STRATEGIES``): ``plan_robot`` runs the entry the
settings name, and nothing else decides what runs (issue 23)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from wosmanip import planning
from wosmanip.domains import BallDomain
from wosmanip.errors import InvalidInputError
from wosmanip.goals import GoalBall
from wosmanip.planner import PlannerSettings, plan
from wosmanip.planner.settings import STRATEGIES as PLANNER_STRATEGIES
from wosmanip.planning import STRATEGIES, RobotProblem, plan_robot, settings_for
from wosmanip.robot import ROBOTS_DIR, load_robot
from wosmanip.scene import load_motion_request, load_scene

SCENE = ROBOTS_DIR / "mbm" / "panda" / "box" / "scene0002.yaml"


def test_the_registry_holds_exactly_the_strategies_the_settings_accept():
    assert tuple(STRATEGIES) == PLANNER_STRATEGIES
    # The guided strategy takes the goal models that declare guiding, the ascent every one.
    assert [m for m in planning.GOAL_MODELS if STRATEGIES["guided"].accepts(m)] == ["ball"]
    assert all(STRATEGIES["ascent"].accepts(m) for m in planning.GOAL_MODELS)
    with pytest.raises(InvalidInputError, match="unknown strategy 'tree'"):
        planning.strategy_of("tree")


def test_the_plain_ascent_refuses_the_guided_settings():
    """It used to run the plain ascent whatever ``strategy`` said."""
    domain = BallDomain(np.zeros(3), 1.0)
    with pytest.raises(InvalidInputError, match="call plan_guided for the guided strategy"):
        plan(domain, np.zeros(3), GoalBall(np.array([0.5, 0, 0]), 0.1),
             planner=PlannerSettings(strategy="guided"))  # fmt: skip


def test_plan_robot_runs_the_entry_the_settings_name(monkeypatch):
    panda = load_robot("panda")
    request = load_motion_request(SCENE.with_name("request0002.yaml"))
    problem = RobotProblem.from_request(request, panda, load_scene(SCENE), scene_path=SCENE)
    seen = {}

    def prepare(context, settings):
        seen["context"], seen["prepared_with"] = context, settings

        def run(goals, settings):
            seen["goals"] = goals
            return "planned"

        return run

    entry = dataclasses.replace(STRATEGIES["guided"], prepare=prepare)
    monkeypatch.setitem(STRATEGIES, "guided", entry)
    s = settings_for(panda, {"time_budget": 5.0})
    out = plan_robot(problem, goal_model=s.goal_model, goal_radius=s.goal_radius, walk=s.walk,
                     planner=s.planner)  # fmt: skip
    assert out == "planned"
    context = seen["context"]
    assert seen["prepared_with"] is s.planner and seen["goals"] is context.problem.goals
    # The goal model is built once, for the problem's goals, and handed over.
    assert (
        isinstance(context.goal, GoalBall)
        and context.goal_of(seen["goals"], "guided") is context.goal
    )
    assert context.metadata["strategy"] == "guided" and context.exact is not None
    with pytest.raises(InvalidInputError, match="goal model 'source' needs one of \\['ascent'\\]"):
        plan_robot(problem, goal_model="source", walk=s.walk, planner=s.planner)


def test_a_new_goal_model_is_one_registry_entry(monkeypatch, tmp_path):
    """The settings, the strategies and the CLI ask the entry, not the name: a model that
    declares a radius, importance sampling and guiding is planned to by both strategies."""
    from wosmanip.cli import main
    from wosmanip.planning import GOAL_MODELS, GoalModelEntry

    def wide_ball(goals, radius, start, robot, strategy):
        return GoalBall(goals, 2.0 * radius)

    monkeypatch.setitem(GOAL_MODELS, "wide_ball", GoalModelEntry(
        description="a goal ball twice goal_radius", build=wide_ball, radius=True,
        importance=True, guiding=True))  # fmt: skip
    rr = load_robot("rr")
    s = settings_for(rr, {"goal_model": "wide_ball", "goal_radius": 0.1, "n_walks": 4000,
                          "strategy": "ascent", "max_steps": 60})  # fmt: skip
    assert s.walk.importance  # the entry's default; the RR arm (n = 2) plans without it below
    assert settings_for(load_robot("panda"), {"goal_model": "wide_ball"}).walk.importance
    rr_scene = ROBOTS_DIR / "rr_scene.yaml"
    problem = RobotProblem(robot=rr, scene=load_scene(rr_scene), scene_path=rr_scene,
                           start=np.array([0.785, 0.8]), goals=np.array([[2.042, 0.2]]))  # fmt: skip
    walk = dataclasses.replace(s.walk, importance=False)
    result = plan_robot(problem, goal_model="wide_ball", goal_radius=0.1, walk=walk,
                        planner=s.planner)  # fmt: skip
    assert result.metadata["goal_model"] == "wide_ball" and str(result.status) == "reached"
    assert result.settings["goal_radius"] == 0.2  # the entry's builder made the model
    assert STRATEGIES["guided"].accepts("wide_ball")
    out = tmp_path / "cli"
    code = main(["plan", "--robot", "rr", "--start", "0.785", "0.8", "--goal", "2.042", "0.2",
                 "--goal-model", "wide_ball", "--goal-radius", "0.1", "--walks", "4000",
                 "--max-steps", "60", "--no-importance", "--quiet", "--out", str(out)])  # fmt: skip
    assert code == 0

"""``settings_for(robot, overrides)``: the one place a plan's settings come from (issue 23)."""

from __future__ import annotations

import dataclasses
import types

import pytest

from wosmanip import Planner
from wosmanip import planning as planning_module
from wosmanip.bench import mbm
from wosmanip.errors import InvalidInputError
from wosmanip.planner import PlannerSettings, TreeSettings
from wosmanip.planning import ARM_DEFAULTS, PAPER_DEFAULTS, settings_for
from wosmanip.robot import ROBOTS_DIR, load_robot
from wosmanip.scene import load_scene
from wosmanip.walk import WalkSettings

SCENE = ROBOTS_DIR / "mbm" / "panda" / "box" / "scene0001.yaml"


@pytest.fixture(scope="module")
def panda():
    return load_robot("panda")


def test_the_defaults_are_the_robots_table(panda):
    s = settings_for(panda, seed=4)
    d = ARM_DEFAULTS
    assert s.walk == WalkSettings(n_walks=d["n_walks"], eps=d["eps"], screening=d["screening"],
                                  seed=4, importance=True)  # fmt: skip
    assert s.planner == PlannerSettings(strategy=d["strategy"], step_max=d["step_max"],
                                        step_fraction=d["step_fraction"],
                                        time_budget=d["time_budget"])  # fmt: skip
    assert (s.goal_model, s.goal_radius) == (d["goal_model"], d["goal_radius"])
    rr = settings_for(load_robot("rr"))
    assert rr.walk.n_walks == PAPER_DEFAULTS["n_walks"] and rr.planner.strategy == "ascent"
    assert rr.goal_model == "source" and not rr.walk.importance


def test_overrides_reach_the_walks_the_planner_and_the_tree(panda):
    s = settings_for(panda, {"n_walks": 8, "eps": None, "lookahead": 0.3, "tree.max_nodes": 999,
                             "goal_model": "source", "time_budget": 5.0})  # fmt: skip
    assert s.walk.n_walks == 8 and s.walk.eps == ARM_DEFAULTS["eps"]  # None keeps the default
    assert s.planner.lookahead == 0.3 and s.planner.time_budget == 5.0
    assert s.planner.tree == dataclasses.replace(TreeSettings(), max_nodes=999)
    assert s.goal_model == "source" and not s.walk.importance  # importance follows the model
    assert settings_for(panda, {"goal_model": "source", "importance": True}).walk.importance


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        ({"n_walk": 8}, "unknown setting(s) ['n_walk']"),
        ({"tree.max_node": 8}, "unknown setting(s) ['tree.max_node']"),
        ({"goal_model": "cone"}, "goal_model must be one of ['source', 'ball'], got 'cone'"),
        ({"goal_model": "source", "goal_radius": 0.2}, "goal model 'source' has none"),
    ],
)
def test_a_bad_override_is_one_clear_error(panda, overrides, message):
    with pytest.raises(InvalidInputError) as err:
        settings_for(panda, overrides)
    assert message in str(err.value)


def test_a_default_changed_in_the_table_reaches_the_planner_and_the_benchmark(panda, monkeypatch):
    """The callers take their settings from ``settings_for``, not from copies of the table."""
    monkeypatch.setitem(ARM_DEFAULTS, "n_walks", 7)
    monkeypatch.setitem(ARM_DEFAULTS, "step_max", 0.25)
    planner = Planner(panda, load_scene(SCENE))
    assert planner.walk.n_walks == 7 and planner.planner.step_max == 0.25
    seen = {}

    def capture(problem, **kwargs):
        seen.update(kwargs)
        raise InvalidInputError("captured", name="x", value=None)

    monkeypatch.setattr(planning_module, "plan_robot", capture)
    row = mbm._run_wos(types.SimpleNamespace(robot=panda), 3.0, 11)
    assert row["status"] == "refused"
    assert seen["walk"].n_walks == 7 and seen["walk"].seed == 11
    assert seen["planner"].step_max == 0.25 and seen["planner"].time_budget == 3.0

"""The settings a plan runs with: the defaults tables of ``wosmanip plan`` and ``settings_for``,
which every caller (the CLI, ``Planner``, the benches, the demos) takes its settings from."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from ..errors import InvalidInputError
from ..planner import PlannerSettings
from ..robot.model import cover_settings
from ..walk import WalkSettings
from .goal_models import GOAL_MODELS

if TYPE_CHECKING:
    from ..robot.model import Robot


#: Defaults of ``wosmanip plan`` for a robot with two planning joints: the paper's RR validation
#: (Table I of arXiv:2406.01713): gradient ascent on the point-source potential.
PAPER_DEFAULTS: dict[str, Any] = {
    "strategy": "ascent",
    "goal_model": "source",
    "n_walks": 100_000,
    "eps": 0.02,
    "screening": 0.0,
    "goal_radius": 0.1,
    "step_max": 0.1,
    "step_fraction": 0.5,
    "time_budget": float("inf"),
}

#: Defaults for arms with more joints (7-DoF): guided ascent on a certified ball-tree guide,
#: with the settings ``wosmanip bench mbm`` was tuned with on the shared MotionBenchMaker
#: problems, and a finite time budget (a MoveIt request's allowed_planning_time replaces it).
ARM_DEFAULTS: dict[str, Any] = {
    "strategy": "guided",
    "goal_model": "ball",
    "n_walks": 32,
    "eps": 2e-3,
    "screening": 10.0,
    "goal_radius": 0.1,
    "step_max": 0.5,
    "step_fraction": 0.9,
    "time_budget": 60.0,
}


def default_settings(robot: Robot) -> dict[str, Any]:
    """The defaults that apply to ``robot``: ``PAPER_DEFAULTS`` for two planning joints (the
    RR arm), ``ARM_DEFAULTS`` otherwise, with the guide cover of the robot's
    ``CoverSettings`` (``wosmanip.robot.model.cover_settings``)."""
    if robot.dim == 2:
        return dict(PAPER_DEFAULTS)
    return {**ARM_DEFAULTS, "guide_spheres": cover_settings(robot).guide_spheres}


#: ``settings_for`` keys that set the walks (``WalkSettings`` fields), next to the goal model's
#: and every ``PlannerSettings`` field (``tree.<field>`` for the ball tree's).
WALK_KEYS = ("n_walks", "eps", "screening", "importance", "n_threads", "backend")
GOAL_KEYS = ("goal_model", "goal_radius")


@dataclass(frozen=True)
class PlanSettings:
    """How one plan runs, apart from its problem: what ``settings_for`` returns.

    Attributes:
        walk: the walks (``importance`` sampling exactly for the goal-ball model, unless set).
        planner: the planner (strategy, steps, time budget [s], tree, ...).
        goal_model: one of ``GOAL_MODELS``.
        goal_radius: radius of the goal balls [rad] (the "ball" model).
    """

    walk: WalkSettings
    planner: PlannerSettings
    goal_model: str
    goal_radius: float


def settings_for(
    robot: Robot,
    overrides: Mapping[str, Any] | None = None,
    *,
    seed: int = 0,
    defaults: Mapping[str, Any] | None = None,
) -> PlanSettings:
    """The settings a plan for ``robot`` runs with: its defaults (``default_settings``, those of
    ``wosmanip plan``) with ``overrides`` on top. The CLI, ``Planner``, every bench and the
    demos take their settings here, so a default changes in one place.

    Args:
        robot: the robot (its planning joints choose the defaults table).
        overrides: key -> value, a value of None keeping the default: ``WALK_KEYS``,
            ``GOAL_KEYS``, any ``PlannerSettings`` field, and ``tree.<field>`` for the ball
            tree's ``TreeSettings`` (or ``tree`` itself).
        seed: seed of the walks.
        defaults: a defaults table in place of the robot's (``ARM_DEFAULTS``-shaped: n_walks,
            eps, screening, goal_model, goal_radius, strategy, step_max, step_fraction and
            optionally time_budget).

    Raises:
        InvalidInputError: an unknown key (the message lists the known ones), a goal model not
            in ``GOAL_MODELS``, or a goal radius given with a model that takes none (the point
            source).
    """
    from ..planner.ball_tree import TreeSettings

    d = dict(default_settings(robot) if defaults is None else defaults)
    given = {k: v for k, v in (overrides or {}).items() if v is not None}
    planner_fields = {f.name for f in dataclasses.fields(PlannerSettings)}
    tree_fields = {f.name for f in dataclasses.fields(TreeSettings)}
    tree = {k[5:]: given.pop(k) for k in list(given) if k.startswith("tree.")}
    unknown = sorted(set(given) - set(WALK_KEYS) - set(GOAL_KEYS) - planner_fields)
    unknown += sorted(f"tree.{k}" for k in set(tree) - tree_fields)
    if unknown:
        known = [*WALK_KEYS, *GOAL_KEYS, *sorted(planner_fields - {"tree"}),
                 *sorted(f"tree.{k}" for k in tree_fields)]  # fmt: skip
        raise InvalidInputError(
            f"unknown setting(s) {unknown}; expected keys among {known}",
            name="overrides",
            value=unknown,
        )
    goal_model = given.pop("goal_model", d["goal_model"])
    entry = GOAL_MODELS.get(goal_model)
    if entry is None:
        raise InvalidInputError(
            f"goal_model must be one of {list(GOAL_MODELS)}, got {goal_model!r}",
            name="goal_model",
            value=goal_model,
        )
    if "goal_radius" in given and not entry.radius:
        raise InvalidInputError(
            f"goal_radius {given['goal_radius']!r} is the radius of a goal ball; goal model "
            f"{goal_model!r} has none",
            name="goal_radius",
            value=given["goal_radius"],
        )
    goal_radius = given.pop("goal_radius", d["goal_radius"])
    walk = WalkSettings(
        n_walks=given.pop("n_walks", d["n_walks"]),
        eps=given.pop("eps", d["eps"]),
        screening=given.pop("screening", d["screening"]),
        seed=seed,
        importance=given.pop("importance", entry.importance),
        n_threads=given.pop("n_threads", None),
        backend=given.pop("backend", None),
    )
    if tree:
        base = given.pop("tree", TreeSettings())
        given["tree"] = dataclasses.replace(base, **tree)
    for key in ("strategy", "step_max", "step_fraction", "time_budget", "guide_spheres"):
        if key in d:
            given.setdefault(key, d[key])
    return PlanSettings(walk=walk, planner=PlannerSettings(**given), goal_model=goal_model,
                        goal_radius=goal_radius)  # fmt: skip

"""The goal models ``plan_robot`` builds by name: the ``GOAL_MODELS`` registry.

Each entry says what its model supports, so the strategies, the settings and the CLI ask the
entry, never the name: whether it takes a goal radius, whether the walks may importance-sample
toward it (and do by default), and whether the guided strategy plans to it (``guiding``: the
guided planner ends exactly at the goal configuration along a certified guide, climbing
sub-goal balls on the way, so the model's shape must not decide where the path ends). A new
goal model the engine can run (``wosmanip.goals``) is one builder and one entry here.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from ..errors import InvalidInputError
from ..goals import GoalBall, GoalModel, PointSource

if TYPE_CHECKING:
    from ..robot.model import Robot

#: A goal model's builder: (goals (k, n) [rad], radius [rad], start (n,), robot, strategy) -> model.
GoalBuilder = Callable[[NDArray[np.float64], float, NDArray[np.float64], "Robot", str], GoalModel]


@dataclass(frozen=True, kw_only=True)
class GoalModelEntry:
    """A goal model of ``plan_robot``: one entry of ``GOAL_MODELS``.

    Attributes:
        description: what u is at the goal.
        build: the builder (``GoalBuilder``); it checks what only its model needs.
        radius: whether the model takes a goal radius (``goal_radius``).
        importance: whether the walks may importance-sample toward it; the default walk
            settings (``settings_for``) do exactly then.
        guiding: whether the guided strategy plans to it.
    """

    description: str
    build: GoalBuilder
    radius: bool
    importance: bool
    guiding: bool


def _point_source(goals, radius, start, robot, strategy) -> GoalModel:
    if goals.shape[0] != 1:
        raise InvalidInputError(
            "a point source takes one goal; use goal model 'ball' for a "
            f"goal set ({goals.shape[0]} goals given)",
            name="goal_model",
            value="source",
        )
    return PointSource(goals[0])


def _goal_ball(goals, radius, start, robot, strategy) -> GoalModel:
    if strategy == "ascent":
        check_goal_radius(radius, start, goals, robot.lower, robot.upper)
    return GoalBall(goals, radius)


#: Goal models by name: what u is at the goal, and what each supports (module docstring).
GOAL_MODELS: dict[str, GoalModelEntry] = {
    "source": GoalModelEntry(
        description="the paper's unit point source at the goal (one goal)",
        build=_point_source,
        radius=False,
        importance=False,
        guiding=False,
    ),
    "ball": GoalModelEntry(
        description="u = 1 on goal balls of goal_radius about the goals (a goal set)",
        build=_goal_ball,
        radius=True,
        importance=True,
        guiding=True,
    ),
}


def goal_model_entry(name: str) -> GoalModelEntry:
    """The entry of ``GOAL_MODELS`` named ``name``.

    Raises:
        InvalidInputError: for a name that is not in ``GOAL_MODELS``.
    """
    entry = GOAL_MODELS.get(name)
    if entry is None:
        raise InvalidInputError(
            f"unknown goal model {name!r}; choose one of {list(GOAL_MODELS)}",
            name="goal_model",
            value=name,
        )
    return entry


def make_goal(
    goals: np.ndarray,
    model: str,
    radius: float,
    start: np.ndarray,
    robot: Robot,
    strategy: str = "ascent",
) -> GoalModel:
    """The goal model named ``model`` at the goal configurations ``goals`` (k, n) [rad], built by
    its entry of ``GOAL_MODELS``; for the "ascent" strategy the goal ball also must not hold the
    start or outgrow the joint box (``check_goal_radius``). The guided planner ends exactly at a
    goal configuration along a certified guide, so the radius does not decide where it goes.

    Raises:
        InvalidInputError: a radius that is not finite and > 0, an unknown model, or what the
            model's builder refuses (a point source of several goals, say).
    """
    # Checked with either model: a bad radius is a typo even where the point source ignores it.
    if not (np.isfinite(float(radius)) and float(radius) > 0):
        raise InvalidInputError(
            f"goal_radius must be a finite number > 0 [rad], got {radius!r}",
            name="goal_radius",
            value=radius,
        )
    return goal_model_entry(model).build(goals, float(radius), start, robot, strategy)


def check_goal_radius(
    radius: float,
    start: np.ndarray,
    goals: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
) -> None:
    """Refuse a goal ball that cannot be planned to honestly.

    A ball that holds the start leaves nothing to plan (u is constant on it, so the walks carry
    no direction), and one wider than the joint box along some axis no longer marks a goal.

    Args:
        radius: goal-ball radius [rad].
        start: (n,) start [rad]; goals: (k, n) goal centres [rad].
        lower, upper: (n,) joint limits [rad].

    Raises:
        InvalidInputError: naming the radius and the bound it breaks.
    """
    radius = float(radius)
    if not (np.isfinite(radius) and radius > 0):
        raise InvalidInputError(
            f"goal_radius must be a finite number > 0 [rad], got {radius!r}",
            name="goal_radius",
            value=radius,
        )
    gap = float(np.min(np.linalg.norm(goals - start, axis=1)))
    if radius >= gap:
        raise InvalidInputError(
            f"goal_radius {radius:g} rad holds the start ({gap:.4g} rad from the goal): the goal "
            f"ball must not contain the start; use a radius below {gap:.4g}",
            name="goal_radius",
            value=radius,
        )
    widths = np.asarray(upper, float) - np.asarray(lower, float)
    narrow = float(np.min(widths))
    if 2.0 * radius > narrow:
        raise InvalidInputError(
            f"goal_radius {radius:g} rad is wider than the joint box (its narrowest joint range "
            f"is {narrow:.4g} rad): use a radius of at most {narrow / 2:.4g}",
            name="goal_radius",
            value=radius,
        )

"""A planner prepared once for a robot in a scene: ``Planner(robot, scene).plan(start, goal)``.

``plan_robot`` builds, on every call, the robot with the scene's allowed collisions, the exact
distances (validity, escape chains, the tree near contact) and the C-space domain (the sphere
cover packed for the scene). A user who plans many motions in one scene (pick and place in a
loop, a benchmark over start-goal pairs) builds them once here; each ``plan`` is then the
planning alone. The results are those of ``plan_robot`` with the same settings, bit for bit
(``tests/test_prepared_planner.py``): the domain's shared data is never written by a plan, and
the exact distance keeps only a memo of its last configuration, whose answers are Coal's.

The settings are the defaults of ``wosmanip plan`` for the robot (``default_settings``: guided
WoS ascent for the 7-joint arms, the paper's ascent for the RR arm), as ``wosmanip bench mbm``
runs them; pass ``walk`` or ``planner`` to replace them.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .errors import InvalidInputError
from .planner import PlannerSettings, PlanResult
from .planning import (
    RobotProblem,
    default_distance,
    distance_backend,
    make_domain,
    plan_robot,
    robot_in_scene,
    settings_for,
)
from .robot.distance import ExactDistance
from .robot.model import Robot
from .scene.scene import Scene
from .walk import WalkSettings

__all__ = ["Planner"]


class Planner:
    """Plans for one robot in one scene, many times (module docstring).

    Args:
        robot: the robot (``load_robot``).
        scene: its obstacles (``load_scene``); its allowed collisions apply.
        scene_path: the scene file, recorded in each result for ``verify`` and ``replay``.
        distance: the C-space distance backend (``wosmanip.planning.DISTANCES``); None picks
            the robot's default.
        walk: walk settings; None: the robot's defaults (``default_settings``) with ``seed``.
        planner: planner settings; None: the robot's defaults with ``time_budget``.
        time_budget: wall-clock budget of one plan [s] (when ``planner`` is None).
        seed: seed of the walks and the tree (when ``walk`` is None); ``plan(seed=...)``
            replaces it for one plan.

    Attributes:
        robot: the robot with the scene's allowed collisions.
        scene: the scene.
        domain: the C-space domain, built once.
        exact: the exact distances, built once.
        goal_model, goal_radius: the goal model the plans climb and its radius [rad].
    """

    def __init__(
        self,
        robot: Robot,
        scene: Scene,
        *,
        scene_path: str | Path | None = None,
        distance: str | None = None,
        walk: WalkSettings | None = None,
        planner: PlannerSettings | None = None,
        time_budget: float = 60.0,
        seed: int = 0,
    ) -> None:
        if not isinstance(robot, Robot):
            raise InvalidInputError(f"robot must be a wosmanip Robot (load_robot), got "
                                    f"{type(robot).__name__}", name="robot", value=robot)  # fmt: skip
        if not isinstance(scene, Scene):
            raise InvalidInputError(f"scene must be a wosmanip Scene (load_scene), got "
                                    f"{type(scene).__name__}", name="scene", value=scene)  # fmt: skip
        self.robot = robot_in_scene(robot, scene)
        self.scene = scene
        self.scene_path = None if scene_path is None else Path(scene_path)
        self.distance = default_distance(self.robot, scene) if distance is None else distance
        distance_backend(self.distance)
        defaults = settings_for(self.robot, {"time_budget": time_budget}, seed=seed)
        self.goal_model: str = defaults.goal_model
        self.goal_radius: float = defaults.goal_radius
        self.walk = defaults.walk if walk is None else walk
        self.planner = defaults.planner if planner is None else planner
        self.exact = ExactDistance(self.robot, scene)
        self.domain = make_domain(self.robot, scene, self.distance)

    def plan(
        self,
        start: ArrayLike,
        goal: ArrayLike,
        *,
        goal_tolerances: ArrayLike | None = None,
        seed: int | None = None,
        metadata: dict[str, Any] | None = None,
    ) -> PlanResult:
        """Plan from ``start`` to ``goal``.

        Args:
            start: start configuration, shape (n,) [rad].
            goal: goal configuration (n,), or goal configurations (k, n) [rad].
            goal_tolerances: per goal and joint (below, above), shape (k, n, 2) [rad], as in
                ``RobotProblem``; None for exact goals.
            seed: seed of this plan's walks and tree; None keeps the planner's.
            metadata: extra context to store in the result.

        Returns:
            The result of ``plan_robot`` for this problem (a failed plan has a status and a
            reason).

        Raises:
            InvalidInputError: a start or goal of the wrong size, outside the joint limits or
                in collision (``check_free``), as ``plan_robot``.
        """
        problem = RobotProblem(robot=self.robot, scene=self.scene, scene_path=self.scene_path,
                               start=np.asarray(start, dtype=float),
                               goals=np.asarray(goal, dtype=float),
                               goal_tolerances=goal_tolerances)  # fmt: skip
        walk = self.walk if seed is None else dataclasses.replace(self.walk, seed=int(seed))
        return plan_robot(problem, distance=self.distance, goal_model=self.goal_model,
                          goal_radius=self.goal_radius, walk=walk, planner=self.planner,
                          domain=self.domain, exact=self.exact,
                          metadata=metadata)  # fmt: skip

    def plan_many(
        self,
        queries: Iterable[tuple[ArrayLike, ArrayLike]],
        *,
        seeds: Sequence[int] | None = None,
    ) -> list[PlanResult]:
        """``plan`` for each (start, goal) in ``queries``, in order.

        Args:
            queries: (start (n,), goal (n,) or (k, n)) pairs [rad].
            seeds: one seed per query; None gives every plan the planner's seed.

        Returns:
            One result per query. A query that is bad input raises, naming its index.
        """
        queries = list(queries)
        if seeds is not None and len(seeds) != len(queries):
            raise InvalidInputError(f"seeds must have one entry per query ({len(queries)}), got "
                                    f"{len(seeds)}", name="seeds", value=seeds)  # fmt: skip
        out = []
        for i, (start, goal) in enumerate(queries):
            try:
                out.append(self.plan(start, goal, seed=None if seeds is None else seeds[i]))
            except InvalidInputError as exc:
                raise InvalidInputError(f"query {i}: {exc}", name=exc.name,
                                        value=exc.value) from exc  # fmt: skip
        return out

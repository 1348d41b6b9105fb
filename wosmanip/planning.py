"""Planning for URDF robots: pick a C-space distance, build the goal model, plan, record context.

This is the layer the CLI calls: it turns names (robot, scene file, distance backend) into the
objects of the engine and planner, and stores what it used in the result's metadata so that
``replay`` and ``verify`` can rebuild the same robot and scene.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from .domains.base import is_lower_bound
from .errors import InvalidInputError, TimeBudgetExceeded
from .goal_set import GoalSetSettings, plan_goal_set, pose_goal_set
from .pde import GoalBall, GoalModel, PointSource
from .planner import PlannerSettings, PlanResult, plan
from .pose import PoseGoal
from .robot.distance import COLLISION_TOLERANCE
from .walk import WalkSettings

if TYPE_CHECKING:
    from .domains.base import Domain
    from .robot.distance import ExactDistance
    from .robot.model import Robot
    from .scene.request import MotionRequest
    from .scene.scene import Scene

__all__ = [
    "ARM_DEFAULTS",
    "COLLISION_TOLERANCE",
    "DEFAULT_DISTANCES",
    "DISTANCES",
    "GOAL_MODELS",
    "LIMIT_TOLERANCE",
    "PAPER_DEFAULTS",
    "DistanceBackend",
    "PlanSettings",
    "RobotProblem",
    "default_distance",
    "default_settings",
    "distance_backend",
    "make_domain",
    "plan_robot",
    "robot_in_scene",
    "settings_for",
]


def _ik_points(conservative: bool) -> Callable[[Robot, Scene], Domain]:
    def build(robot: Robot, scene: Scene) -> Domain:
        from .domains.ik_points import IKPointsDomain

        return IKPointsDomain.from_robot(robot, scene, conservative=conservative)

    return build


def _ik_points_apply(robot: Robot, scene: Scene) -> bool:
    from .domains.ik_points import IKPointsDomain

    return IKPointsDomain.applies(robot, scene)


def _lipschitz(robot: Robot, scene: Scene) -> Domain:
    from .domains.lipschitz import LipschitzDomain

    return LipschitzDomain(robot, scene)


def _spheres(robot: Robot, scene: Scene) -> Domain:
    from .domains.spheres import SphereCoverDomain

    return SphereCoverDomain(robot, scene)


def _any_robot(robot: Robot, scene: Scene) -> bool:
    return True


@dataclass(frozen=True, kw_only=True)
class DistanceBackend:
    """A C-space distance backend of ``plan_robot``: one entry of ``DISTANCES``.

    Attributes:
        description: what it computes.
        lower_bound: whether its clearance is a proven lower bound on the C-space distance to
            collision [rad]. Only then can a path be certified (``PlanResult.certified``).
        build: (robot, scene) -> its domain (imports its module on first use).
        applies: (robot, scene) -> whether ``build`` can make the domain of this robot in
            this scene (the IK points need a planar RR arm and one point obstacle).
        requirement: what ``applies`` asks, for the error when it does not hold.
    """

    description: str
    lower_bound: bool
    build: Callable[[Robot, Scene], Domain]
    applies: Callable[[Robot, Scene], bool] = _any_robot
    requirement: str = ""


#: C-space distance backends: name -> what it is, whether it is a proven lower bound, and how
#: to build it. The CLI's ``--distance`` choices and the errors come from here; a new backend
#: is one more entry.
DISTANCES: dict[str, DistanceBackend] = {
    "ik": DistanceBackend(
        description="the paper's: distance to 200 IK points on the RR arm's collision curve "
        "(point obstacles only); overestimates by up to half the point spacing",
        lower_bound=False,
        build=_ik_points(conservative=False),
        applies=_ik_points_apply,
        requirement="a planar 2-joint arm and one point obstacle in its plane (the RR arm)",
    ),
    "ik-conservative": DistanceBackend(
        description="the same 200 IK points less half their largest arc spacing: a proven "
        "lower bound (RR arm and point obstacles only)",
        lower_bound=True,
        build=_ik_points(conservative=True),
        applies=_ik_points_apply,
        requirement="a planar 2-joint arm and one point obstacle in its plane (the RR arm)",
    ),
    "lipschitz": DistanceBackend(
        description="exact Coal task distance divided by the global Lipschitz constant K",
        lower_bound=True,
        build=_lipschitz,
    ),
    "spheres": DistanceBackend(
        description="compiled conservative sphere cover with per-sphere Lipschitz bounds",
        lower_bound=True,
        build=_spheres,
    ),
}

#: ``default_distance`` takes the first of these that applies.
DEFAULT_DISTANCES = ("ik-conservative", "spheres")

GOAL_MODELS = ("source", "ball")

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
    RR arm), ``ARM_DEFAULTS`` otherwise."""
    return dict(PAPER_DEFAULTS if robot.dim == 2 else ARM_DEFAULTS)


#: ``settings_for`` keys that set the walks (``WalkSettings`` fields), next to the goal model's
#: and every ``PlannerSettings`` field (``tree.<field>`` for the ball tree's).
WALK_KEYS = ("n_walks", "eps", "screening", "importance", "n_threads")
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
            in ``GOAL_MODELS``, or a goal radius given with the point source, which has none.
    """
    from .planner.ball_tree import TreeSettings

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
    if goal_model not in GOAL_MODELS:
        raise InvalidInputError(
            f"goal_model must be one of {list(GOAL_MODELS)}, got {goal_model!r}",
            name="goal_model",
            value=goal_model,
        )
    if "goal_radius" in given and goal_model == "source":
        raise InvalidInputError(
            f"goal_radius {given['goal_radius']!r} is the radius of a goal ball; the point "
            "source has none",
            name="goal_radius",
            value=given["goal_radius"],
        )
    goal_radius = given.pop("goal_radius", d["goal_radius"])
    walk = WalkSettings(
        n_walks=given.pop("n_walks", d["n_walks"]),
        eps=given.pop("eps", d["eps"]),
        screening=given.pop("screening", d["screening"]),
        seed=seed,
        importance=given.pop("importance", goal_model == "ball"),
        n_threads=given.pop("n_threads", None),
    )
    if tree:
        base = given.pop("tree", TreeSettings())
        given["tree"] = dataclasses.replace(base, **tree)
    for key in ("strategy", "step_max", "step_fraction", "time_budget"):
        if key in d:
            given.setdefault(key, d[key])
    return PlanSettings(walk=walk, planner=PlannerSettings(**given), goal_model=goal_model,
                        goal_radius=goal_radius)  # fmt: skip


def default_distance(robot: Robot, scene: Scene) -> str:
    """The backend a robot plans with by default: the first of ``DEFAULT_DISTANCES`` that
    applies, so the conservative IK points for a planar RR arm among point obstacles (the
    paper's set-up), the sphere cover otherwise. The choice depends on the model, not on how
    it was named: robots/rr.urdf by path gets the same default as "rr"."""
    return next(name for name in DEFAULT_DISTANCES if DISTANCES[name].applies(robot, scene))


def distance_backend(distance: str) -> DistanceBackend:
    """The entry of ``DISTANCES`` named ``distance``.

    Raises:
        InvalidInputError: for a name that is not in ``DISTANCES``.
    """
    backend = DISTANCES.get(distance)
    if backend is None:
        raise InvalidInputError(
            f"unknown distance {distance!r}; choose one of {sorted(DISTANCES)}",
            name="distance",
            value=distance,
        )
    return backend


def make_domain(robot: Robot, scene: Scene, distance: str) -> Domain:
    """The C-space domain of ``robot`` among the obstacles of ``scene``.

    Args:
        robot: the robot.
        scene: its obstacles.
        distance: one of ``DISTANCES``.

    Raises:
        InvalidInputError: for an unknown backend, or one that does not apply to this robot
            and scene (the IK points on anything but the RR arm among point obstacles).
    """
    backend = distance_backend(distance)
    try:
        return backend.build(robot, scene)
    except InvalidInputError as exc:
        if backend.applies(robot, scene):
            raise
        usable = sorted(k for k, b in DISTANCES.items() if b.applies(robot, scene))
        raise InvalidInputError(
            f"distance {distance!r} needs {backend.requirement} ({exc}); for robot "
            f"{robot.name!r} in this scene use one of {usable}",
            name="distance",
            value=distance,
        ) from exc


#: How far past a joint limit a request's joint value may lie and be moved onto it [rad, or m for
#: a prismatic joint]. URDF limits are often written to 5 decimals (the MBM Fetch's roll joints:
#: ±3.14159 for ±π), and requests made from the exact value fall just outside: 19 of the 70
#: Fetch problems of the shared subset, by at most 2.7e-6 rad.
LIMIT_TOLERANCE = 1e-5


@dataclass(frozen=True)
class RobotProblem:
    """A planning problem for a robot: where it is, where it goes, and among what.

    Attributes:
        robot: the robot (planning joints define the configuration space).
        scene: the obstacles.
        scene_path: the scene file, recorded for replay and verification (None if built in code).
        start: start configuration, shape (n,), [rad].
        goals: goal configuration(s), shape (k, n), [rad]; None (or k = 0) when the goal is a
            pose (``plan_robot(..., goal_pose=...)``).
        goal_tolerances: per goal and joint, (below, above) >= 0, shape (k, n, 2), [rad]: the
            goal region is the box goal - below <= q <= goal + above (a MoveIt request's joint
            tolerances); None for exact goals.
        goal_pose: a pose goal in place of goal configurations (``plan_robot`` turns it into a
            goal set); None for joint goals.
        adjusted: what ``from_request`` changed in the request's values, one line each (a value
            within ``LIMIT_TOLERANCE`` past a limit, moved onto it); recorded in the plan's
            metadata (``request_adjusted``).

    ``RobotProblem.from_request`` builds one from a MoveIt motion request.
    """

    robot: Robot
    scene: Scene
    scene_path: Path | None
    start: np.ndarray
    goals: np.ndarray | None = None
    goal_tolerances: np.ndarray | None = None
    goal_pose: PoseGoal | None = None
    adjusted: tuple[str, ...] = ()

    @classmethod
    def from_request(
        cls, request: MotionRequest, robot: Robot, scene: Scene, *, scene_path: Path | None = None
    ) -> RobotProblem:
        """The problem a MoveIt motion request poses to ``robot`` in ``scene``.

        The start state over the planning joints (the joints the robot holds, ``locked``, or
        does not take from a start state, ``state_notes``, are dropped), and either the joint
        goals with their tolerance box (a missing tolerance is 0) or the pose goal. A value at
        most ``LIMIT_TOLERANCE`` past its joint limit is moved onto the limit (``adjusted``
        says so); one farther out stays, for ``check_free`` to refuse. Load the robot for the
        request first (its ``group_name`` planned, the rest held at the start state:
        ``load_robot(name, group=..., start_state=request.start)``).

        Raises:
            InvalidInputError: a request joint that is neither planned nor held, or a planning
                joint missing from the start or a goal (``MotionRequest.to_vectors``).
        """
        start, goals = request.to_vectors(
            robot.planning_joints, ignore=[*robot.locked, *robot.state_notes]
        )
        tolerances = None
        if len(goals):  # joint goals: their tolerance box is the goal region
            tolerances = request.goal_tolerances(robot.planning_joints, locked=robot.locked)
        adjusted: list[str] = []
        start = _onto_limits(robot, start, "start", adjusted)
        goals = np.array([_onto_limits(robot, g, f"goal[{k}]", adjusted)
                          for k, g in enumerate(goals)]).reshape(goals.shape)  # fmt: skip
        return cls(robot=robot, scene=scene, scene_path=scene_path, start=start, goals=goals,
                   goal_tolerances=tolerances, goal_pose=request.pose_goal,
                   adjusted=tuple(adjusted))  # fmt: skip

    def __post_init__(self) -> None:
        n = self.robot.dim
        start = np.asarray(self.start, dtype=float)
        raw = np.zeros((0, n)) if self.goals is None else np.asarray(self.goals, dtype=float)
        goals = raw.reshape(0, n) if raw.size == 0 and raw.ndim <= 2 else np.atleast_2d(raw)
        if start.shape != (n,):
            raise InvalidInputError(
                f"start has {start.size} joint values, robot {self.robot.name!r} plans {n} "
                f"(joints {list(self.robot.planning_joints)})",
                name="start",
                value=self.start,
            )
        if goals.shape[1] != n:
            raise InvalidInputError(
                f"goal has {goals.shape[1]} joint values, robot {self.robot.name!r} plans {n} "
                f"(joints {list(self.robot.planning_joints)})",
                name="goal",
                value=self.goals,
            )
        if self.goal_pose is not None and not isinstance(self.goal_pose, PoseGoal):
            raise InvalidInputError(
                f"goal_pose must be a wosmanip.PoseGoal, got {type(self.goal_pose).__name__}",
                name="goal_pose",
                value=self.goal_pose,
            )
        object.__setattr__(self, "start", start)
        object.__setattr__(self, "goals", goals)
        if self.goal_tolerances is not None:
            tol = np.asarray(self.goal_tolerances, dtype=float)
            if tol.shape != (*goals.shape, 2):
                raise InvalidInputError(
                    f"goal_tolerances must have shape {(*goals.shape, 2)} (below, above per goal "
                    f"and joint), got {tol.shape}",
                    name="goal_tolerances",
                    value=self.goal_tolerances,
                )
            if not np.all(np.isfinite(tol) & (tol >= 0)):
                raise InvalidInputError(
                    f"goal tolerances must be finite numbers >= 0 [rad], got {tol.tolist()}",
                    name="goal_tolerances",
                    value=self.goal_tolerances,
                )
            object.__setattr__(self, "goal_tolerances", tol)

    def goal_region(self) -> list[dict[str, Any]] | None:
        """The goal region as recorded in path.json: per goal its centre, the tolerance box
        (clipped to the joint limits) and the radius of the ball inscribed in it, [rad]; None
        for exact goals."""
        if self.goal_tolerances is None or not len(self.goals):
            return None
        lo, hi = self.robot.lower, self.robot.upper
        out = []
        for g, tol in zip(self.goals, self.goal_tolerances, strict=True):
            out.append(
                {
                    "center": g.tolist(),
                    "lower": np.maximum(g - tol[:, 0], lo).tolist(),
                    "upper": np.minimum(g + tol[:, 1], hi).tolist(),
                    "inscribed_radius": float(np.min(tol)),
                }
            )
        return out


def _goal_model(
    goals: np.ndarray,
    model: str,
    radius: float,
    start: np.ndarray,
    robot: Robot,
    strategy: str = "ascent",
) -> GoalModel:
    """The goal model; ``strategy`` "ascent" also refuses a goal ball that holds the start or
    outgrows the joint box (``check_goal_radius``). The guided planner ends exactly at the
    ball's centre along a certified guide, so the radius does not decide where it goes."""
    # Checked with either model: a bad radius is a typo even where the point source ignores it.
    if not (np.isfinite(float(radius)) and float(radius) > 0):
        raise InvalidInputError(
            f"goal_radius must be a finite number > 0 [rad], got {radius!r}",
            name="goal_radius",
            value=radius,
        )
    if model == "source":
        if goals.shape[0] != 1:
            raise InvalidInputError(
                "a point source takes one goal; use goal model 'ball' for a "
                f"goal set ({goals.shape[0]} goals given)",
                name="goal_model",
                value=model,
            )
        return PointSource(goals[0])
    if model == "ball":
        if strategy == "ascent":
            check_goal_radius(radius, start, goals, robot.lower, robot.upper)
        return GoalBall(goals, radius)
    raise InvalidInputError(
        f"unknown goal model {model!r}; choose one of {list(GOAL_MODELS)}",
        name="goal_model",
        value=model,
    )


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


def _onto_limits(robot: Robot, q: np.ndarray, name: str, notes: list[str]) -> np.ndarray:
    """q with each value at most ``LIMIT_TOLERANCE`` past its joint limit moved onto it, a line
    per move in ``notes``; farther values are left for ``check_free`` to refuse."""
    out = np.array(q, dtype=float)
    for j, (v, lo, hi) in enumerate(zip(out, robot.lower, robot.upper, strict=True)):
        past = lo - v if v < lo else v - hi if v > hi else 0.0
        if 0.0 < past <= LIMIT_TOLERANCE:
            out[j] = lo if v < lo else hi
            notes.append(f"{name} joint {robot.planning_joints[j]!r} = {float(v)!r} is "
                         f"{past:.2g} past its limit {float(out[j])!r}: moved onto it")  # fmt: skip
    return out


def plan_robot(
    problem: RobotProblem,
    *,
    distance: str | None = None,
    goal_model: str = "source",
    goal_radius: float = 0.1,
    reflecting: bool = False,
    walk: WalkSettings | None = None,
    planner: PlannerSettings | None = None,
    domain: Domain | None = None,
    metadata: dict[str, Any] | None = None,
    goal_pose: PoseGoal | None = None,
    goal_set: GoalSetSettings | None = None,
    exact: ExactDistance | None = None,
) -> PlanResult:
    """Plan a path for ``problem`` and record the context needed to replay and verify it.

    Args:
        problem: robot, scene, start and goal(s), and the goal tolerances if any.
        distance: C-space distance backend (``DISTANCES``); None picks ``default_distance``.
        goal_model: "source" (the paper's point source) or "ball" (goal ball(s) of
            ``goal_radius``, the model to use with importance sampling in high dimension).
        goal_radius: radius of the goal balls, [rad].
        reflecting: Neumann (reflecting) joint limits instead of absorbing ones.
        walk: walk settings.
        planner: planner settings.
        domain: a prebuilt domain (skips building one; ``distance`` is then only recorded).
        metadata: extra context to store.
        goal_pose: a pose goal in place of the problem's goal configurations (which must then
            be empty; None: the problem's ``goal_pose``, if any): its collision-free IK
            solutions become the goal set
            (``wosmanip.goal_set``); the guided strategy plans to them one at a time, in
            order, and stops at the first reached.
        goal_set: how the pose goal becomes a goal set (IK seeds, order, attempts).
        exact: prebuilt exact distances of the problem's robot (with the scene's allowed
            collisions) in its scene (skips building them; ``wosmanip.Planner`` passes its own).

    Returns:
        The plan; its metadata holds the robot, the scene file, the distance backend and
        whether it is a proven lower bound (``lower_bound``: without it nothing is certified),
        the self-collision model checked (``self_collision``: source, SRDF path, pairs),
        the goal region (``goal_region``) when the goals have tolerances, and for a pose goal
        ``metadata["pose_goal"]``: the goal, the IK counts (found, in collision, kept), the
        time in IK, the attempts, and the pose error at the goal reached by forward
        kinematics. ``goal_index`` is the index of the goal reached in ``goal``.

    The time budget (``planner.time_budget``) covers the whole call from here: the checks, the
    IK of a pose goal (it starts no seed past the budget), the domain, and the planner, which
    gets what is left. A budget spent before planning gives status "timeout", not an error.
    ``walk.importance`` is honoured by the guided planner too (its default, with ``walk``
    None, is importance sampling toward each sub-goal).

    Raises:
        InvalidInputError: a bad start or goal (``check_free``), both joint goals and a pose
            goal, or neither, an unknown backend or goal model, a goal ball that holds the
            start or is wider than the joint box, or a pose goal with no collision-free IK
            solution (with the best residual).
    """
    planner = PlannerSettings() if planner is None else planner
    started = time.monotonic()
    deadline = started + planner.time_budget if np.isfinite(planner.time_budget) else None
    robot = robot_in_scene(problem.robot, problem.scene)
    if goal_pose is not None and problem.goal_pose is not None:
        raise InvalidInputError(
            "the problem has a pose goal already: leave out plan_robot's goal_pose",
            name="goal_pose",
            value=goal_pose,
        )
    goal_pose = problem.goal_pose if goal_pose is None else goal_pose
    if goal_pose is not None and len(problem.goals):
        raise InvalidInputError(
            f"give goal configurations or a pose goal, not both ({len(problem.goals)} goal "
            "configuration(s) and a pose goal given)",
            name="goal_pose",
            value=goal_pose,
        )
    if goal_pose is None and not len(problem.goals):
        raise InvalidInputError(
            "the problem has no goal: give goal configurations or a pose goal",
            name="goals",
            value=problem.goals,
        )
    exact = check_free(dataclasses.replace(problem, robot=robot), exact=exact)
    pose_info: dict[str, Any] | None = None
    spent: str | None = None  # why the budget ran out before planning, if it did
    if goal_pose is not None:
        goal_set = GoalSetSettings() if goal_set is None else goal_set
        try:
            found = pose_goal_set(robot, exact, problem.start, goal_pose, goal_set, deadline)
        except TimeBudgetExceeded as exc:
            spent = str(exc)
    if goal_pose is not None and spent is None:
        # the pose's own tolerances made the goal set: no joint tolerance box
        problem = dataclasses.replace(problem, goals=found.goals, goal_tolerances=None,
                                      goal_pose=None)  # fmt: skip
        goal_pose = goal_pose.with_frame(found.ik.frame)
        pose_info = {
            "goal": goal_pose.to_dict(),
            **found.summary(goal_set.order),
            "max_attempts": goal_set.attempts,
        }
    distance = default_distance(robot, problem.scene) if distance is None else distance
    distance_backend(distance)
    if planner.strategy == "guided" and goal_model != "ball":
        raise InvalidInputError(
            f"the guided strategy climbs goal balls; goal model {goal_model!r} needs the "
            "ascent strategy",
            name="goal_model",
            value=goal_model,
        )
    goal = None
    if spent is None:
        goal = _goal_model(
            problem.goals, goal_model, goal_radius, problem.start, robot, planner.strategy
        )
    domain = make_domain(robot, problem.scene, distance) if domain is None else domain
    lower_bound = DISTANCES[distance].lower_bound and is_lower_bound(domain)
    region = problem.goal_region()
    meta = {
        "robot": robot.name if robot.name in _registry_names() else str(robot.urdf_path),
        "planning_joints": list(robot.planning_joints),
        "locked": dict(robot.locked),
        **_group_metadata(robot),
        "scene": None if problem.scene_path is None else str(Path(problem.scene_path).resolve()),
        "distance": distance,
        "lower_bound": lower_bound,
        "goal_model": goal_model,
        "strategy": planner.strategy,
        # The pairs checked (after the scene's allowed collisions), so verify checks the same.
        "self_collision": robot.self_collision(),
    }
    if region is not None:
        meta["goal_region"] = region
    if problem.adjusted:
        meta["request_adjusted"] = list(problem.adjusted)
    meta.update(metadata or {})
    if spent is not None:
        return _budget_spent(problem, robot, walk, planner, meta, goal_model, goal_radius,
                             f"time budget {planner.time_budget:g} s spent: {spent}",
                             time.monotonic() - started)  # fmt: skip
    if planner.strategy == "guided":
        from .planner.guided import plan_guided

        guides = [g for g in (_retreat_guide(robot),) if g is not None]
        guide_domain = _guide_domain(domain, planner)

        # The guided planner ends exactly at a goal configuration, inside any tolerance box.
        def plan_one(goals: np.ndarray, settings: PlannerSettings) -> PlanResult:
            return plan_guided(
                domain,
                problem.start,
                _goal_model(goals, goal_model, goal_radius, problem.start, robot, "guided"),
                box=robot.joint_box(),
                walk=walk,
                planner=settings,
                exact=exact,
                escape_guides=guides,
                metadata=meta,
                deadline=deadline,
                importance=True if walk is None else walk.importance,
                guide_domain=guide_domain,
            )

        if pose_info is None:
            return plan_one(problem.goals, planner)
        result, attempts = plan_goal_set(
            plan_one, problem.goals, planner, pose_info["max_attempts"], deadline
        )
        pose_info["attempts"] = attempts
    else:
        result = plan(
            domain,
            problem.start,
            goal,
            walk=walk,
            planner=planner,
            box=robot.joint_box(reflecting=reflecting),
            metadata=meta,
            # the ascent stops on entering the ball inscribed in the tolerance box
            goal_tolerance=0.0 if region is None else min(r["inscribed_radius"] for r in region),
            deadline=deadline,
        )
        if pose_info is None:
            return result
        pose_info["attempts"] = [
            {"goal": "all", "status": result.status.value, "seconds": result.timings["total_s"]}
        ]
    return _with_pose_info(result, robot, goal_pose, pose_info)


def _budget_spent(problem, robot, walk, planner, meta, goal_model, goal_radius, reason,
                  seconds) -> PlanResult:  # fmt: skip
    """A "timeout" result at the start, for a budget spent before the planner ran (in the IK
    of a pose goal): no path, no certificate (the start's radius is not computed: NaN)."""
    n = robot.dim
    walk = WalkSettings() if walk is None else walk
    box = robot.joint_box()
    return PlanResult(
        status="timeout",
        reason=reason,
        waypoints=np.asarray(problem.start, dtype=float).reshape(1, n),
        safe_radii=np.array([np.nan]),
        gradients=np.zeros((0, n)),
        gradient_se=np.zeros((0, n)),
        direction_se=np.zeros(0),
        start=np.asarray(problem.start, dtype=float),
        goal=np.zeros((0, n)),
        goal_index=-1,
        timings={"total_s": seconds, "walks_s": 0.0, "per_step_s": seconds},
        n_walks=0,
        n_distance_queries=0,
        settings={
            "walk": dataclasses.asdict(walk),
            "planner": dataclasses.asdict(planner),
            "goal_model": goal_model,
            "goal_radius": goal_radius,
            "box": {
                "lower": box.lower.tolist(),
                "upper": box.upper.tolist(),
                "reflecting": box.reflecting.tolist(),
            },
        },
        metadata=dict(meta),
        method="none",
    )


def _with_pose_info(
    result: PlanResult, robot: Robot, goal_pose: PoseGoal, info: dict[str, Any]
) -> PlanResult:
    """The result with ``metadata["pose_goal"]``: IK counts, attempts, and the pose error at
    the goal reached, by forward kinematics (None when no goal was reached)."""
    from .robot.ik import pose_residual

    info["reached"] = result.goal_index if result.success else None
    if result.success:
        dp, do = pose_residual(robot, result.waypoints[-1], goal_pose)
        info["reached_position_error_m"] = dp
        info["reached_orientation_error_rad"] = [float(x) for x in do]
    timings = {**result.timings, "ik_s": info["goal_set_s"]}
    return dataclasses.replace(
        result, timings=timings, metadata={**result.metadata, "pose_goal": info}
    )


def _guide_domain(domain: Domain, planner: PlannerSettings) -> Domain | None:
    """The finer sphere cover that measures the guided planner's certificate
    (``PlannerSettings.guide_spheres``), or None: the walks' domain measures everything (not a
    sphere cover, or ``guide_spheres`` 0)."""
    finer = getattr(domain, "with_spheres", None)
    if finer is None or planner.guide_spheres == 0:
        return None
    return finer(planner.guide_spheres)


def _retreat_guide(robot: Robot):
    """q -> the joint direction that backs the end effector out along its approach axis
    (``Robot.approach_axis`` of its frame, z for most grippers, reversed; orientation kept), or
    None without an end-effector frame.

    Grasps approach along that axis, so backing out along it is how a hand leaves a shelf; the
    escape chains follow it without closing any near pair.
    """
    if robot.ee_frame is None or not robot.model.existFrame(robot.ee_frame):
        return None
    import pinocchio as pin

    fid = robot.frame_id(robot.ee_frame)
    data = robot.model.createData()
    axis = np.asarray(robot.approach_axis, dtype=float)
    twist = np.concatenate([-axis / np.linalg.norm(axis), np.zeros(3)])

    def retreat(q: np.ndarray) -> np.ndarray:
        pin.computeJointJacobians(robot.model, data, robot.configuration(q))
        pin.updateFramePlacements(robot.model, data)
        jac = pin.getFrameJacobian(robot.model, data, fid, pin.LOCAL)[:, robot.v_index]
        return np.linalg.lstsq(jac, twist, rcond=None)[0]

    return retreat


def check_free(problem: RobotProblem, *, exact: ExactDistance | None = None) -> ExactDistance:
    """Reject a start or goal outside the joint limits or in collision, with the exact numbers.

    Validity is decided by exact Coal on the robot's own geometry: a configuration is valid when
    it lies in the closed joint box (a value on a limit is legal) and every obstacle and allowed
    self pair is more than ``COLLISION_TOLERANCE`` apart. Near-contact configurations (a grasp a
    few millimetres from the object) are valid; the planner reaches them through certified
    chains of exact safe balls.

    Args:
        problem: the problem.
        exact: the exact distance of the problem's robot and scene, if built already; it must
            be of that robot and scene.

    Returns:
        The exact distance of the problem's robot and scene, for the planner to reuse.

    Raises:
        InvalidInputError: naming the configuration, the violated limits or the clearance [m] and
            the closest pair by the exact Coal distance.
    """
    from .robot.distance import ExactDistance

    robot = problem.robot
    if exact is None:
        exact = ExactDistance(robot, problem.scene)
    elif exact.robot is not robot or exact.scene is not problem.scene:
        raise InvalidInputError(
            "exact must be the exact distance of the problem's robot (with the scene's allowed "
            "collisions) in its scene",
            name="exact",
            value=exact,
        )
    named = [("start", problem.start)] + [
        (f"goal[{k}]" if len(problem.goals) > 1 else "goal", g) for k, g in enumerate(problem.goals)
    ]
    for name, q in named:
        nan = np.flatnonzero(~np.isfinite(q))
        if nan.size:
            j = int(nan[0])
            what = "NaN" if np.isnan(q[j]) else f"{q[j]} (infinite)"
            raise InvalidInputError(
                f"{name} joint {robot.planning_joints[j]!r} is {what}; joint values must be "
                "finite numbers",
                name=name,
                value=q,
            )
        bad = np.flatnonzero((q < robot.lower) | (q > robot.upper))
        if bad.size:
            j = int(bad[0])
            raise InvalidInputError(
                f"{name} joint {robot.planning_joints[j]!r} = {q[j]:.4f} is outside its limits "
                f"[{robot.lower[j]:.4f}, {robot.upper[j]:.4f}]",
                name=name,
                value=q,
            )
        closest = exact.closest(q)
        if closest.distance <= COLLISION_TOLERANCE:
            what = "robot link" if closest.self_pair else "obstacle"
            raise InvalidInputError(
                f"{name} {np.round(q, 4).tolist()} is in collision: clearance "
                f"{closest.distance:.4g} m between {closest.first!r} and {what} "
                f"{closest.second!r}",
                name=name,
                value=q,
            )
    return exact


def robot_in_scene(robot: Robot, scene: Scene) -> Robot:
    """The robot with the scene's allowed collisions applied (a MoveIt scene's ACM).

    Pairs of two robot links leave the self-collision check, next to the SRDF's. A pair allowing
    a robot link to touch an obstacle is refused: the distances never skip obstacles. Pairs
    naming neither a link with geometry nor an obstacle are ignored, as MoveIt does.

    Raises:
        InvalidInputError: a link-obstacle pair, naming both.
    """
    if not scene.allowed_collisions:
        return robot
    links = set(robot.link_names())
    objects = {o.name.split("/", 1)[0] for o in scene.obstacles}
    mixed = sorted(
        p
        for p in scene.allowed_collisions
        if (p[0] in links and p[1] in objects) or (p[1] in links and p[0] in objects)
    )
    if mixed:
        raise InvalidInputError(
            f"scene {scene.name!r}: the allowed collision matrix lets robot links touch "
            f"obstacles {mixed}; only robot-robot pairs are supported (remove those obstacles "
            "instead)",
            name="allowed_collision_matrix",
            value=mixed,
        )
    pairs = [p for p in scene.allowed_collisions if p[0] in links and p[1] in links]
    return robot.allow_collisions(pairs) if pairs else robot


def _group_metadata(robot: Robot) -> dict[str, Any]:
    """What rebuilds a robot planned by group (``wosmanip.plan_metadata``): the SRDF group,
    the folders given for its meshes, and the start-state joints it did not take, with why.
    Nothing for a robot loaded without them (the named robots' path.json stays as it was)."""
    out: dict[str, Any] = {}
    if robot.group is not None:
        out["group"] = robot.group
    if robot.package_dirs:
        out["package_dirs"] = [str(Path(p).resolve()) for p in robot.package_dirs]
    if robot.state_notes:
        out["start_state_ignored"] = dict(robot.state_notes)
    return out


def _registry_names() -> list[str]:
    from .robot.model import available_robots

    return available_robots()


def configuration_vector(values: ArrayLike, name: str) -> np.ndarray:
    """A joint vector from user input, as floats; shape checks happen in ``RobotProblem``."""
    try:
        return np.asarray(values, dtype=float).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(
            f"{name} must be numbers, got {values!r}", name=name, value=values
        ) from exc

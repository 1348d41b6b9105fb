"""Planning for URDF robots, the front door every caller shares: pick a C-space distance, build
the goal model, plan, record context.

This is the layer the CLI, ``Planner``, the benches and the demos call: it turns names (robot,
scene file, distance backend) into the objects of the engine and planner, and stores what it
used in the result's metadata so that ``replay`` and ``verify`` can rebuild the same robot and
scene. One concept per module:

- ``problem``: ``RobotProblem`` (from arguments or a MoveIt request) and ``check_free``;
- ``backends``: the distance backends (``DISTANCES``) and the domain each builds;
- ``settings``: the defaults tables and ``settings_for``;
- ``goal_models``: the goal models (``GOAL_MODELS``) and what each supports;
- ``strategies``: the strategies (``STRATEGIES``);
- ``run``: ``plan_robot``.
"""

from ..robot.distance import COLLISION_TOLERANCE
from .backends import (
    DEFAULT_DISTANCES,
    DISTANCES,
    DistanceBackend,
    default_distance,
    distance_backend,
    make_domain,
)
from .goal_models import GOAL_MODELS, GoalModelEntry, check_goal_radius, goal_model_entry, make_goal
from .problem import (
    LIMIT_TOLERANCE,
    RobotProblem,
    check_free,
    configuration_vector,
    robot_in_scene,
)
from .run import plan_robot
from .settings import (
    ARM_DEFAULTS,
    GOAL_KEYS,
    PAPER_DEFAULTS,
    WALK_KEYS,
    PlanSettings,
    default_settings,
    settings_for,
)
from .strategies import STRATEGIES, PlanContext, Strategy, strategy_of

__all__ = [
    "ARM_DEFAULTS",
    "COLLISION_TOLERANCE",
    "DEFAULT_DISTANCES",
    "DISTANCES",
    "GOAL_KEYS",
    "GOAL_MODELS",
    "LIMIT_TOLERANCE",
    "PAPER_DEFAULTS",
    "STRATEGIES",
    "WALK_KEYS",
    "DistanceBackend",
    "GoalModelEntry",
    "PlanContext",
    "PlanSettings",
    "RobotProblem",
    "Strategy",
    "check_free",
    "check_goal_radius",
    "configuration_vector",
    "default_distance",
    "default_settings",
    "distance_backend",
    "goal_model_entry",
    "make_domain",
    "make_goal",
    "plan_robot",
    "robot_in_scene",
    "settings_for",
    "strategy_of",
]

"""Robot models (Pinocchio + Coal), task-space distances and FK Lipschitz constants.

Importing this package imports Pinocchio and Coal; the walk engine never does.
"""

from .attached import AttachedObject, take_from_scene
from .distance import (
    Closest,
    ExactDistance,
    closest_pair,
    closest_self_pair,
    task_distance,
    task_distances,
)
from .kinematics import axis_distance_bounds, forward_kinematics, pack_kinematics
from .lipschitz import (
    fk_lipschitz_constant,
    geometry_hull,
    joint_lipschitz_radii,
    sampled_jacobian_norm,
)
from .model import (
    ROBOTS_DIR,
    Robot,
    available_robots,
    example_robot_data_dir,
    load_robot,
    packaged_path,
)
from .spheres import SphereCover, robot_sphere_cover

__all__ = [
    "ROBOTS_DIR",
    "AttachedObject",
    "Closest",
    "ExactDistance",
    "Robot",
    "SphereCover",
    "available_robots",
    "axis_distance_bounds",
    "closest_pair",
    "closest_self_pair",
    "example_robot_data_dir",
    "fk_lipschitz_constant",
    "forward_kinematics",
    "geometry_hull",
    "joint_lipschitz_radii",
    "load_robot",
    "pack_kinematics",
    "packaged_path",
    "robot_sphere_cover",
    "sampled_jacobian_norm",
    "take_from_scene",
    "task_distance",
    "task_distances",
]

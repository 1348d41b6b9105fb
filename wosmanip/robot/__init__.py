"""Robot models (Pinocchio + Coal), task-space distances and FK Lipschitz constants.

Importing this package imports Pinocchio and Coal; the walk engine never does.
"""

from .distance import task_distance, task_distances
from .lipschitz import (
    fk_lipschitz_constant,
    geometry_hull,
    joint_lipschitz_radii,
    sampled_jacobian_norm,
)
from .model import ROBOTS_DIR, Robot, available_robots, example_robot_data_dir, load_robot

__all__ = [
    "ROBOTS_DIR",
    "Robot",
    "available_robots",
    "example_robot_data_dir",
    "fk_lipschitz_constant",
    "geometry_hull",
    "joint_lipschitz_radii",
    "load_robot",
    "sampled_jacobian_norm",
    "task_distance",
    "task_distances",
]

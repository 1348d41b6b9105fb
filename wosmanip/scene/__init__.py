"""Static task-space scenes (obstacles) and their Coal collision objects; scene and request files.

``load_scene`` reads the wosmanip scene YAML format and MoveIt planning-scene YAML files;
``load_motion_request`` reads a MoveIt motion-plan request (start state and joint goals).
"""

from .loading import load_scene
from .moveit import DEFAULT_WORLD_FRAMES, PRIMITIVE_TYPES, load_moveit_scene
from .request import MotionRequest, load_motion_request
from .scene import OBSTACLE_TYPES, Obstacle, ObstacleType, Scene

__all__ = [
    "DEFAULT_WORLD_FRAMES",
    "OBSTACLE_TYPES",
    "PRIMITIVE_TYPES",
    "MotionRequest",
    "Obstacle",
    "ObstacleType",
    "Scene",
    "load_motion_request",
    "load_moveit_scene",
    "load_scene",
]

"""Static task-space scenes (obstacles) and their Coal collision objects."""

from .scene import OBSTACLE_TYPES, Obstacle, ObstacleType, Scene, load_scene

__all__ = ["OBSTACLE_TYPES", "Obstacle", "ObstacleType", "Scene", "load_scene"]

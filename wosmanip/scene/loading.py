"""Reading a scene file, in either format: wosmanip's YAML (``wosmanip.scene.scene``) or a
MoveIt planning scene (``wosmanip.scene.moveit``). It sits above both, which never import it."""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from .moveit import moveit_scene_from_dict
from .scene import Scene, is_moveit_scene, read_yaml, scene_from_dict

__all__ = ["load_scene"]


def load_scene(
    path: str | Path,
    *,
    world_frames: Iterable[str] | None = None,
    frames: Mapping[str, Any] | None = None,
) -> Scene:
    """Read a scene file: the wosmanip YAML format (see the module docstring) or a MoveIt
    planning scene.

    The format is detected from the top-level fields: ``obstacles`` for the wosmanip format,
    ``world`` (a ``moveit_msgs/PlanningScene``) or ``collision_objects`` for MoveIt, read by
    ``wosmanip.scene.moveit.load_moveit_scene``.

    Args:
        path: the YAML file.
        world_frames: MoveIt files only: the frame names taken as the world frame (None: the
            default ``wosmanip.scene.moveit.DEFAULT_WORLD_FRAMES``).
        frames: MoveIt files only: other frames, name -> 4x4 world <- frame transform.

    Returns:
        The scene; its name is the file's ``name`` field, else the file stem.

    Raises:
        InvalidInputError: the file cannot be read, is not valid YAML, or an entry is malformed;
            the message names the file, the entry and the field.
    """
    path = Path(path)
    doc = read_yaml(path, "scene")
    if is_moveit_scene(doc):
        return moveit_scene_from_dict(doc, path, world_frames=world_frames, frames=frames)
    return scene_from_dict(doc, path)

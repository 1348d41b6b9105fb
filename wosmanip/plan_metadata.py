"""The robot and scene a path was planned for, rebuilt from its metadata.

``plan_robot`` records ``metadata["robot"]`` (a registry name or a URDF path),
``metadata["locked"]`` (joints held fixed, name -> value), ``metadata["self_collision"]`` (the
SRDF whose pairs were checked: ``source`` "srdf", "generated" or "none", ``path``, ``pairs``) and
``metadata["scene"]`` (the scene file), and for a robot planned by SRDF group ``metadata["group"]``
and ``metadata["package_dirs"]`` (the folders given for its meshes). ``verify`` and ``replay`` both read them here, so they
rebuild the same robot, with the same locked joints, from the same files. A file is looked up
as recorded, then by its name next to the path.json (``source_dir``), then, for a path through
a ``robots`` folder or a relative one, among the shipped robot files (``ROBOTS_DIR``): a
path.json moved with its scene, or planned in a shipped scene by another install, still
resolves, and nothing else stands in for a missing file.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .errors import InvalidInputError

if TYPE_CHECKING:
    from .robot.model import Robot
    from .scene.scene import Scene

__all__ = ["metadata_robot", "metadata_scene", "resolve_file"]


def _candidates(value: str | Path, source_dir: Path | None) -> Iterator[Path]:
    from .robot.model import shipped_path

    p = Path(value)
    yield p
    if source_dir is not None:
        yield Path(source_dir) / (p.name if p.is_absolute() else p)
    shipped = shipped_path(p)
    if shipped is not None:
        yield shipped


def resolve_file(value: str | Path, source_dir: Path | None = None) -> Path:
    """The first existing file among ``value``, the same name in ``source_dir`` and the
    shipped file it names (module docstring); ``value`` itself when none exists (its loader's
    error then names it)."""
    return next((c for c in _candidates(value, source_dir) if c.is_file()), Path(value))


def metadata_robot(
    metadata: Mapping[str, Any], *, source_dir: Path | None = None, visual: bool = False
) -> Robot:
    """The robot of ``metadata["robot"]``, with ``metadata["locked"]`` held fixed.

    Raises:
        InvalidInputError: no robot recorded, or not a name or a path.
    """
    from .robot.model import available_robots, load_robot

    name = metadata.get("robot")
    if name is None:
        raise InvalidInputError(
            "the path has no metadata['robot'] (a robot name or URDF path): it was not planned "
            "for a robot (plan with `wosmanip plan` or wosmanip.planning.plan_robot)",
            name="robot",
            value=None,
        )
    if not isinstance(name, (str, Path)):
        raise InvalidInputError(
            f"metadata['robot'] must be a robot name or URDF path, got {name!r}",
            name="robot",
            value=name,
        )
    key = str(name)
    locked = metadata.get("locked")  # None (not recorded): the registry's own locked joints
    named = not (key.lower() not in available_robots() and Path(key).suffix.lower() == ".urdf")
    srdf = _metadata_srdf(metadata.get("self_collision"), source_dir, named)
    group = metadata.get("group")  # planned by SRDF group: every other joint is in locked
    dirs = metadata.get("package_dirs") or None
    extra = {"group": group if isinstance(group, str) and srdf is not None else None,
             "package_dirs": dirs}  # fmt: skip
    if not named:
        robot = load_robot(resolve_file(key, source_dir), visual=visual, locked=locked, srdf=srdf,
                           **extra)  # fmt: skip
    else:
        robot = load_robot(key, visual=visual, locked=locked, srdf=srdf, **extra)
    held = metadata.get("attached")
    if held:
        from .robot.attached import AttachedObject

        if not isinstance(held, list):
            raise InvalidInputError(
                f"metadata['attached'] must be a list of attached objects, got {held!r}",
                name="attached",
                value=held,
            )
        robot = robot.attach([AttachedObject.from_dict(d) for d in held])
    recorded = metadata.get("planning_joints")
    if isinstance(recorded, list) and list(recorded) != list(robot.planning_joints):
        # Another robot's path (say, its "robot" field edited): the locked joints it records
        # are not this robot's, so name the joints the robot plans as it is registered.
        own = robot if not named or locked is None else load_robot(key, srdf=srdf)
        raise InvalidInputError(
            f"the path plans {len(recorded)} joints {recorded}, but robot {key!r} plans "
            f"{own.dim} ({list(own.planning_joints)}): it was not planned for this robot",
            name="planning_joints",
            value=recorded,
        )
    return robot


def _metadata_srdf(record: Any, source_dir: Path | None, named: bool) -> Path | bool | None:
    """The ``srdf`` argument that rebuilds the recorded self-collision model.

    None (not recorded, or a generated SRDF no longer there: generating again gives the same
    file) loads the default; a named robot whose recorded SRDF is missing (planned by another
    install) falls back to its registry's, and ``verify`` compares the pair counts.

    Raises:
        InvalidInputError: an SRDF given by the user for a URDF, not found.
    """
    if not isinstance(record, Mapping):
        return None
    source, path = record.get("source"), record.get("path")
    if source == "none":
        return False
    if not isinstance(path, (str, Path)) or not path:
        return None
    found = resolve_file(path, source_dir)
    if found.is_file():
        return found
    if source == "srdf" and not named:
        raise InvalidInputError(
            f"the path was planned with SRDF {str(path)!r}, which is not found (nor next to the "
            "path.json): put it back, or plan again",
            name="srdf",
            value=str(path),
        )
    return None


def metadata_scene(
    metadata: Mapping[str, Any], *, source_dir: Path | None = None, required: bool = True
) -> Scene:
    """The scene of ``metadata["scene"]``.

    Args:
        metadata: the path's metadata.
        source_dir: the folder of the path.json, searched after the recorded path.
        required: without a recorded scene, raise (True) or return an empty scene (False).

    Raises:
        InvalidInputError: no scene recorded (when required), or not a path.
    """
    from .scene import Scene, load_scene

    value = metadata.get("scene")
    if value is None or value == "":
        if required:
            raise InvalidInputError(
                "the path has no metadata['scene'] to check against", name="scene", value=None
            )
        return Scene(obstacles=(), name="no obstacles")
    if not isinstance(value, (str, Path)):
        raise InvalidInputError(
            f"metadata['scene'] must be the path of a scene YAML file, got {value!r}",
            name="scene",
            value=value,
        )
    scene = load_scene(resolve_file(value, source_dir))
    # A held object taken from the scene left it while held (``AttachedObject.from_scene``),
    # and a placed one is back at its new pose (``scene_removed``, ``scene_added``: the
    # retreat leg of ``wosmanip.planning.pick_place``).
    taken = {n for d in metadata.get("attached") or () if isinstance(d, Mapping)
             for n in d.get("from_scene") or ()}  # fmt: skip
    taken |= set(metadata.get("scene_removed") or ())
    present = taken & {o.name for o in scene.obstacles}
    scene = scene.without(present) if present else scene
    added = metadata.get("scene_added") or ()
    if added:
        import dataclasses

        from .robot.attached import shape_from_record

        scene = dataclasses.replace(
            scene, obstacles=(*scene.obstacles, *(shape_from_record(d) for d in added))
        )
    return scene

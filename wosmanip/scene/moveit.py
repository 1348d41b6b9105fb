"""MoveIt planning scenes (``moveit_msgs/PlanningScene`` as YAML) read into a wosmanip ``Scene``.

Two layouts are read, as written by ``rostopic echo`` / ``ros2 topic echo`` or by hand::

    name: table_scene                  # PlanningScene: the obstacles are world.collision_objects
    world:
      collision_objects:
        - id: table
          header: {frame_id: world}
          pose:                        # optional (newer MoveIt): primitive_poses are relative
            position: {x: 0.6, y: 0.0, z: -0.02}     # to it; without it, to the header frame
            orientation: {x: 0, y: 0, z: 0, w: 1}
          primitives:
            - type: BOX                # BOX | SPHERE | CYLINDER | CONE, or the codes 1 | 2 | 3 | 4
              dimensions: [0.6, 1.0, 0.04]
          primitive_poses:
            - position: {x: 0, y: 0, z: 0}
              orientation: {x: 0, y: 0, z: 0, w: 1}
          operation: ADD               # or 0; the only operation a static scene can hold

    collision_objects: [...]           # or: the collision objects alone, at the top level

``shape_msgs/SolidPrimitive`` dimensions, in [m]: BOX [x, y, z] (full sides), SPHERE [radius],
CYLINDER [height, radius], CONE [height, radius] (axis along local z, centred on the bounding box,
apex at +z). Quaternions are [x, y, z, w]; positions and orientations may also be lists
[x, y, z] / [x, y, z, w]. A quaternion of zeros is the identity (as in MoveIt); a non-unit one is
normalized if its norm is within ``QUATERNION_TOLERANCE`` of 1, else an error.

Each primitive becomes one ``Obstacle`` named ``"<id>/<k>"`` (k = 0, 1, ... within the object).
The header frame must be a world frame (``world_frames``) or one of ``frames`` (name -> 4x4
world <- frame transform). Meshes, planes, octomaps, attached objects and operations other than
ADD are errors rather than silently dropped obstacles; ``robot_state``,
``allowed_collision_matrix``, ``fixed_frame_transforms``, colours, padding and the object's
``type``/subframes are ignored.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import InvalidInputError
from .scene import Obstacle, Scene, is_moveit_scene, read_yaml, unit_quaternion

__all__ = ["DEFAULT_WORLD_FRAMES", "PRIMITIVE_TYPES", "load_moveit_scene", "moveit_scene_from_dict"]

#: Frame names taken as the world frame: the base links of the registered arms (Panda
#: ``panda_link0``, xArm7 ``link_base``), ``base_link`` and ``world``. A robot's base is its
#: model's world origin (``load_robot`` places it there).
DEFAULT_WORLD_FRAMES = ("world", "base_link", "panda_link0", "link_base")

#: ``shape_msgs/SolidPrimitive`` type codes.
PRIMITIVE_TYPES = {1: "BOX", 2: "SPHERE", 3: "CYLINDER", 4: "CONE"}

_PLANNING_SCENE_FIELDS = (
    "name",
    "robot_state",
    "robot_model_name",
    "fixed_frame_transforms",
    "allowed_collision_matrix",
    "link_padding",
    "link_scale",
    "object_colors",
    "world",
    "is_diff",
)
_OBJECTS_ONLY_FIELDS = ("name", "description", "collision_objects")
_WORLD_FIELDS = ("collision_objects", "octomap")
_OBJECT_FIELDS = (
    "header",
    "pose",
    "id",
    "type",
    "primitives",
    "primitive_poses",
    "meshes",
    "mesh_poses",
    "planes",
    "plane_poses",
    "subframe_names",
    "subframe_poses",
    "connected_objects",
    "frame_names",
    "named_frames",
    "operation",
)
_OPERATIONS = {0: "ADD", 1: "REMOVE", 2: "APPEND", 3: "MOVE"}
_UNSUPPORTED = {
    "meshes": "convert to a mesh file and use a 'mesh' obstacle of the wosmanip scene format",
    "planes": "use a 'halfspace' obstacle of the wosmanip scene format",
}


#: SolidPrimitive type -> (dimension names in order, dimensions -> Obstacle type and size).
_PRIMITIVES: dict[str, tuple[tuple[str, ...], Callable[[list[float]], dict[str, Any]]]] = {
    "BOX": (
        ("x", "y", "z"),
        lambda d: {"type": "box", "half_extents": (0.5 * d[0], 0.5 * d[1], 0.5 * d[2])},
    ),
    "SPHERE": (("radius",), lambda d: {"type": "sphere", "radius": d[0]}),
    "CYLINDER": (
        ("height", "radius"),
        lambda d: {"type": "cylinder", "length": d[0], "radius": d[1]},
    ),
    "CONE": (("height", "radius"), lambda d: {"type": "cone", "length": d[0], "radius": d[1]}),
}


def load_moveit_scene(
    path: str | Path,
    *,
    world_frames: Iterable[str] | None = None,
    frames: Mapping[str, Any] | None = None,
) -> Scene:
    """Read a MoveIt planning-scene YAML file (see the module docstring).

    Args:
        path: the YAML file: a ``PlanningScene`` (``world.collision_objects``) or a mapping with
            a top-level ``collision_objects`` list.
        world_frames: header frame names taken as the world frame; None: ``DEFAULT_WORLD_FRAMES``.
        frames: further frames, name -> world <- frame transform: a (4, 4) homogeneous matrix
            (or anything with a ``homogeneous`` attribute, e.g. ``pinocchio.SE3``).

    Returns:
        The scene, one obstacle per primitive, named ``"<id>/<k>"``; its name is the file's
        ``name`` if nonempty, else the file stem.

    Raises:
        InvalidInputError: unreadable file, invalid YAML, or a malformed or unsupported entry; the
            message names the file, the collision object and the field.
    """
    path = Path(path)
    return moveit_scene_from_dict(
        read_yaml(path, "MoveIt scene"), path, world_frames=world_frames, frames=frames
    )


def moveit_scene_from_dict(
    doc: Any,
    source: str | Path = "<moveit scene>",
    *,
    world_frames: Iterable[str] | None = None,
    frames: Mapping[str, Any] | None = None,
) -> Scene:
    """A ``Scene`` from an already parsed MoveIt planning-scene document.

    Args:
        doc: the parsed YAML (see ``load_moveit_scene``).
        source: names the document in error messages; its stem names an unnamed scene.
        world_frames: as in ``load_moveit_scene``.
        frames: as in ``load_moveit_scene``.
    """
    src = str(source)
    if not is_moveit_scene(doc):
        raise InvalidInputError(
            f"{src}: a MoveIt scene must be a mapping with 'world' (a "
            "PlanningScene) or 'collision_objects'",
            name="world",
            value=doc if isinstance(doc, Mapping) else None,
        )
    known = _frames(world_frames, frames)
    if "world" in doc:
        _check_fields(doc, _PLANNING_SCENE_FIELDS, f"{src}: top level")
        _check_robot_state(doc.get("robot_state"), src)
        world = doc["world"]
        if world is None:
            world = {}
        if not isinstance(world, Mapping):
            raise InvalidInputError(
                f"{src}: field 'world' must be a mapping (PlanningSceneWorld), "
                f"got {type(world).__name__}",
                name="world",
                value=world,
            )
        _check_fields(world, _WORLD_FIELDS, f"{src}: world")
        if _octomap_has_data(world.get("octomap")):
            raise InvalidInputError(
                f"{src}: world.octomap holds an octomap; octomaps are not "
                "supported, give the obstacles as collision objects",
                name="octomap",
                value=None,
            )
        entries, where = world.get("collision_objects"), "world.collision_objects"
    else:
        _check_fields(doc, _OBJECTS_ONLY_FIELDS, f"{src}: top level")
        entries, where = doc["collision_objects"], "collision_objects"
    if entries is None:
        entries = []
    if not isinstance(entries, list):
        raise InvalidInputError(
            f"{src}: field {where!r} must be a list, got {type(entries).__name__}",
            name="collision_objects",
            value=entries,
        )
    obstacles: list[Obstacle] = []
    for i, entry in enumerate(entries):
        obstacles += _collision_object(entry, f"{src}: {where}[{i}]", known)
    name = doc.get("name") or Path(src).stem
    if not isinstance(name, str):
        raise InvalidInputError(
            f"{src}: field 'name' must be a string, got {name!r}", name="name", value=name
        )
    try:
        return Scene(
            obstacles=tuple(obstacles),
            name=name,
            source=Path(source) if isinstance(source, Path) else None,
        )
    except InvalidInputError as exc:
        raise InvalidInputError(
            f"{src}: {exc} (collision object ids must be unique)", name="id", value=exc.value
        ) from exc


# ------------------------------------------------------------------------------------ helpers
def _check_fields(doc: Mapping[str, Any], allowed: tuple[str, ...], where: str) -> None:
    unknown = sorted(str(k) for k in doc if k not in allowed)
    if unknown:
        raise InvalidInputError(
            f"{where}: unknown field(s) {unknown}; allowed fields are {list(allowed)}",
            name=unknown[0],
            value=doc[unknown[0]],
        )


def _is_empty(value: Any) -> bool:
    """Whether a message value carries nothing: None, "", [], {} or a mapping of such values."""
    if value is None or (isinstance(value, (str, list, tuple)) and len(value) == 0):
        return True
    if isinstance(value, Mapping):
        return all(_is_empty(v) for v in value.values())
    return False


def _octomap_has_data(octomap: Any) -> bool:
    # octomap_msgs/OctomapWithPose: {header, origin, octomap: {header, binary, id, resolution,
    # data}}; only a nonempty data array is an obstacle.
    if not isinstance(octomap, Mapping):
        return octomap not in (None, {}, [])
    inner = octomap.get("octomap")
    return isinstance(inner, Mapping) and not _is_empty(inner.get("data"))


def _check_robot_state(state: Any, src: str) -> None:
    if isinstance(state, Mapping) and not _is_empty(state.get("attached_collision_objects")):
        raise InvalidInputError(
            f"{src}: robot_state.attached_collision_objects is not empty; "
            "objects attached to the robot move with it and are not "
            "supported in a static scene",
            name="attached_collision_objects",
            value=None,
        )


def _frames(
    world_frames: Iterable[str] | None, frames: Mapping[str, Any] | None
) -> dict[str, NDArray[np.float64]]:
    """Known frames: name -> (4, 4) world <- frame transform."""
    names = DEFAULT_WORLD_FRAMES if world_frames is None else tuple(world_frames)
    if isinstance(world_frames, str):
        names = (world_frames,)
    known = {str(n).lstrip("/"): np.eye(4) for n in names}
    for fname, value in (frames or {}).items():
        tf = np.asarray(getattr(value, "homogeneous", value), dtype=float)
        ok = tf.shape == (4, 4) and np.all(np.isfinite(tf))
        if ok:
            r = tf[:3, :3]
            ok = bool(
                np.allclose(r.T @ r, np.eye(3), atol=1e-6)
                and np.linalg.det(r) > 0
                and np.allclose(tf[3], [0, 0, 0, 1])
            )
        if not ok:
            raise InvalidInputError(
                f"frames[{fname!r}] must be a 4x4 rigid transform (world <- frame), got {value!r}",
                name="frames",
                value=value,
            )
        known[str(fname).lstrip("/")] = tf
    return known


def _header_frame(
    entry: Mapping[str, Any], where: str, known: Mapping[str, NDArray[np.float64]]
) -> NDArray[np.float64]:
    header = entry.get("header")
    frame = header.get("frame_id") if isinstance(header, Mapping) else None
    if not isinstance(frame, str) or not frame.strip("/"):
        raise InvalidInputError(
            f"{where}: field 'header.frame_id' must name the frame of the "
            f"poses (one of {sorted(known)}), got {frame!r}",
            name="header.frame_id",
            value=frame,
        )
    tf = known.get(frame.lstrip("/"))
    if tf is None:
        raise InvalidInputError(
            f"{where}: field 'header.frame_id' is {frame!r}, which is not a "
            f"known frame; known frames are {sorted(known)} (pass "
            "world_frames= or frames= {name: 4x4 world <- frame transform} "
            "for others)",
            name="header.frame_id",
            value=frame,
        )
    return tf


def _xyz(value: Any, keys: tuple[str, ...], where: str, field: str) -> NDArray[np.float64]:
    """A geometry_msgs Point/Quaternion as a mapping {x, y, z(, w)} or a list, missing keys 0."""
    n = len(keys)
    if isinstance(value, Mapping):
        unknown = sorted(str(k) for k in value if k not in keys)
        if unknown:
            raise InvalidInputError(
                f"{where}: field {field!r} has unknown key(s) {unknown}; expected {list(keys)}",
                name=field,
                value=value,
            )
        value_list = [value.get(k, 0.0) for k in keys]
    else:
        value_list = value
    try:
        arr = np.array(value_list, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        arr = np.full(0, np.nan)
    if isinstance(value_list, (str, bytes)) or arr.shape != (n,) or not np.all(np.isfinite(arr)):
        raise InvalidInputError(
            f"{where}: field {field!r} must be {n} finite numbers "
            f"{{{', '.join(keys)}}}, got {value!r}",
            name=field,
            value=value,
        )
    return arr


def _pose(value: Any, where: str, field: str) -> NDArray[np.float64]:
    """A geometry_msgs/Pose as a (4, 4) transform; a zero quaternion is the identity."""
    if value is None:
        return np.eye(4)
    if not isinstance(value, Mapping):
        raise InvalidInputError(
            f"{where}: field {field!r} must be a mapping with 'position' and "
            f"'orientation', got {value!r}",
            name=field,
            value=value,
        )
    unknown = sorted(str(k) for k in value if k not in ("position", "orientation"))
    if unknown:
        raise InvalidInputError(
            f"{where}: field {field!r} has unknown key(s) {unknown}; expected "
            "['position', 'orientation']",
            name=field,
            value=value,
        )
    p = _xyz(value.get("position", [0.0, 0.0, 0.0]), ("x", "y", "z"), where, f"{field}.position")
    q = _xyz(
        value.get("orientation", [0.0, 0.0, 0.0, 1.0]),
        ("x", "y", "z", "w"),
        where,
        f"{field}.orientation",
    )
    if not np.any(q):
        q = np.array([0.0, 0.0, 0.0, 1.0])  # MoveIt reads an empty quaternion as no rotation
    try:
        x, y, z, w = unit_quaternion(q, f"field '{field}.orientation'")
    except InvalidInputError as exc:
        raise InvalidInputError(
            f"{where}: {exc}", name=f"{field}.orientation", value=value.get("orientation")
        ) from exc
    tf = np.eye(4)
    tf[:3, :3] = [
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ]
    tf[:3, 3] = p
    return tf


def _quaternion(r: NDArray[np.float64]) -> tuple[float, float, float, float]:
    """[x, y, z, w] of a rotation matrix (Shepperd's method: the largest diagonal term first)."""
    t = np.trace(r)
    if t > max(r[0, 0], r[1, 1], r[2, 2]):
        s = 2.0 * np.sqrt(1.0 + t)
        q = [(r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s, s / 4]
    else:
        i = int(np.argmax(np.diag(r)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * np.sqrt(max(1.0 + r[i, i] - r[j, j] - r[k, k], 0.0))
        q = [0.0, 0.0, 0.0, (r[k, j] - r[j, k]) / s]
        q[i] = s / 4
        q[j] = (r[j, i] + r[i, j]) / s
        q[k] = (r[k, i] + r[i, k]) / s
    arr = np.array(q) / np.linalg.norm(q)
    return (float(arr[0]), float(arr[1]), float(arr[2]), float(arr[3]))


def _operation(value: Any, where: str) -> None:
    # A byte in the message: 0 in ROS 1 dumps, b'\x00' or "\0" in ROS 2 ones, or the name.
    if value is None:
        return
    code = value
    if isinstance(value, str):
        text = value.strip().upper()
        names = {v: k for k, v in _OPERATIONS.items()}
        if text in names:
            code = names[text]
        elif text in ("\x00", "B'\\X00'", "0"):
            code = 0
    if isinstance(code, bool) or not isinstance(code, int) or code not in _OPERATIONS:
        raise InvalidInputError(
            f"{where}: field 'operation' is {value!r}; expected ADD (0)",
            name="operation",
            value=value,
        )
    if code != 0:
        raise InvalidInputError(
            f"{where}: field 'operation' is {_OPERATIONS[code]}; a static "
            "scene file only supports ADD (0)",
            name="operation",
            value=value,
        )


def _primitive_type(value: Any, where: str) -> str:
    if isinstance(value, str) and value.strip().upper() in _PRIMITIVES:
        return value.strip().upper()
    if isinstance(value, int) and not isinstance(value, bool) and value in PRIMITIVE_TYPES:
        return PRIMITIVE_TYPES[value]
    valid = [f"{n} ({c})" for c, n in PRIMITIVE_TYPES.items()]
    raise InvalidInputError(
        f"{where}: field 'type' is {value!r}; valid primitive types are {valid}",
        name="type",
        value=value,
    )


def _dimensions(prim: Mapping[str, Any], kind: str, where: str) -> list[float]:
    names = _PRIMITIVES[kind][0]
    value = prim.get("dimensions")
    try:
        arr = np.array(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        arr = np.full(0, np.nan)
    spec = f"{kind} takes {len(names)}: [{', '.join(names)}] [m]"
    # Extra trailing zeros are tolerated: C++ code often sizes the array to 3 for every type.
    if (
        value is None
        or isinstance(value, (str, bytes))
        or arr.size < len(names)
        or np.any(arr[len(names) :] != 0)
        or not np.all(np.isfinite(arr))
    ):
        raise InvalidInputError(
            f"{where}: field 'dimensions' must be finite numbers; {spec}, got {value!r}",
            name="dimensions",
            value=value,
        )
    for k, label in enumerate(names):
        if arr[k] < 0 or (arr[k] == 0 and kind != "SPHERE"):
            need = ">= 0" if kind == "SPHERE" else "> 0"
            raise InvalidInputError(
                f"{where}: field 'dimensions[{k}]' ({label}) must be {need} "
                f"[m], got {arr[k]:g}; {spec}",
                name="dimensions",
                value=value,
            )
    return [float(v) for v in arr[: len(names)]]


def _collision_object(
    entry: Any, where: str, known: Mapping[str, NDArray[np.float64]]
) -> list[Obstacle]:
    if not isinstance(entry, Mapping):
        raise InvalidInputError(
            f"{where} must be a mapping (moveit_msgs/CollisionObject), got {entry!r}",
            name="collision_objects",
            value=entry,
        )
    oid = entry.get("id")
    if not isinstance(oid, str) or not oid:
        raise InvalidInputError(
            f"{where}: field 'id' must be a nonempty string, got {oid!r}", name="id", value=oid
        )
    where = f"{where} ({oid!r})"
    _check_fields(entry, _OBJECT_FIELDS, where)
    _operation(entry.get("operation"), where)
    for key, hint in _UNSUPPORTED.items():
        if not _is_empty(entry.get(key)):
            raise InvalidInputError(
                f"{where}: field {key!r}: {key} in MoveIt scenes are not supported; {hint}",
                name=key,
                value=None,
            )
    frame = _header_frame(entry, where, known) @ _pose(entry.get("pose"), where, "pose")
    prims = entry.get("primitives")
    poses = entry.get("primitive_poses")
    prims = [] if prims is None else prims
    poses = [] if poses is None else poses
    for key, value in (("primitives", prims), ("primitive_poses", poses)):
        if not isinstance(value, list):
            raise InvalidInputError(
                f"{where}: field {key!r} must be a list, got {type(value).__name__}",
                name=key,
                value=value,
            )
    if len(prims) != len(poses):
        raise InvalidInputError(
            f"{where}: field 'primitive_poses' has {len(poses)} poses for "
            f"{len(prims)} primitives; give one pose per primitive",
            name="primitive_poses",
            value=len(poses),
        )
    if not prims:
        raise InvalidInputError(
            f"{where}: field 'primitives' is empty; the object has no shape "
            "(only primitives are supported)",
            name="primitives",
            value=prims,
        )
    out = []
    for k, (prim, pose) in enumerate(zip(prims, poses, strict=True)):
        at = f"{where}.primitives[{k}]"
        if not isinstance(prim, Mapping):
            raise InvalidInputError(
                f"{at} must be a mapping with 'type' and 'dimensions', got {prim!r}",
                name="primitives",
                value=prim,
            )
        _check_fields(prim, ("type", "dimensions"), at)
        if "type" not in prim:
            raise InvalidInputError(f"{at}: missing required field 'type'", name="type", value=None)
        kind = _primitive_type(prim["type"], at)
        size = _PRIMITIVES[kind][1](_dimensions(prim, kind, at))
        tf = frame @ _pose(pose, where, f"primitive_poses[{k}]")
        name = f"{oid}/{k}"
        try:
            out.append(
                Obstacle(
                    name=name,
                    position=tuple(tf[:3, 3]),
                    orientation=_quaternion(tf[:3, :3]),
                    **size,
                )
            )
        except InvalidInputError as exc:
            raise InvalidInputError(f"{at}: {exc}", name=exc.name, value=exc.value) from exc
    return out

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
normalized if its norm is within ``wosmanip._validate.QUATERNION_TOLERANCE`` of 1, else an error.

Each primitive becomes one ``Obstacle`` named ``"<id>/<k>"`` (k = 0, 1, ... within the object),
and each mesh one named ``"<id>/mesh<k>"``: ``meshes`` hold ``shape_msgs/Mesh`` entries
(``vertices`` as points [x, y, z] or {x, y, z} [m], ``triangles`` as [i, j, k] or
{vertex_indices: [i, j, k]}), placed by ``mesh_poses`` like primitives.

Frames. The header frame must be a world frame (``world_frames``), a frame of
``fixed_frame_transforms`` (``geometry_msgs/TransformStamped`` entries: ``child_frame_id`` posed by
``transform`` in the frame of its ``header``, which is the robot's root when absent) or one of
``frames`` (name -> 4x4 world <- frame transform). The robot's root (the world origin of
``load_robot``) is the world frame. MoveIt writes objects without a ``header``: such an object is
posed in the scene's fixed frame, the single ``child_frame_id`` of ``fixed_frame_transforms``, or
the robot's root when the scene names none (with several, the object must name its frame).

The ``allowed_collision_matrix`` (``entry_names``, ``entry_values``: a symmetric matrix of
booleans, true = may touch) becomes ``Scene.allowed_collisions``; robot-link pairs are removed
from the robot's self-collision check next to its SRDF's (``wosmanip.planning.robot_in_scene``).
``robot_state.multi_dof_joint_state`` may hold MoveIt's virtual joint at the identity; any other
transform is an error (re-express the scene in the robot's base frame). Its
``attached_collision_objects`` become ``Scene.attached`` (``AttachedEntry``: held objects, which
a problem attaches to the robot, ``wosmanip.robot.attached``). Planes, octomaps and operations
other than ADD are errors rather than silently dropped obstacles; the rest of ``robot_state``,
colours, padding and the object's ``type``/subframes are ignored.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._validate import unit_quaternion
from ..errors import InvalidInputError
from .scene import Obstacle, Scene, is_moveit_scene, read_yaml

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
    "planes": "use a 'halfspace' obstacle of the wosmanip scene format",
}
_ACM_FIELDS = ("entry_names", "entry_values", "default_entry_names", "default_entry_values")
_TRANSFORM_FIELDS = ("header", "child_frame_id", "transform")
_MULTI_DOF_FIELDS = ("header", "joint_names", "transforms", "twist", "wrench")
#: A virtual-joint transform closer than this to the identity is the identity [m, quaternion].
IDENTITY_TOLERANCE = 1e-9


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
    default_frame: NDArray[np.float64] | None = np.eye(4)
    allowed: frozenset[tuple[str, str]] = frozenset()
    attached: tuple[AttachedEntry, ...] = ()
    if "world" in doc:
        _check_fields(doc, _PLANNING_SCENE_FIELDS, f"{src}: top level")
        attached = _check_robot_state(doc.get("robot_state"), src)
        fixed = _fixed_frames(doc.get("fixed_frame_transforms"), src, known)
        known.update(fixed)
        if len(fixed) == 1:
            default_frame = next(iter(fixed.values()))
        elif len(fixed) > 1:
            default_frame = None  # ambiguous: every object must name its frame
        allowed = _allowed_collisions(doc.get("allowed_collision_matrix"), src)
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
                f"{src}: world.octomap holds an octomap; octomaps are not read (Coal's "
                "bindings cannot load one): export its occupied voxel centres as points (.ply, "
                ".pcd or .npy) and give them as a 'points' obstacle with point_radius = half "
                "the voxel diagonal (resolution * 0.866), or as collision objects",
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
        obstacles += _collision_object(entry, f"{src}: {where}[{i}]", known, default_frame)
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
            allowed_collisions=allowed,
            attached=attached,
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


def _check_robot_state(state: Any, src: str) -> tuple[AttachedEntry, ...]:
    """The robot state's attached objects, after checking its virtual joint."""
    if not isinstance(state, Mapping):
        return ()
    check_virtual_joints(state.get("multi_dof_joint_state"), f"{src}: robot_state")
    return attached_collision_objects(
        state.get("attached_collision_objects"), f"{src}: robot_state"
    )


def check_virtual_joints(state: Any, where: str) -> None:
    """Accept a ``sensor_msgs/MultiDOFJointState`` only if every transform is the identity.

    MoveIt writes its virtual joint (the robot's base in the world) there; at the identity the
    robot's root is the world frame, which is what wosmanip plans in.

    Raises:
        InvalidInputError: a malformed state, or a joint whose transform is not the identity
            (named, with the transform), which a fixed-base robot cannot take.
    """
    if _is_empty(state):
        return
    where = f"{where}.multi_dof_joint_state"
    if not isinstance(state, Mapping):
        raise InvalidInputError(
            f"{where} must be a mapping (sensor_msgs/MultiDOFJointState), got {state!r}",
            name="multi_dof_joint_state",
            value=state,
        )
    _check_fields(state, _MULTI_DOF_FIELDS, where)
    names = state.get("joint_names") or []
    transforms = state.get("transforms") or []
    if (
        not isinstance(names, list)
        or not isinstance(transforms, list)
        or len(names) != len(transforms)
    ):
        raise InvalidInputError(
            f"{where}: fields 'joint_names' and 'transforms' must be lists of the same length, "
            f"got {names!r} and {transforms!r}",
            name="multi_dof_joint_state",
            value=state,
        )
    for name, tf in zip(names, transforms, strict=True):
        at = f"{where} ({name!r})"
        if not isinstance(tf, Mapping):
            raise InvalidInputError(
                f"{at}: a transform must be a mapping with 'translation' and 'rotation', "
                f"got {tf!r}",
                name="multi_dof_joint_state",
                value=tf,
            )
        matrix = _transform(tf, at, "transforms")
        if not np.allclose(matrix, np.eye(4), rtol=0.0, atol=IDENTITY_TOLERANCE):
            t = matrix[:3, 3].round(6).tolist()
            r = [round(v, 6) for v in _quaternion(matrix[:3, :3])]
            raise InvalidInputError(
                f"{at}: joint {name!r} has transform translation {t}, rotation {r}; only the "
                "identity is supported (the robot's base is the world frame): re-express the "
                "scene in the robot's base frame",
                name="multi_dof_joint_state",
                value=tf,
            )


def _transform(value: Mapping[str, Any], where: str, field: str) -> NDArray[np.float64]:
    """A geometry_msgs/Transform ({translation, rotation}) as a (4, 4) matrix."""
    unknown = sorted(str(k) for k in value if k not in ("translation", "rotation"))
    if unknown:
        raise InvalidInputError(
            f"{where}: field {field!r} has unknown key(s) {unknown}; expected "
            "['translation', 'rotation']",
            name=field,
            value=value,
        )
    return _pose(
        {
            "position": value.get("translation", [0.0, 0.0, 0.0]),
            "orientation": value.get("rotation", [0.0, 0.0, 0.0, 1.0]),
        },
        where,
        field,
    )


def _fixed_frames(
    value: Any, src: str, known: Mapping[str, NDArray[np.float64]]
) -> dict[str, NDArray[np.float64]]:
    """``fixed_frame_transforms``: child frame name -> (4, 4) world <- child transform."""
    if _is_empty(value):
        return {}
    where = f"{src}: fixed_frame_transforms"
    if not isinstance(value, list):
        raise InvalidInputError(
            f"{where} must be a list of geometry_msgs/TransformStamped, got {value!r}",
            name="fixed_frame_transforms",
            value=value,
        )
    out: dict[str, NDArray[np.float64]] = {}
    for i, entry in enumerate(value):
        at = f"{where}[{i}]"
        if not isinstance(entry, Mapping):
            raise InvalidInputError(
                f"{at} must be a mapping with 'child_frame_id' and 'transform', got {entry!r}",
                name="fixed_frame_transforms",
                value=entry,
            )
        _check_fields(entry, _TRANSFORM_FIELDS, at)
        child = entry.get("child_frame_id")
        if not isinstance(child, str) or not child.strip("/"):
            raise InvalidInputError(
                f"{at}: field 'child_frame_id' must name a frame, got {child!r}",
                name="child_frame_id",
                value=child,
            )
        tf = entry.get("transform") or {}
        if not isinstance(tf, Mapping):
            raise InvalidInputError(
                f"{at}: field 'transform' must be a mapping with 'translation' and 'rotation', "
                f"got {tf!r}",
                name="transform",
                value=tf,
            )
        parent = np.eye(4)
        header = entry.get("header")
        frame = header.get("frame_id") if isinstance(header, Mapping) else None
        if isinstance(frame, str) and frame.strip("/"):
            parent = _header_frame(entry, at, {**known, **out}, None)
        out[child.lstrip("/")] = parent @ _transform(tf, at, "transform")
    return out


def _allowed_collisions(value: Any, src: str) -> frozenset[tuple[str, str]]:
    """Pairs allowed to touch by a ``moveit_msgs/AllowedCollisionMatrix``."""
    if _is_empty(value):
        return frozenset()
    where = f"{src}: allowed_collision_matrix"
    if not isinstance(value, Mapping):
        raise InvalidInputError(
            f"{where} must be a mapping with 'entry_names' and 'entry_values', got {value!r}",
            name="allowed_collision_matrix",
            value=value,
        )
    _check_fields(value, _ACM_FIELDS, where)
    names = value.get("entry_names") or []
    rows = value.get("entry_values") or []
    if not isinstance(names, list) or not all(isinstance(n, str) and n for n in names):
        raise InvalidInputError(
            f"{where}: field 'entry_names' must be a list of names, got {names!r}",
            name="entry_names",
            value=names,
        )
    pairs = set()
    square = isinstance(rows, list) and len(rows) == len(names)
    for i, row in enumerate(rows if square else []):
        enabled = row.get("enabled") if isinstance(row, Mapping) else row  # ROS 2 dumps wrap rows
        if not isinstance(enabled, list) or len(enabled) != len(names):
            square = False
            break
        for j, flag in enumerate(enabled):
            if not isinstance(flag, bool):
                raise InvalidInputError(
                    f"{where}: entry_values[{i}][{j}] must be true or false, got {flag!r}",
                    name="entry_values",
                    value=flag,
                )
            if flag and i != j:
                pairs.add((min(names[i], names[j]), max(names[i], names[j])))
    if not square:
        raise InvalidInputError(
            f"{where}: field 'entry_values' must be a {len(names)} x {len(names)} matrix of "
            "booleans (one row per entry name)",
            name="entry_values",
            value=rows,
        )
    defaults = value.get("default_entry_values") or []
    if any(bool(v) for v in defaults):
        raise InvalidInputError(
            f"{where}: default_entry_values allow collisions for "
            f"{value.get('default_entry_names')!r} with everything; only explicit pairs are "
            "supported",
            name="default_entry_values",
            value=defaults,
        )
    return frozenset(pairs)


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
    entry: Mapping[str, Any],
    where: str,
    known: Mapping[str, NDArray[np.float64]],
    default: NDArray[np.float64] | None,
) -> NDArray[np.float64]:
    """World <- header frame; ``default`` (the scene's fixed frame) when there is no header."""
    header = entry.get("header")
    frame = header.get("frame_id") if isinstance(header, Mapping) else None
    if (frame is None or frame == "") and default is not None:
        return default
    if not isinstance(frame, str) or not frame.strip("/"):
        raise InvalidInputError(
            f"{where}: field 'header.frame_id' must name the frame of the "
            f"poses (one of {sorted(known)}), got {frame!r}"
            + (
                "; the scene's fixed_frame_transforms name several frames, so an object "
                "without a header has no default frame"
                if default is None and (frame is None or frame == "")
                else ""
            ),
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
    entry: Any,
    where: str,
    known: Mapping[str, NDArray[np.float64]],
    default_frame: NDArray[np.float64] | None = None,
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
    frame = _header_frame(entry, where, known, default_frame) @ _pose(
        entry.get("pose"), where, "pose"
    )
    prims, poses = _shapes_and_poses(entry, "primitives", "primitive_poses", where)
    meshes, mesh_poses = _shapes_and_poses(entry, "meshes", "mesh_poses", where)
    if not prims and not meshes:
        raise InvalidInputError(
            f"{where}: field 'primitives' is empty; the object has no shape "
            "(give primitives or meshes)",
            name="primitives",
            value=prims,
        )
    out = []
    for k, (mesh, pose) in enumerate(zip(meshes, mesh_poses, strict=True)):
        tf = frame @ _pose(pose, where, f"mesh_poses[{k}]")
        out.append(_mesh_obstacle(mesh, tf, f"{oid}/mesh{k}", f"{where}.meshes[{k}]"))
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


def _shapes_and_poses(
    entry: Mapping[str, Any], shapes_key: str, poses_key: str, where: str
) -> tuple[list[Any], list[Any]]:
    shapes = entry.get(shapes_key)
    poses = entry.get(poses_key)
    shapes = [] if shapes is None else shapes
    poses = [] if poses is None else poses
    for key, value in ((shapes_key, shapes), (poses_key, poses)):
        if not isinstance(value, list):
            raise InvalidInputError(
                f"{where}: field {key!r} must be a list, got {type(value).__name__}",
                name=key,
                value=value,
            )
    if len(shapes) != len(poses):
        raise InvalidInputError(
            f"{where}: field {poses_key!r} has {len(poses)} poses for "
            f"{len(shapes)} {shapes_key}; give one pose per entry of {shapes_key!r}",
            name=poses_key,
            value=len(poses),
        )
    return shapes, poses


def _mesh_obstacle(mesh: Any, tf: NDArray[np.float64], name: str, where: str) -> Obstacle:
    """A ``shape_msgs/Mesh`` at world pose ``tf`` as a mesh obstacle with inline arrays."""
    if not isinstance(mesh, Mapping):
        raise InvalidInputError(
            f"{where} must be a mapping with 'vertices' and 'triangles' (shape_msgs/Mesh), "
            f"got {mesh!r}",
            name="meshes",
            value=mesh,
        )
    _check_fields(mesh, ("vertices", "triangles"), where)
    raw_vertices = mesh.get("vertices") or []
    vertices = [
        _xyz(v, ("x", "y", "z"), where, f"vertices[{i}]") for i, v in enumerate(raw_vertices)
    ]
    triangles = []
    for i, t in enumerate(mesh.get("triangles") or []):
        if isinstance(t, Mapping):
            _check_fields(t, ("vertex_indices",), f"{where}.triangles[{i}]")
            t = t.get("vertex_indices")
        triangles.append(t)
    try:
        return Obstacle(
            name=name,
            type="mesh",
            position=tuple(tf[:3, 3]),
            orientation=_quaternion(tf[:3, :3]),
            mesh_vertices=tuple(tuple(v) for v in vertices) if vertices else None,
            mesh_triangles=tuple(tuple(t) if isinstance(t, list) else t for t in triangles),
        )
    except InvalidInputError as exc:
        raise InvalidInputError(f"{where}: {exc}", name=exc.name, value=exc.value) from exc


# ------------------------------------------------------------------------- attached objects
_ATTACHED_FIELDS = ("link_name", "object", "touch_links", "detach_posture", "weight")


@dataclass(frozen=True)
class AttachedEntry:
    """A ``moveit_msgs/AttachedCollisionObject`` as read, before it meets a robot
    (``wosmanip.robot.attached.resolve_attached`` turns it into an ``AttachedObject``).

    Attributes:
        name: the object's id.
        link: the link that holds it (``link_name``).
        frame: the frame its poses are given in (``object.header.frame_id``; the link when
            empty, as MoveIt takes it).
        shapes: its shapes, posed in ``frame`` [m].
        touch_links: links it may touch besides ``link``.
    """

    name: str
    link: str
    frame: str
    shapes: tuple[Obstacle, ...]
    touch_links: tuple[str, ...] = ()


def attached_collision_objects(value: Any, where: str) -> tuple[AttachedEntry, ...]:
    """The ``attached_collision_objects`` list of a ``RobotState``.

    Raises:
        InvalidInputError: a malformed entry (named), an empty ``link_name``, an object with
            no shape, or a ``touch_links`` that is not a list of names.
    """
    if _is_empty(value):
        return ()
    if not isinstance(value, list):
        raise InvalidInputError(
            f"{where}: field 'attached_collision_objects' must be a list, got "
            f"{type(value).__name__}",
            name="attached_collision_objects",
            value=value,
        )
    out = []
    for i, entry in enumerate(value):
        at = f"{where}.attached_collision_objects[{i}]"
        if not isinstance(entry, Mapping):
            raise InvalidInputError(
                f"{at} must be a mapping (moveit_msgs/AttachedCollisionObject), got {entry!r}",
                name="attached_collision_objects",
                value=entry,
            )
        _check_fields(entry, _ATTACHED_FIELDS, at)
        link = entry.get("link_name")
        if not isinstance(link, str) or not link.strip("/"):
            raise InvalidInputError(
                f"{at}: field 'link_name' must name the link that holds the object, got {link!r}",
                name="link_name",
                value=link,
            )
        link = link.lstrip("/")
        touch = entry.get("touch_links") or []
        if not isinstance(touch, list) or not all(isinstance(t, str) and t for t in touch):
            raise InvalidInputError(
                f"{at}: field 'touch_links' must be a list of link names, got {touch!r}",
                name="touch_links",
                value=touch,
            )
        obj = entry.get("object")
        if not isinstance(obj, Mapping):
            raise InvalidInputError(
                f"{at}: field 'object' must be a mapping (moveit_msgs/CollisionObject: id, "
                f"primitives and their poses), got {obj!r}",
                name="object",
                value=obj,
            )
        header = obj.get("header")
        frame = header.get("frame_id") if isinstance(header, Mapping) else None
        frame = link if not isinstance(frame, str) or not frame.strip("/") else frame.lstrip("/")
        shapes = _collision_object(obj, f"{at}.object", {frame: np.eye(4)}, np.eye(4))
        out.append(AttachedEntry(name=str(obj["id"]), link=link, frame=frame,
                                 shapes=tuple(shapes),
                                 touch_links=tuple(t.lstrip("/") for t in touch)))  # fmt: skip
    names = [a.name for a in out]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise InvalidInputError(
            f"{where}: attached object ids must be unique, repeated: {dup}",
            name="attached_collision_objects",
            value=dup,
        )
    return tuple(out)

"""Static task-space scenes: obstacles read from a small YAML format and turned into Coal objects.

The format (version 1) is documented in ``robots/rr_scene.yaml``::

    name: my_scene               # optional
    description: free text       # optional
    obstacles:
      - name: point
        type: sphere             # sphere | box | capsule | cylinder
        radius: 0.0              # size fields depend on the type, lengths in [m]
        position: [0.0, 1.3, 0.0]
        orientation: [0, 0, 0, 1]  # quaternion [x, y, z, w], optional

Obstacle types are dispatched through ``OBSTACLE_TYPES`` (type name -> parser and Coal builder), so
that a new type (half-space, mesh, ...) is one more table entry rather than another branch.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import coal
import numpy as np
import yaml
from numpy.typing import NDArray

from ..errors import InvalidInputError

__all__ = ["OBSTACLE_TYPES", "Obstacle", "ObstacleType", "Scene", "load_scene"]

_POSE_FIELDS = ("name", "type", "position", "orientation")
_TOP_LEVEL_FIELDS = ("name", "description", "obstacles")


@dataclass(frozen=True)
class Obstacle:
    """One static obstacle: a Coal primitive at a pose in the world frame.

    Only the size fields of its type are set; the others stay None.

    Attributes:
        name: unique name within the scene.
        type: a key of ``OBSTACLE_TYPES``.
        position: (3,) position of the shape's centre [m].
        orientation: (4,) unit quaternion [x, y, z, w].
        radius: sphere, capsule or cylinder radius [m].
        half_extents: (3,) box half side lengths [m].
        length: full length of the capsule or cylinder axis, along its local z [m].
    """

    name: str
    type: str
    position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    orientation: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)
    radius: float | None = None
    half_extents: tuple[float, float, float] | None = None
    length: float | None = None

    def __post_init__(self) -> None:
        if self.type not in OBSTACLE_TYPES:
            raise InvalidInputError(
                f"obstacle {self.name!r}: unknown type {self.type!r}; valid types are "
                f"{sorted(OBSTACLE_TYPES)}", name="type", value=self.type)  # fmt: skip
        object.__setattr__(self, "position", _vector(self.position, 3, f"{self.name}.position"))
        q = _vector(self.orientation, 4, f"{self.name}.orientation")
        norm = float(np.linalg.norm(q))
        if not norm > 1e-12:
            raise InvalidInputError(f"obstacle {self.name!r}: orientation must be a nonzero "
                                    f"quaternion [x, y, z, w], got {list(q)}",
                                    name="orientation", value=self.orientation)  # fmt: skip
        object.__setattr__(self, "orientation", tuple(float(v) / norm for v in q))
        # Direct construction gets the same size checks as a file entry: one validation path.
        spec = OBSTACLE_TYPES[self.type]
        where = f"obstacle {self.name!r}"
        sizes = ("radius", "half_extents", "length")
        extra = [k for k in sizes if k not in spec.attributes and getattr(self, k) is not None]
        missing = [k for k in spec.attributes if getattr(self, k) is None]
        if extra or missing:
            raise InvalidInputError(f"{where}: type {self.type!r} takes the size fields "
                                    f"{list(spec.attributes)}; missing {missing}, not allowed "
                                    f"{extra}", name=(missing or extra)[0], value=None)  # fmt: skip
        for key, value in spec.parse({k: getattr(self, k) for k in spec.attributes},
                                     where).items():  # fmt: skip
            object.__setattr__(self, key, value)

    @property
    def rotation(self) -> NDArray[np.float64]:
        """(3, 3) rotation matrix of the orientation quaternion."""
        x, y, z, w = self.orientation
        return np.array([
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ])  # fmt: skip

    def transform(self) -> coal.Transform3s:
        """The pose as a Coal transform (world <- obstacle)."""
        return coal.Transform3s(self.rotation, np.array(self.position, dtype=float))

    def geometry(self) -> coal.CollisionGeometry:
        """A new Coal geometry of this obstacle, in its own frame."""
        return OBSTACLE_TYPES[self.type].build(self)

    def collision_object(self) -> coal.CollisionObject:
        """A Coal collision object: the geometry placed at the pose."""
        return coal.CollisionObject(self.geometry(), self.transform())


@dataclass(frozen=True)
class ObstacleType:
    """How one obstacle type is read and built.

    Attributes:
        attributes: the ``Obstacle`` size attributes this type sets (the others stay None).
        fields: the size fields of a file entry, besides name/type/position/orientation.
        required: groups of alternatives, one of each group must be present (e.g. half_extents
            or size).
        parse: (entry, where) -> keyword arguments of ``Obstacle`` for the size; ``where`` names
            the file and entry for error messages.
        build: Obstacle -> Coal geometry.
    """

    attributes: tuple[str, ...]
    fields: tuple[str, ...]
    required: tuple[tuple[str, ...], ...]
    parse: Callable[[Mapping[str, Any], str], dict[str, Any]]
    build: Callable[[Obstacle], coal.CollisionGeometry]


def _number(entry: Mapping[str, Any], key: str, where: str, *, minimum: float = 0.0,
            strict: bool = False) -> float:  # fmt: skip
    value = entry[key]
    try:
        v = float(value)
    except (TypeError, ValueError):
        v = float("nan")
    if isinstance(value, bool) or not np.isfinite(v) or v < minimum or (strict and v == minimum):
        need = f"> {minimum}" if strict else f">= {minimum}"
        raise InvalidInputError(f"{where}: field {key!r} must be a finite number {need} [m], got "
                                f"{value!r}", name=key, value=value)  # fmt: skip
    return v


def _triple(entry: Mapping[str, Any], key: str, where: str) -> tuple[float, float, float]:
    value = entry[key]
    try:
        arr = np.array(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        arr = np.full(0, np.nan)
    if arr.shape != (3,) or not np.all(np.isfinite(arr)) or np.any(arr <= 0):
        raise InvalidInputError(f"{where}: field {key!r} must be a list of 3 finite numbers > 0 "
                                f"[m], got {value!r}", name=key, value=value)  # fmt: skip
    return (float(arr[0]), float(arr[1]), float(arr[2]))


def _parse_sphere(entry: Mapping[str, Any], where: str) -> dict[str, Any]:
    return {"radius": _number(entry, "radius", where)}


def _parse_box(entry: Mapping[str, Any], where: str) -> dict[str, Any]:
    if "half_extents" in entry and "size" in entry:
        raise InvalidInputError(f"{where}: give either 'half_extents' or 'size' for a box, not "
                                "both", name="size", value=entry["size"])  # fmt: skip
    if "half_extents" in entry:
        return {"half_extents": _triple(entry, "half_extents", where)}
    sx, sy, sz = _triple(entry, "size", where)
    return {"half_extents": (0.5 * sx, 0.5 * sy, 0.5 * sz)}


def _parse_capsule(entry: Mapping[str, Any], where: str) -> dict[str, Any]:
    return {"radius": _number(entry, "radius", where),
            "length": _number(entry, "length", where, strict=True)}  # fmt: skip


def _parse_cylinder(entry: Mapping[str, Any], where: str) -> dict[str, Any]:
    # A segment obstacle is a capsule of radius 0; a cylinder needs a real radius to be one.
    return {"radius": _number(entry, "radius", where, strict=True),
            "length": _number(entry, "length", where, strict=True)}  # fmt: skip


#: Obstacle type name -> how to read and build it. A later format adds entries, not branches.
OBSTACLE_TYPES: dict[str, ObstacleType] = {
    "sphere": ObstacleType(
        ("radius",), ("radius",), (("radius",),), _parse_sphere, lambda o: coal.Sphere(o.radius)
    ),
    "box": ObstacleType(
        ("half_extents",),
        ("half_extents", "size"),
        (("half_extents", "size"),),
        _parse_box,
        lambda o: coal.Box(*(2.0 * h for h in o.half_extents)),
    ),
    "capsule": ObstacleType(
        ("radius", "length"),
        ("radius", "length"),
        (("radius",), ("length",)),
        _parse_capsule,
        lambda o: coal.Capsule(o.radius, o.length),
    ),
    "cylinder": ObstacleType(
        ("radius", "length"),
        ("radius", "length"),
        (("radius",), ("length",)),
        _parse_cylinder,
        lambda o: coal.Cylinder(o.radius, o.length),
    ),
}


@dataclass(frozen=True)
class Scene:
    """A static scene: a tuple of obstacles in the world frame.

    Attributes:
        obstacles: the obstacles, names unique.
        name: scene name.
        source: the file it was read from, if any.
    """

    obstacles: tuple[Obstacle, ...]
    name: str = "scene"
    source: Path | None = None

    def __post_init__(self) -> None:
        obstacles = tuple(self.obstacles)
        names = [o.name for o in obstacles]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise InvalidInputError(f"scene {self.name!r}: obstacle names must be unique, "
                                    f"repeated: {dup}", name="obstacles", value=dup)  # fmt: skip
        object.__setattr__(self, "obstacles", obstacles)

    def __len__(self) -> int:
        return len(self.obstacles)

    def collision_objects(self) -> list[coal.CollisionObject]:
        """One Coal collision object per obstacle, in order."""
        return [o.collision_object() for o in self.obstacles]

    def geometries(self) -> list[tuple[coal.CollisionGeometry, coal.Transform3s]]:
        """(geometry, world transform) per obstacle, in order: the form ``coal.distance`` takes."""
        return [(o.geometry(), o.transform()) for o in self.obstacles]

    def spheres(self) -> NDArray[np.float64]:
        """Centres and radii of an all-sphere scene, shape (k, 4): [x, y, z, radius] [m].

        Raises:
            InvalidInputError: if an obstacle is not a sphere (the fast planar distance needs
                spheres or points).
        """
        bad = [o.name for o in self.obstacles if o.type != "sphere"]
        if bad:
            raise InvalidInputError(f"scene {self.name!r}: obstacles {bad} are not spheres; only "
                                    "sphere (or point) obstacles have a sphere form",
                                    name="obstacles", value=bad)  # fmt: skip
        return np.array([[*o.position, o.radius] for o in self.obstacles],
                        dtype=float).reshape(-1, 4)  # fmt: skip


def _vector(value: Any, n: int, name: str) -> tuple[float, ...]:
    try:
        arr = np.array(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        arr = np.full(0, np.nan)
    if arr.shape != (n,) or not np.all(np.isfinite(arr)):
        raise InvalidInputError(f"{name} must be a list of {n} finite numbers, got {value!r}",
                                name=name, value=value)  # fmt: skip
    return tuple(float(v) for v in arr)


def _parse_obstacle(entry: Any, index: int, source: str) -> Obstacle:
    where = f"{source}: obstacles[{index}]"
    if not isinstance(entry, Mapping):
        raise InvalidInputError(f"{where} must be a mapping with 'name', 'type', size fields "
                                f"and 'position', got {entry!r}", name="obstacles",
                                value=entry)  # fmt: skip
    for key in ("name", "type"):
        if key not in entry:
            raise InvalidInputError(f"{where}: missing required field {key!r}", name=key,
                                    value=None)  # fmt: skip
    name = entry["name"]
    if not isinstance(name, str) or not name:
        raise InvalidInputError(f"{where}: field 'name' must be a nonempty string, got {name!r}",
                                name="name", value=name)  # fmt: skip
    where = f"{source}: obstacles[{index}] ({name!r})"
    kind = entry["type"]
    spec = OBSTACLE_TYPES.get(kind) if isinstance(kind, str) else None
    if spec is None:
        raise InvalidInputError(f"{where}: field 'type' is {kind!r}; valid types are "
                                f"{sorted(OBSTACLE_TYPES)}", name="type", value=kind)  # fmt: skip
    allowed = set(_POSE_FIELDS) | set(spec.fields)
    unknown = sorted(str(k) for k in entry if k not in allowed)
    if unknown:
        raise InvalidInputError(f"{where}: unknown field(s) {unknown} for type {kind!r}; allowed "
                                f"fields are {sorted(allowed)}", name=unknown[0],
                                value=entry[unknown[0]])  # fmt: skip
    for group in spec.required:
        if not any(k in entry for k in group):
            need = " or ".join(repr(k) for k in group)
            raise InvalidInputError(f"{where}: missing required field {need} for type {kind!r}",
                                    name=group[0], value=None)  # fmt: skip
    if "position" not in entry:
        raise InvalidInputError(f"{where}: missing required field 'position' ([x, y, z] in m)",
                                name="position", value=None)  # fmt: skip
    size = spec.parse(entry, where)
    pose: dict[str, Any] = {}
    for key, n in (("position", 3), ("orientation", 4)):
        if key in entry:
            try:
                pose[key] = _vector(entry[key], n, key)
            except InvalidInputError as exc:
                raise InvalidInputError(f"{where}: field {key!r}: {exc}", name=key,
                                        value=entry[key]) from exc  # fmt: skip
    try:
        return Obstacle(name=name, type=kind, **pose, **size)
    except InvalidInputError as exc:
        raise InvalidInputError(f"{where}: {exc}", name=exc.name, value=exc.value) from exc


def load_scene(path: str | Path) -> Scene:
    """Read a scene file in the wosmanip YAML format (see the module docstring).

    Args:
        path: the YAML file.

    Returns:
        The scene; its name is the file's ``name`` field, else the file stem.

    Raises:
        InvalidInputError: the file cannot be read, is not valid YAML, or an entry is malformed;
            the message names the file, the entry and the field.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise InvalidInputError(f"cannot read scene file {str(path)!r}: {exc}", name="path",
                                value=str(path)) from exc  # fmt: skip
    try:
        doc = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        at = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        problem = getattr(exc, "problem", None) or str(exc)
        raise InvalidInputError(f"{path}: invalid YAML{at}: {problem}", name="path",
                                value=str(path)) from exc  # fmt: skip
    if not isinstance(doc, Mapping):
        raise InvalidInputError(f"{path}: a scene file must be a mapping with an 'obstacles' "
                                f"list, got {type(doc).__name__}", name="obstacles",
                                value=doc)  # fmt: skip
    unknown = sorted(str(k) for k in doc if k not in _TOP_LEVEL_FIELDS)
    if unknown:
        raise InvalidInputError(f"{path}: unknown top-level field(s) {unknown}; allowed fields are "
                                f"{list(_TOP_LEVEL_FIELDS)}", name=unknown[0],
                                value=doc[unknown[0]])  # fmt: skip
    if "obstacles" not in doc:
        raise InvalidInputError(f"{path}: missing required field 'obstacles' (a list, may be "
                                "empty)", name="obstacles", value=None)  # fmt: skip
    entries = doc["obstacles"]
    if entries is None:
        entries = []
    if not isinstance(entries, list):
        raise InvalidInputError(f"{path}: field 'obstacles' must be a list, got "
                                f"{type(entries).__name__}", name="obstacles",
                                value=entries)  # fmt: skip
    obstacles = tuple(_parse_obstacle(e, i, str(path)) for i, e in enumerate(entries))
    name = doc.get("name", path.stem)
    if not isinstance(name, str):
        raise InvalidInputError(f"{path}: field 'name' must be a string, got {name!r}",
                                name="name", value=name)  # fmt: skip
    try:
        return Scene(obstacles=obstacles, name=name, source=path)
    except InvalidInputError as exc:
        raise InvalidInputError(f"{path}: {exc}", name=exc.name, value=exc.value) from exc

"""Static task-space scenes: obstacles read from a small YAML format and turned into Coal objects.

The format (version 1) is documented in ``robots/rr_scene.yaml``::

    name: my_scene               # optional
    description: free text       # optional
    obstacles:
      - name: point
        type: sphere             # sphere | box | capsule | cylinder | cone | halfspace | mesh | points
        radius: 0.0              # size fields depend on the type, lengths in [m]
        position: [0.0, 1.3, 0.0]
        orientation: [0, 0, 0, 1]  # quaternion [x, y, z, w], optional

Size fields by type (all in the obstacle's own frame, which ``position``/``orientation`` place):

- ``sphere``: ``radius`` >= 0 (a point is a sphere of radius 0);
- ``box``: ``half_extents`` [hx, hy, hz] > 0 or ``size`` [sx, sy, sz] > 0 (full sides);
- ``capsule``: ``radius`` >= 0, ``length`` > 0 (full length of the axis segment, local z);
- ``cylinder``: ``radius`` > 0, ``length`` > 0 (full height, local z, centred);
- ``cone``: ``radius`` > 0 (base), ``length`` > 0 (full height, local z): the base disk lies at
  z = -length/2 and the apex at z = +length/2 (Coal's and MoveIt's convention);
- ``halfspace``: ``normal`` [nx, ny, nz] (nonzero) and ``offset`` d (optional, 0 by default):
  the points x of the obstacle frame with n·x <= d are *inside* the obstacle (Coal's
  ``Halfspace`` convention). n and d are divided by |n|, which keeps the set. A floor below
  z = 0 is ``normal: [0, 0, 1]`` at ``position: [0, 0, 0]``;
- ``mesh``: ``file`` (an STL, OBJ, DAE, ... file read by Coal's assimp loader; a relative path is
  relative to the YAML file) or, inline, ``vertices`` [[x, y, z], ...] [m] with ``triangles``
  [[i, j, k], ...] (indices into ``vertices``, at least one triangle); ``scale`` [sx, sy, sz] > 0
  (optional, [1, 1, 1]) applied to the vertices in the mesh frame, ``convex`` (optional, false):
  false measures the mesh as Coal does, a triangle soup (a robot link wholly inside a closed mesh
  reads as a positive distance); true uses the convex hull of the vertices, a solid with signed
  distances (conservative for a concave mesh).
- ``points``: a point cloud, the union of balls of radius ``point_radius`` (optional, >= 0 [m],
  0 by default: the points themselves) centred on its points, given in the obstacle frame:
  ``file`` (``.npy`` (N, 3), ASCII or binary little-endian ``.ply``, ASCII or binary ``.pcd``;
  relative to the YAML file) or, inline, ``points`` [[x, y, z], ...] [m]. Every point must be
  finite and there must be at least one (``wosmanip.scene.points``).

Obstacle types are dispatched through ``OBSTACLE_TYPES`` (type name -> parser and Coal builder), so
that a new type is one more table entry rather than another branch. ``load_scene`` also reads
MoveIt planning-scene YAML files (see ``wosmanip.scene.moveit``), told apart by their top-level
``world`` or ``collision_objects`` field.
"""

from __future__ import annotations

import dataclasses
import functools
import itertools
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import coal
import numpy as np
import yaml
from numpy.typing import NDArray

from .._validate import finite_numbers, readable_file, unit_quaternion
from ..errors import InvalidInputError
from .points import PointCloud, as_point_cloud, read_point_file

__all__ = [
    "OBSTACLE_TYPES",
    "Obstacle",
    "ObstacleType",
    "Scene",
    "is_moveit_scene",
    "read_yaml",
    "scene_from_dict",
]

_POSE_FIELDS = ("name", "type", "position", "orientation")
_TOP_LEVEL_FIELDS = ("name", "description", "obstacles")
#: The size attributes of ``Obstacle``; each type sets some of them, the others stay None.
_SIZE_ATTRIBUTES = (
    "radius",
    "half_extents",
    "length",
    "normal",
    "offset",
    "file",
    "scale",
    "convex",
    "mesh_vertices",
    "mesh_triangles",
    "cloud",
    "point_radius",
)


@dataclass(frozen=True)
class Obstacle:
    """One static obstacle: a Coal shape at a pose in the world frame.

    Only the size fields of its type are set; the others stay None.

    Attributes:
        name: unique name within the scene.
        type: a key of ``OBSTACLE_TYPES``.
        position: (3,) position of the shape's frame (its centre for the primitives) [m].
        orientation: (4,) unit quaternion [x, y, z, w].
        radius: sphere, capsule, cylinder or cone (base) radius [m].
        half_extents: (3,) box half side lengths [m].
        length: full length of the capsule, cylinder or cone axis, along its local z [m].
        normal: (3,) unit normal n of a halfspace, in the obstacle frame.
        offset: halfspace offset d [m]: the obstacle is {x : n·x <= d} in the obstacle frame.
        file: mesh file, an absolute path (a relative one given in code is taken from the
            working directory, one in a scene file from the file's folder).
        scale: (3,) per-axis scale of the mesh vertices.
        convex: mesh measured as its convex hull (a solid) rather than as its triangles.
        mesh_vertices: inline mesh vertices in the obstacle frame, ((x, y, z), ...) [m]
            (unscaled), instead of ``file``.
        mesh_triangles: inline mesh triangles, ((i, j, k), ...) indices into ``mesh_vertices``.
        cloud: inline points of a ``points`` obstacle, in the obstacle frame [m] (an (N, 3)
            array is accepted and checked), instead of ``file``.
        point_radius: radius of the ball around each point of a ``points`` obstacle [m].
    """

    name: str
    type: str
    position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    orientation: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)
    radius: float | None = None
    half_extents: tuple[float, float, float] | None = None
    length: float | None = None
    normal: tuple[float, float, float] | None = None
    offset: float | None = None
    file: str | None = None
    scale: tuple[float, float, float] | None = None
    convex: bool | None = None
    mesh_vertices: tuple[tuple[float, float, float], ...] | None = None
    mesh_triangles: tuple[tuple[int, int, int], ...] | None = None
    cloud: PointCloud | None = None
    point_radius: float | None = None

    def __post_init__(self) -> None:
        if self.type not in OBSTACLE_TYPES:
            raise InvalidInputError(
                f"obstacle {self.name!r}: unknown type {self.type!r}; valid types are "
                f"{sorted(OBSTACLE_TYPES)}",
                name="type",
                value=self.type,
            )
        object.__setattr__(
            self, "position", finite_numbers(self.position, 3, f"{self.name}.position")
        )
        try:
            q = unit_quaternion(self.orientation, f"{self.name}.orientation")
        except InvalidInputError as exc:
            raise InvalidInputError(
                f"obstacle {self.name!r}: {exc}", name="orientation", value=self.orientation
            ) from exc
        object.__setattr__(self, "orientation", q)
        # Direct construction gets the same size checks as a file entry: one validation path.
        spec = OBSTACLE_TYPES[self.type]
        where = f"obstacle {self.name!r}"
        extra = [
            k for k in _SIZE_ATTRIBUTES if k not in spec.attributes and getattr(self, k) is not None
        ]
        missing = [
            k for k in spec.attributes if getattr(self, k) is None and k not in spec.optional
        ]
        if extra or missing:
            raise InvalidInputError(
                f"{where}: type {self.type!r} takes the size fields "
                f"{list(spec.attributes)}; missing {missing}, not allowed "
                f"{extra}",
                name=(missing or extra)[0],
                value=None,
            )
        given = {k: getattr(self, k) for k in spec.attributes if getattr(self, k) is not None}
        for key, value in spec.parse(given, where).items():
            object.__setattr__(self, key, value)

    @property
    def rotation(self) -> NDArray[np.float64]:
        """(3, 3) rotation matrix of the orientation quaternion."""
        x, y, z, w = self.orientation
        return np.array(
            [
                [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
            ]
        )

    def transform(self) -> coal.Transform3s:
        """The pose as a Coal transform (world <- obstacle)."""
        return coal.Transform3s(self.rotation, np.array(self.position, dtype=float))

    def geometry(self) -> coal.CollisionGeometry:
        """A new Coal geometry of this obstacle, in its own frame."""
        return OBSTACLE_TYPES[self.type].build(self)

    def collision_object(self) -> coal.CollisionObject:
        """A Coal collision object: the geometry placed at the pose."""
        return coal.CollisionObject(self.geometry(), self.transform())

    @property
    def bounded(self) -> bool:
        """Whether the obstacle is bounded (every type but ``halfspace``)."""
        return OBSTACLE_TYPES[self.type].vertices is not None

    def vertices(self) -> NDArray[np.float64]:
        """Points in the obstacle frame whose convex hull contains the obstacle, shape (k, 3) [m].

        The mesh's vertices (scaled) for a mesh, the 8 corners for a box, the 8 corners of the
        local bounding box for a sphere, capsule, cylinder or cone. Map them to the world with
        ``vertices() @ rotation.T + position``.

        Raises:
            InvalidInputError: for a halfspace, which is unbounded.
        """
        fn = OBSTACLE_TYPES[self.type].vertices
        if fn is None:
            raise InvalidInputError(
                f"obstacle {self.name!r} of type {self.type!r} is unbounded and has no vertices",
                name="type",
                value=self.type,
            )
        return fn(self)

    def triangles(self) -> NDArray[np.int64]:
        """Triangles of a mesh obstacle as rows of 3 indices into ``vertices()``, shape (t, 3).

        Raises:
            InvalidInputError: if the obstacle is not a mesh.
        """
        if self.type != "mesh":
            raise InvalidInputError(
                f"obstacle {self.name!r} of type {self.type!r} is not a mesh and has no triangles",
                name="type",
                value=self.type,
            )
        return _mesh_of(self)[1]

    def points(self) -> NDArray[np.float64]:
        """The points of a ``points`` obstacle in the world frame, shape (N, 3) [m] (the pose
        applied; each is the centre of a ball of radius ``point_radius``).

        Raises:
            InvalidInputError: if the obstacle is not a point cloud.
        """
        if self.type != "points":
            raise InvalidInputError(
                f"obstacle {self.name!r} of type {self.type!r} is not a point cloud",
                name="type",
                value=self.type,
            )
        local = _cloud_of(self).points
        if self.orientation == (0.0, 0.0, 0.0, 1.0):
            return local + np.asarray(self.position)
        return local @ self.rotation.T + np.asarray(self.position)

    def aabb(self) -> NDArray[np.float64]:
        """Axis-aligned bounding box in the world frame, shape (2, 3): [[lo], [hi]] [m].

        It contains the obstacle (exact for sphere, box, mesh, capsule, cylinder and cone). A
        halfspace is unbounded: its box is infinite, except on the one axis its world normal may
        be aligned with.
        """
        spec = OBSTACLE_TYPES[self.type]
        if spec.aabb is not None:
            return spec.aabb(self)
        world = self.vertices() @ self.rotation.T + np.asarray(self.position)
        return np.stack([world.min(axis=0), world.max(axis=0)])


@dataclass(frozen=True)
class ObstacleType:
    """How one obstacle type is read and built.

    Attributes:
        attributes: the ``Obstacle`` size attributes this type sets (the others stay None).
        fields: the size fields of a file entry, besides name/type/position/orientation.
        required: groups of alternatives, one of each group must be present (e.g. half_extents
            or size).
        parse: (entry, where) -> keyword arguments of ``Obstacle`` for the size; ``where`` names
            the file and entry for error messages. It fills the defaults of optional fields.
        build: Obstacle -> Coal geometry.
        optional: attributes that may be left out (``parse`` fills their default).
        paths: fields holding file paths; a relative one is relative to the scene file.
        vertices: Obstacle -> (k, 3) points in its frame whose convex hull contains it; None for
            an unbounded type.
        aabb: Obstacle -> (2, 3) world bounding box; None: the box of the world vertices.
        needs_position: whether a file entry must give ``position`` (a point cloud is usually
            given in the world frame: its pose defaults to the identity).
    """

    attributes: tuple[str, ...]
    fields: tuple[str, ...]
    required: tuple[tuple[str, ...], ...]
    parse: Callable[[Mapping[str, Any], str], dict[str, Any]]
    build: Callable[[Obstacle], coal.CollisionGeometry]
    optional: tuple[str, ...] = ()
    paths: tuple[str, ...] = ()
    vertices: Callable[[Obstacle], NDArray[np.float64]] | None = None
    aabb: Callable[[Obstacle], NDArray[np.float64]] | None = None
    needs_position: bool = True


def _number(
    entry: Mapping[str, Any], key: str, where: str, *, minimum: float = 0.0, strict: bool = False
) -> float:
    value = entry[key]
    try:
        v = float(value)
    except (TypeError, ValueError):
        v = float("nan")
    if isinstance(value, bool) or not np.isfinite(v) or v < minimum or (strict and v == minimum):
        need = f"> {minimum}" if strict else f">= {minimum}"
        raise InvalidInputError(
            f"{where}: field {key!r} must be a finite number {need} [m], got {value!r}",
            name=key,
            value=value,
        )
    return v


def _finite(entry: Mapping[str, Any], key: str, where: str) -> float:
    value = entry[key]
    try:
        v = float(value)
    except (TypeError, ValueError):
        v = float("nan")
    if isinstance(value, bool) or not np.isfinite(v):
        raise InvalidInputError(
            f"{where}: field {key!r} must be a finite number [m], got {value!r}",
            name=key,
            value=value,
        )
    return v


def _triple(
    entry: Mapping[str, Any], key: str, where: str, *, unit: str = "[m]", positive: bool = True
) -> tuple[float, float, float]:
    value = entry[key]
    try:
        arr = np.array(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        arr = np.full(0, np.nan)
    if (
        arr.shape != (3,)
        or not np.all(np.isfinite(arr))
        or (np.any(arr <= 0) if positive else not np.any(arr != 0))
    ):
        need = "> 0" if positive else "(not all zero)"
        raise InvalidInputError(
            f"{where}: field {key!r} must be a list of 3 finite numbers {need}"
            f"{' ' + unit if unit else ''}, got {value!r}",
            name=key,
            value=value,
        )
    return (float(arr[0]), float(arr[1]), float(arr[2]))


def _parse_sphere(entry: Mapping[str, Any], where: str) -> dict[str, Any]:
    return {"radius": _number(entry, "radius", where)}


def _parse_box(entry: Mapping[str, Any], where: str) -> dict[str, Any]:
    if "half_extents" in entry and "size" in entry:
        raise InvalidInputError(
            f"{where}: give either 'half_extents' or 'size' for a box, not both",
            name="size",
            value=entry["size"],
        )
    if "half_extents" in entry:
        return {"half_extents": _triple(entry, "half_extents", where)}
    sx, sy, sz = _triple(entry, "size", where)
    return {"half_extents": (0.5 * sx, 0.5 * sy, 0.5 * sz)}


def _parse_capsule(entry: Mapping[str, Any], where: str) -> dict[str, Any]:
    return {
        "radius": _number(entry, "radius", where),
        "length": _number(entry, "length", where, strict=True),
    }


def _parse_cylinder(entry: Mapping[str, Any], where: str) -> dict[str, Any]:
    # A segment obstacle is a capsule of radius 0; a cylinder needs a real radius to be one.
    return {
        "radius": _number(entry, "radius", where, strict=True),
        "length": _number(entry, "length", where, strict=True),
    }


def _parse_halfspace(entry: Mapping[str, Any], where: str) -> dict[str, Any]:
    n = np.array(_triple(entry, "normal", where, unit="", positive=False))
    d = _finite(entry, "offset", where) if "offset" in entry else 0.0
    norm = float(np.linalg.norm(n))
    # Dividing both by |n| keeps the set {n·x <= d}; Coal wants a unit normal.
    return {"normal": tuple(float(v) for v in n / norm), "offset": d / norm}


def _parse_mesh(entry: Mapping[str, Any], where: str) -> dict[str, Any]:
    # File entries name the arrays vertices/triangles; an Obstacle built in code passes its own
    # attributes, mesh_vertices/mesh_triangles: one parser checks both.
    vertices = entry.get("vertices", entry.get("mesh_vertices"))
    triangles = entry.get("triangles", entry.get("mesh_triangles"))
    inline = vertices is not None or triangles is not None
    if inline and entry.get("file") is not None:
        raise InvalidInputError(
            f"{where}: give either 'file' or inline 'vertices' and 'triangles' for a mesh, "
            "not both",
            name="file",
            value=entry["file"],
        )
    scale = _triple(entry, "scale", where, unit="") if "scale" in entry else (1.0, 1.0, 1.0)
    convex = entry.get("convex", False)
    if not isinstance(convex, (bool, np.bool_)):
        raise InvalidInputError(
            f"{where}: field 'convex' must be true or false, got {convex!r}",
            name="convex",
            value=convex,
        )
    if inline:
        vertices, triangles = _inline_mesh(vertices, triangles, where)
        return {
            "mesh_vertices": vertices,
            "mesh_triangles": triangles,
            "scale": scale,
            "convex": bool(convex),
        }
    file = entry.get("file")
    if file is None:
        raise InvalidInputError(
            f"{where}: a mesh is missing its shape: give 'file' (a mesh file) or inline "
            "'vertices' and 'triangles'",
            name="file",
            value=None,
        )
    if not isinstance(file, (str, Path)) or not str(file):
        raise InvalidInputError(
            f"{where}: field 'file' must be the path of a mesh file (STL, OBJ, "
            f"DAE, ...), got {file!r}",
            name="file",
            value=file,
        )
    path = str(Path(file).expanduser().absolute())
    _mesh_arrays(path, scale, where)  # a missing or unreadable file is an error of the entry
    return {"file": path, "scale": scale, "convex": bool(convex)}


def _inline_mesh(
    vertices: Any, triangles: Any, where: str
) -> tuple[tuple[tuple[float, float, float], ...], tuple[tuple[int, int, int], ...]]:
    """Checked inline mesh arrays as nested tuples (hashable, so the Obstacle stays frozen)."""
    try:
        v = np.array(vertices, dtype=float)
    except (TypeError, ValueError):
        v = np.full(0, np.nan)
    if v.ndim != 2 or v.shape[1:] != (3,) or v.shape[0] < 3 or not np.all(np.isfinite(v)):
        raise InvalidInputError(
            f"{where}: field 'vertices' must be a list of at least 3 points [x, y, z] of finite "
            f"numbers [m], got {_short(vertices)}",
            name="vertices",
            value=vertices,
        )
    try:
        t = np.array(triangles, dtype=float)
    except (TypeError, ValueError):
        t = np.full(0, np.nan)
    if t.size == 0:
        raise InvalidInputError(
            f"{where}: field 'triangles' is empty; a mesh needs at least one triangle "
            "[i, j, k] (indices into 'vertices')",
            name="triangles",
            value=triangles,
        )
    ok = t.ndim == 2 and t.shape[1] == 3 and np.all(np.isfinite(t)) and np.all(t == np.round(t))
    if not ok or np.any(t < 0) or np.any(t >= v.shape[0]):
        raise InvalidInputError(
            f"{where}: field 'triangles' must be a list of [i, j, k] integer indices into the "
            f"{v.shape[0]} vertices, got {_short(triangles)}",
            name="triangles",
            value=triangles,
        )
    return (
        tuple((float(a), float(b), float(c)) for a, b, c in v),
        tuple((int(a), int(b), int(c)) for a, b, c in t),
    )


def _short(value: Any, limit: int = 80) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _mesh_of(o: Obstacle) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """(vertices (k, 3) scaled, triangles (t, 3)) of a mesh obstacle, inline or from its file."""
    if o.mesh_vertices is not None:
        vertices = np.array(o.mesh_vertices, dtype=float) * np.array(o.scale or (1.0, 1.0, 1.0))
        return vertices, np.array(o.mesh_triangles, dtype=np.int64).reshape(-1, 3)
    return _mesh_arrays(o.file, o.scale, f"obstacle {o.name!r}")


@functools.lru_cache(maxsize=64)
def _load_mesh(
    path: str, scale: tuple[float, float, float], stamp: tuple[int, int]
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    # ``stamp`` (mtime, size) is only part of the cache key: an edited file is read again.
    del stamp
    model = coal.MeshLoader().load(path, np.array(scale, dtype=float))
    vertices = np.array(model.vertices(), dtype=float).reshape(-1, 3)
    tris = (model.tri_indices(i) for i in range(model.num_tris))
    triangles = np.array([[t[0], t[1], t[2]] for t in tris], dtype=np.int64).reshape(-1, 3)
    vertices.flags.writeable = False
    triangles.flags.writeable = False
    return vertices, triangles


def _mesh_arrays(
    path: str | None, scale: tuple[float, float, float] | None, where: str
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Read-only (vertices (k, 3), triangles (t, 3)) of a mesh file, scaled; cached."""
    p, st = readable_file(path, where, "mesh file")
    try:
        vertices, triangles = _load_mesh(
            str(p), tuple(scale or (1.0, 1.0, 1.0)), (st.st_mtime_ns, st.st_size)
        )
    except (ValueError, RuntimeError) as exc:
        raise InvalidInputError(
            f"{where}: field 'file': cannot load mesh file {str(p)!r}: {_coal_message(exc)}",
            name="file",
            value=str(p),
        ) from exc
    if triangles.shape[0] == 0:
        raise InvalidInputError(
            f"{where}: field 'file': mesh file {str(p)!r} has no triangles",
            name="file",
            value=str(p),
        )
    return vertices, triangles


def _coal_message(exc: Exception) -> str:
    # Coal's errors carry "From file: ... in function: ... message: <what>" over several lines.
    lines = [ln.strip() for ln in str(exc).splitlines() if ln.strip()]
    picked = [
        ln for ln in lines if not ln.startswith(("From file:", "in function:", "at line:", "Hint:"))
    ]
    text = " ".join(picked) or str(exc)
    return text.removeprefix("message: ")


def _build_mesh(o: Obstacle) -> coal.CollisionGeometry:
    vertices, triangles = _mesh_of(o)
    bvh = coal.BVHModelOBBRSS()
    bvh.beginModel(int(triangles.shape[0]), int(vertices.shape[0]))
    bvh.addVertices(np.array(vertices, dtype=float))
    bvh.addTriangles(np.array(triangles, dtype=np.int64))
    bvh.endModel()
    if o.convex:
        # qhull's hull of the vertices, as documented. buildConvexRepresentation would keep
        # every vertex with the mesh's own triangles as faces: on a concave mesh its support
        # search can stop at a local extreme and over-estimate distances.
        bvh.buildConvexHull(False, "Qt")
        return bvh.convex
    return bvh


def _parse_points(entry: Mapping[str, Any], where: str) -> dict[str, Any]:
    # File entries name the inline array 'points'; an Obstacle built in code passes its own
    # attribute, 'cloud': one parser checks both.
    inline = entry.get("points", entry.get("cloud"))
    file = entry.get("file")
    if inline is not None and file is not None:
        raise InvalidInputError(
            f"{where}: give either 'file' or inline 'points' for a point cloud, not both",
            name="file",
            value=file,
        )
    radius = _number(entry, "point_radius", where) if "point_radius" in entry else 0.0
    if inline is not None:
        return {"cloud": as_point_cloud(inline, where, "field 'points'"), "point_radius": radius}
    if file is None:
        raise InvalidInputError(
            f"{where}: a point cloud is missing its points: give 'file' (.npy, .ply or .pcd) "
            "or inline 'points' [[x, y, z], ...]",
            name="file",
            value=None,
        )
    if not isinstance(file, (str, Path)) or not str(file):
        raise InvalidInputError(
            f"{where}: field 'file' must be the path of a point file (.npy, .ply or .pcd), "
            f"got {file!r}",
            name="file",
            value=file,
        )
    path = str(Path(file).expanduser().absolute())
    read_point_file(path, where)  # a missing or malformed file is an error of the entry
    return {"file": path, "point_radius": radius}


def _cloud_of(o: Obstacle) -> PointCloud:
    """The points of a ``points`` obstacle in its own frame, inline or from its file."""
    if o.cloud is not None:
        return o.cloud
    return read_point_file(o.file, f"obstacle {o.name!r}")


def _points_vertices(o: Obstacle) -> NDArray[np.float64]:
    # The corners of the local box of the points grown by the ball radius: their hull holds
    # every ball.
    pts = _cloud_of(o).points
    lo, hi = pts.min(axis=0) - o.point_radius, pts.max(axis=0) + o.point_radius
    return np.array(list(itertools.product(*zip(lo, hi, strict=True))))


def _points_aabb(o: Obstacle) -> NDArray[np.float64]:
    return _points_aabb_of(o, _cloud_of(o).digest).copy()


@functools.lru_cache(maxsize=32)
def _points_aabb_of(o: Obstacle, digest: str) -> NDArray[np.float64]:
    # Kept per obstacle (and content): every exact distance and domain asks for it, and a
    # cloud has hundreds of thousands of points.
    del digest
    world = o.points()
    return np.stack([world.min(axis=0) - o.point_radius, world.max(axis=0) + o.point_radius])


def _build_points(o: Obstacle) -> coal.CollisionGeometry:
    """Coal's point-cloud BVH of the points (for bounding boxes and display only: Coal measures
    no distance to a point cloud; ``wosmanip.robot.cloud_distance`` does)."""
    pts = _cloud_of(o).points
    bvh = coal.BVHModelOBBRSS()
    bvh.beginModel(0, int(pts.shape[0]))
    bvh.addVertices(np.array(pts, dtype=float))
    bvh.endModel()
    return bvh


_CORNERS = np.array(list(itertools.product((-1.0, 1.0), repeat=3)))


def _corners(hx: float, hy: float, hz: float) -> NDArray[np.float64]:
    return _CORNERS * np.array([hx, hy, hz])


def _sphere_aabb(o: Obstacle) -> NDArray[np.float64]:
    p = np.asarray(o.position)
    return np.stack([p - o.radius, p + o.radius])


def _axis_aabb(o: Obstacle) -> NDArray[np.float64]:
    """Capsule, cylinder, cone: the box of the end disks (or end spheres) of the local z axis."""
    axis = o.rotation[:, 2]
    p = np.asarray(o.position)
    h = 0.5 * o.length
    if o.type == "capsule":
        ext = h * np.abs(axis) + o.radius
        return np.stack([p - ext, p + ext])
    # A disk of radius r normal to a spans r·sqrt(1 - a_i²) along axis i.
    disk = o.radius * np.sqrt(np.clip(1.0 - axis * axis, 0.0, None))
    ends = [p - h * axis, p + h * axis]
    if o.type == "cone":  # base disk at -h, apex (a point) at +h
        lo, hi = ends[0] - disk, ends[0] + disk
        return np.stack([np.minimum(lo, ends[1]), np.maximum(hi, ends[1])])
    return np.stack([np.minimum(ends[0], ends[1]) - disk, np.maximum(ends[0], ends[1]) + disk])


def _halfspace_aabb(o: Obstacle) -> NDArray[np.float64]:
    # World set {y : m·y <= c}, m = R n, c = d + m·p: bounded on one side along an axis only when
    # m is that axis (up to rounding); otherwise the whole space's box.
    m = o.rotation @ np.asarray(o.normal)
    c = o.offset + float(m @ np.asarray(o.position))
    box = np.stack([np.full(3, -np.inf), np.full(3, np.inf)])
    i = int(np.argmax(np.abs(m)))
    if abs(abs(m[i]) - 1.0) <= 1e-12:
        if m[i] > 0:
            box[1, i] = c / m[i]
        else:
            box[0, i] = c / m[i]
    return box


#: Obstacle type name -> how to read and build it. A later format adds entries, not branches.
OBSTACLE_TYPES: dict[str, ObstacleType] = {
    "sphere": ObstacleType(
        ("radius",),
        ("radius",),
        (("radius",),),
        _parse_sphere,
        lambda o: coal.Sphere(o.radius),
        vertices=lambda o: _corners(o.radius, o.radius, o.radius),
        aabb=_sphere_aabb,
    ),
    "box": ObstacleType(
        ("half_extents",),
        ("half_extents", "size"),
        (("half_extents", "size"),),
        _parse_box,
        lambda o: coal.Box(*(2.0 * h for h in o.half_extents)),
        vertices=lambda o: _corners(*o.half_extents),
    ),
    "capsule": ObstacleType(
        ("radius", "length"),
        ("radius", "length"),
        (("radius",), ("length",)),
        _parse_capsule,
        lambda o: coal.Capsule(o.radius, o.length),
        vertices=lambda o: _corners(o.radius, o.radius, 0.5 * o.length + o.radius),
        aabb=_axis_aabb,
    ),
    "cylinder": ObstacleType(
        ("radius", "length"),
        ("radius", "length"),
        (("radius",), ("length",)),
        _parse_cylinder,
        lambda o: coal.Cylinder(o.radius, o.length),
        vertices=lambda o: _corners(o.radius, o.radius, 0.5 * o.length),
        aabb=_axis_aabb,
    ),
    "cone": ObstacleType(
        ("radius", "length"),
        ("radius", "length"),
        (("radius",), ("length",)),
        _parse_cylinder,  # same fields and checks: radius > 0, length > 0
        lambda o: coal.Cone(o.radius, o.length),
        vertices=lambda o: _corners(o.radius, o.radius, 0.5 * o.length),
        aabb=_axis_aabb,
    ),
    "halfspace": ObstacleType(
        ("normal", "offset"),
        ("normal", "offset"),
        (("normal",),),
        _parse_halfspace,
        lambda o: coal.Halfspace(np.array(o.normal, dtype=float), float(o.offset)),
        optional=("offset",),
        aabb=_halfspace_aabb,
    ),
    "mesh": ObstacleType(
        ("file", "scale", "convex", "mesh_vertices", "mesh_triangles"),
        ("file", "scale", "convex", "vertices", "triangles"),
        (("file", "vertices"),),
        _parse_mesh,
        _build_mesh,
        optional=("file", "scale", "convex", "mesh_vertices", "mesh_triangles"),
        paths=("file",),
        vertices=lambda o: _mesh_of(o)[0],
    ),
    "points": ObstacleType(
        ("file", "cloud", "point_radius"),
        ("file", "points", "point_radius"),
        (("file", "points"),),
        _parse_points,
        _build_points,
        optional=("file", "cloud", "point_radius"),
        paths=("file",),
        vertices=_points_vertices,
        aabb=_points_aabb,
        needs_position=False,
    ),
}


@dataclass(frozen=True)
class Scene:
    """A static scene: a tuple of obstacles in the world frame.

    Attributes:
        obstacles: the obstacles, names unique.
        name: scene name.
        source: the file it was read from, if any.
        allowed_collisions: pairs of names (robot links, or a robot link and an obstacle's
            object id) that may touch and are not checked: a MoveIt scene's
            ``allowed_collision_matrix``. Each pair is sorted; applied to a robot by
            ``wosmanip.planning.robot_in_scene``.
        attached: objects the robot holds in the scene's robot state (a MoveIt scene's
            ``robot_state.attached_collision_objects``, ``wosmanip.scene.moveit.AttachedEntry``);
            a problem built from the scene attaches them (``RobotProblem``).
    """

    obstacles: tuple[Obstacle, ...]
    name: str = "scene"
    source: Path | None = None
    allowed_collisions: frozenset[tuple[str, str]] = frozenset()
    attached: tuple[Any, ...] = ()

    def __post_init__(self) -> None:
        pairs = set()
        for pair in self.allowed_collisions:
            a, b = (str(x) for x in pair)
            if a != b:
                pairs.add((min(a, b), max(a, b)))
        object.__setattr__(self, "allowed_collisions", frozenset(pairs))
        obstacles = tuple(self.obstacles)
        names = [o.name for o in obstacles]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise InvalidInputError(
                f"scene {self.name!r}: obstacle names must be unique, repeated: {dup}",
                name="obstacles",
                value=dup,
            )
        object.__setattr__(self, "obstacles", obstacles)

    def __len__(self) -> int:
        return len(self.obstacles)

    def object_names(self, name: str) -> tuple[str, ...]:
        """The obstacles of object ``name``: the one so named, or its parts ``name/k`` (a
        MoveIt object of several shapes)."""
        return tuple(o.name for o in self.obstacles
                     if o.name == name or o.name.startswith(name + "/"))  # fmt: skip

    def without(self, names: Iterable[str]) -> Scene:
        """The scene less the obstacles ``names`` (a picked object leaves the world).

        Raises:
            InvalidInputError: a name that is not an obstacle of the scene.
        """
        drop = set(names)
        missing = sorted(drop - {o.name for o in self.obstacles})
        if missing:
            raise InvalidInputError(
                f"scene {self.name!r} has no obstacles {missing}; it has "
                f"{[o.name for o in self.obstacles]}",
                name="obstacles",
                value=missing,
            )
        return dataclasses.replace(
            self, obstacles=tuple(o for o in self.obstacles if o.name not in drop)
        )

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
            raise InvalidInputError(
                f"scene {self.name!r}: obstacles {bad} are not spheres; only "
                "sphere (or point) obstacles have a sphere form",
                name="obstacles",
                value=bad,
            )
        return np.array([[*o.position, o.radius] for o in self.obstacles], dtype=float).reshape(
            -1, 4
        )


def _parse_obstacle(entry: Any, index: int, source: str, base: Path | None = None) -> Obstacle:
    where = f"{source}: obstacles[{index}]"
    if not isinstance(entry, Mapping):
        raise InvalidInputError(
            f"{where} must be a mapping with 'name', 'type', size fields "
            f"and 'position', got {entry!r}",
            name="obstacles",
            value=entry,
        )
    for key in ("name", "type"):
        if key not in entry:
            raise InvalidInputError(
                f"{where}: missing required field {key!r}", name=key, value=None
            )
    name = entry["name"]
    if not isinstance(name, str) or not name:
        raise InvalidInputError(
            f"{where}: field 'name' must be a nonempty string, got {name!r}",
            name="name",
            value=name,
        )
    where = f"{source}: obstacles[{index}] ({name!r})"
    kind = entry["type"]
    spec = OBSTACLE_TYPES.get(kind) if isinstance(kind, str) else None
    if spec is None:
        raise InvalidInputError(
            f"{where}: field 'type' is {kind!r}; valid types are {sorted(OBSTACLE_TYPES)}",
            name="type",
            value=kind,
        )
    allowed = set(_POSE_FIELDS) | set(spec.fields)
    unknown = sorted(str(k) for k in entry if k not in allowed)
    if unknown:
        raise InvalidInputError(
            f"{where}: unknown field(s) {unknown} for type {kind!r}; allowed "
            f"fields are {sorted(allowed)}",
            name=unknown[0],
            value=entry[unknown[0]],
        )
    for group in spec.required:
        if not any(k in entry for k in group):
            need = " or ".join(repr(k) for k in group)
            raise InvalidInputError(
                f"{where}: missing required field {need} for type {kind!r}",
                name=group[0],
                value=None,
            )
    if "position" not in entry and spec.needs_position:
        raise InvalidInputError(
            f"{where}: missing required field 'position' ([x, y, z] in m)",
            name="position",
            value=None,
        )
    if base is not None and spec.paths:
        # File paths are relative to the scene file, not to the working directory.
        entry = {
            k: (
                str(base / v)
                if k in spec.paths
                and isinstance(v, str)
                and v
                and not Path(v).expanduser().is_absolute()
                else v
            )
            for k, v in entry.items()
        }
    size = spec.parse(entry, where)
    pose: dict[str, Any] = {}
    for key, n in (("position", 3), ("orientation", 4)):
        if key in entry:
            try:
                pose[key] = finite_numbers(entry[key], n, key)
            except InvalidInputError as exc:
                raise InvalidInputError(
                    f"{where}: field {key!r}: {exc}", name=key, value=entry[key]
                ) from exc
    try:
        return Obstacle(name=name, type=kind, **pose, **size)
    except InvalidInputError as exc:
        raise InvalidInputError(f"{where}: {exc}", name=exc.name, value=exc.value) from exc


#: libyaml's parser when PyYAML was built with it (MoveIt scenes are large; ~10x faster).
_YAML_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


def read_yaml(path: str | Path, what: str = "scene") -> Any:
    """The parsed content of a YAML file, with file-naming errors.

    Args:
        path: the file.
        what: what the file is ("scene", "motion request"), for the messages.

    Raises:
        InvalidInputError: the file cannot be read or is not valid YAML (the message names the
            file, and the line and column of a syntax error).
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise InvalidInputError(
            f"cannot read {what} file {str(path)!r}: {exc}", name="path", value=str(path)
        ) from exc
    try:
        return yaml.load(text, Loader=_YAML_LOADER)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        at = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        problem = getattr(exc, "problem", None) or str(exc)
        raise InvalidInputError(
            f"{path}: invalid YAML{at}: {problem}", name="path", value=str(path)
        ) from exc


def is_moveit_scene(doc: Any) -> bool:
    """Whether a parsed YAML document is a MoveIt planning scene (or a list of collision objects)
    rather than a wosmanip scene: a mapping with ``world`` or ``collision_objects`` and no
    ``obstacles``."""
    return (
        isinstance(doc, Mapping)
        and "obstacles" not in doc
        and ("world" in doc or "collision_objects" in doc)
    )


def scene_from_dict(doc: Any, path: Path) -> Scene:
    if not isinstance(doc, Mapping):
        raise InvalidInputError(
            f"{path}: a scene file must be a mapping with an 'obstacles' "
            f"list, got {type(doc).__name__}",
            name="obstacles",
            value=doc,
        )
    unknown = sorted(str(k) for k in doc if k not in _TOP_LEVEL_FIELDS)
    if unknown:
        raise InvalidInputError(
            f"{path}: unknown top-level field(s) {unknown}; allowed fields are "
            f"{list(_TOP_LEVEL_FIELDS)} (a MoveIt planning scene has 'world' "
            "or 'collision_objects' instead)",
            name=unknown[0],
            value=doc[unknown[0]],
        )
    if "obstacles" not in doc:
        raise InvalidInputError(
            f"{path}: missing required field 'obstacles' (a list, may be empty)",
            name="obstacles",
            value=None,
        )
    entries = doc["obstacles"]
    if entries is None:
        entries = []
    if not isinstance(entries, list):
        raise InvalidInputError(
            f"{path}: field 'obstacles' must be a list, got {type(entries).__name__}",
            name="obstacles",
            value=entries,
        )
    base = path.parent
    obstacles = tuple(_parse_obstacle(e, i, str(path), base) for i, e in enumerate(entries))
    name = doc.get("name", path.stem)
    if not isinstance(name, str):
        raise InvalidInputError(
            f"{path}: field 'name' must be a string, got {name!r}", name="name", value=name
        )
    description = doc.get("description")
    if description is not None and not isinstance(description, str):
        raise InvalidInputError(
            f"{path}: field 'description' must be a string, got {description!r}",
            name="description",
            value=description,
        )
    try:
        return Scene(obstacles=obstacles, name=name, source=path)
    except InvalidInputError as exc:
        raise InvalidInputError(f"{path}: {exc}", name=exc.name, value=exc.value) from exc

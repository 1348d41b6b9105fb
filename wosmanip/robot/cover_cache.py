"""On-disk cache of sphere covers, keyed by what the cover depends on.

Building a cover takes seconds (mesh subdivision and a set cover per link: a Panda 7 s, a UR5
with a Robotiq gripper 19 s on the 2-core machine), and every process used to redo it. A cover depends only on the covered collision geometries (shape,
mesh vertices and triangles, placement on the parent joint, parent joint), on the cover
parameters and on the cover code: the key is a SHA-256 of exactly those, so any change to the
URDF, a mesh file or the parameters misses the cache instead of returning a stale cover.

Lookup order: the covers shipped with the package (``wosmanip/data/covers``, for the named robots'
default parameters), then the user cache folder: ``$WOSMANIP_CACHE_DIR`` if set, else
``$XDG_CACHE_HOME/wosmanip`` (``~/.cache/wosmanip`` by default), under ``covers/``. Writes go to
the user folder through a temporary file and a rename, so concurrent processes never read a
partial file; a folder that cannot be written only costs the cache.

A cache must not lie: a cached bound that is too small certifies a colliding path. So each file
(covers and ``cached_arrays`` alike, ``FILE_FORMAT``) carries a record with the digest of its
inputs (its key) and a SHA-256 of its own arrays (names, dtypes, shapes, bytes); a file whose
record is missing or disagrees is rebuilt, with a one-line warning. A digest only catches
accidents (a bit flip, a file copied under another key): whoever edits the arrays can recompute
it. Each loader therefore also passes a ``check``, a spot check of the loaded values against a
fresh computation (a few configurations, a few points: milliseconds), and a file that fails it is
rebuilt too: ``robot_sphere_cover`` checks that the balls still contain points of the geometry
they cover, ``SphereCoverDomain`` that the axis-distance bounds are at least the distances
measured at a few random configurations and equal a fresh derivation at a few balls.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import tempfile
import zipfile
from collections.abc import Callable, Sequence
from importlib import resources
from pathlib import Path

import coal
import numpy as np

from .meshes import mesh_triangle_indices

__all__ = ["COVER_FORMAT", "FILE_FORMAT", "cache_dir", "cached_arrays", "cached_covers",
           "contents_digest", "cover_key", "geometry_bytes"]  # fmt: skip

log = logging.getLogger(__name__)

#: Bumped whenever the cover algorithm changes what it returns: old entries then miss.
COVER_FORMAT = "wosmanip-cover-v1"

#: Layout of every cache file (the arrays plus a ``_record`` of digests); part of every key, so
#: files of an older layout simply miss.
FILE_FORMAT = "wosmanip-cache-file-v2"

#: Name of the record array in a cache file.
_RECORD = "_record"

#: A spot check of loaded arrays: None when they pass, else why not (one line).
Check = Callable[[list[np.ndarray]], "str | None"]


def cache_dir() -> Path:
    """The user cache folder of wosmanip (not created)."""
    env = os.environ.get("WOSMANIP_CACHE_DIR")
    if env:
        return Path(env).expanduser()
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base).expanduser() / "wosmanip"


def geometry_bytes(gobj, triangles: np.ndarray | None = None) -> bytes:
    """What a derivation from one geometry object depends on: its shape type, name, parent
    joint, placement and mesh (vertices and triangles) or serialised primitive."""
    g = gobj.geometry
    parts = [type(g).__name__.encode(), gobj.name.encode(), str(int(gobj.parentJoint)).encode()]
    parts.append(np.round(np.asarray(gobj.placement.homogeneous, dtype=float), 12).tobytes())
    if isinstance(g, coal.BVHModelBase):
        tris = mesh_triangle_indices(g) if triangles is None else triangles
        parts.append(np.asarray(g.vertices(), dtype=float).tobytes())
        parts.append(np.asarray(tris, dtype=np.int64).tobytes())
    else:
        parts.append(g.saveToString().encode())
    return b"\0".join(parts)


def cover_key(robot, geometries: Sequence[int], params: dict[str, float],
              triangles: dict[int, np.ndarray] | None = None) -> str:  # fmt: skip
    """Hex SHA-256 of the covered geometries, the parameters, ``COVER_FORMAT`` and
    ``FILE_FORMAT`` (``triangles``: geometry index -> the triangle indices of the meshes, when
    the caller has them: ``wosmanip.robot.meshes.mesh_triangle_indices``)."""
    h = hashlib.sha256(f"{COVER_FORMAT}|{FILE_FORMAT}".encode())
    objs = robot.collision_model.geometryObjects
    for i in geometries:
        tris = None if triangles is None else triangles.get(int(i))
        h.update(str(int(i)).encode() + b"|" + geometry_bytes(objs[int(i)], tris))
    for name in sorted(params):
        h.update(f"|{name}={params[name]!r}".encode())
    return h.hexdigest()


def _shipped_dir() -> Path | None:
    try:
        path = Path(str(resources.files("wosmanip") / "data" / "covers"))
    except (ModuleNotFoundError, TypeError):
        return None
    return path if path.is_dir() else None


def contents_digest(arrays: dict[str, np.ndarray]) -> str:
    """Hex SHA-256 of named arrays: each name, dtype, shape and bytes, in name order."""
    h = hashlib.sha256(FILE_FORMAT.encode())
    for name in sorted(arrays):
        a = np.ascontiguousarray(arrays[name])
        head = f"|{name}|{a.dtype.str}|{a.shape}|".encode()
        h.update(head + len(a.tobytes()).to_bytes(8, "little") + a.tobytes())
    return h.hexdigest()


def _load(path: Path, key: str) -> dict[str, np.ndarray] | None:
    """The arrays of a cache file whose record matches ``key`` and its contents, else None
    (logged: unreadable, no record, or a digest that differs)."""
    try:
        with np.load(path) as data:
            arrays = {k: np.array(data[k]) for k in data.files}
    except (OSError, KeyError, ValueError, EOFError, zipfile.BadZipFile) as exc:
        log.warning("ignoring unreadable cache %s: %s", path, exc)
        return None
    try:
        record = json.loads(str(arrays.pop(_RECORD)))
        fmt, inputs, contents = record["format"], record["inputs"], record["contents"]
    except (KeyError, ValueError, TypeError) as exc:
        log.warning("ignoring cache %s: no valid digest record (%s); rebuilding", path, exc)
        return None
    if fmt != FILE_FORMAT or inputs != key:
        log.warning("ignoring cache %s: it was written for other inputs; rebuilding", path)
        return None
    if contents != contents_digest(arrays):
        log.warning("ignoring cache %s: its contents do not match their digest; rebuilding", path)
        return None
    return arrays


def _store(path: Path, key: str, arrays: dict[str, np.ndarray]) -> None:
    """Write ``arrays`` with their digest record (temporary file and rename)."""
    record = json.dumps({"format": FILE_FORMAT, "inputs": key, "contents": contents_digest(arrays)})
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(
            dir=path.parent, prefix=path.stem, suffix=".tmp.npz", delete=False
        ) as tmp:
            np.savez(tmp, **arrays, **{_RECORD: np.array(record)})
        os.replace(tmp.name, path)
    except OSError as exc:  # a read-only home only costs the cache
        log.warning("cannot write the cache %s: %s", path, exc)


def _checked(path: Path, values: list, check: Check | None, what: str) -> bool:
    """Whether loaded ``values`` pass the spot check (a failure is logged)."""
    if check is None:
        return True
    try:
        problem = check(values)
    except (ValueError, IndexError, TypeError) as exc:  # wrong shapes: not what was cached
        problem = f"{type(exc).__name__}: {exc}"
    if problem is None:
        return True
    log.warning("ignoring %s cache %s: it fails a spot check against a fresh computation (%s); "
                "rebuilding", what, path, problem)  # fmt: skip
    return False


_COVER_FIELDS = ("centres", "radii", "excess")


def cached_covers(
    robot,
    geometries: Sequence[int],
    params: dict[str, float],
    build: Callable[[], list[dict[str, np.ndarray]]],
    *,
    use_cache: bool = True,
    check: Callable[[list[dict[str, np.ndarray]]], str | None] | None = None,
    triangles: dict[int, np.ndarray] | None = None,
) -> list[dict[str, np.ndarray]]:
    """The covers of ``geometries`` from the cache, or ``build()`` them and store them.

    Args:
        robot: the robot whose collision model holds the geometries.
        geometries: covered geometry indices, in order.
        params: the cover parameters (part of the key).
        build: computes the covers: one dict (centres (k, 3), radii (k,), excess (k,)) per
            geometry, in the parent joint's frame [m].
        use_cache: False always builds (and stores nothing).
        check: spot check of loaded covers (None: they pass; else why not); a file that fails
            it is rebuilt (module docstring).
        triangles: geometry index -> triangle indices of the meshes, if the caller has them
            (for the key; read from the geometry otherwise).
    """
    if not use_cache:
        return build()
    key = cover_key(robot, geometries, params, triangles)
    name = key + ".npz"
    for folder in (_shipped_dir(), cache_dir() / "covers"):
        path = None if folder is None else folder / name
        if path is None or not path.is_file():
            continue
        arrays = _load(path, key)
        if arrays is None:
            continue
        try:
            found = [{k: arrays[f"{i}_{k}"] for k in _COVER_FIELDS} for i in range(len(geometries))]
        except KeyError as exc:
            log.warning("ignoring cover cache %s: no array %s; rebuilding", path, exc)
            continue
        if _checked(path, found, check, "cover"):
            log.debug("cover cache hit %s", path)
            return found
    covers = build()
    _store(cache_dir() / "covers" / name, key,
           {f"{i}_{k}": v for i, c in enumerate(covers) for k, v in c.items()})  # fmt: skip
    return covers


def cached_arrays(
    kind: str,
    parts: Sequence[bytes],
    build: Callable[[], list[np.ndarray]],
    *,
    check: Check | None = None,
) -> list[np.ndarray]:
    """Arrays that ``build()`` derives from ``parts`` alone, from the shipped folder (under
    ``kind/``: the named robots' pair tables), the user cache, or built and stored there (under
    ``kind/``, keyed by a SHA-256 of ``kind``, ``FILE_FORMAT`` and ``parts``).

    ``kind`` names the derivation and its version (e.g. "axis-bounds-v1"): a change to the code
    behind ``build`` must change it, as ``COVER_FORMAT`` does for covers. ``check`` spot-checks
    loaded arrays against a fresh computation (None: they pass; else why not): a file failing it,
    or its digests, is rebuilt with a one-line warning (module docstring).
    """
    h = hashlib.sha256(f"{kind}|{FILE_FORMAT}".encode())
    for part in parts:
        h.update(len(part).to_bytes(8, "little") + part)
    key = h.hexdigest()
    path = cache_dir() / kind / (key + ".npz")
    shipped = _shipped_dir()
    for where in (None if shipped is None else shipped / kind / (key + ".npz"), path):
        if where is None or not where.is_file():
            continue
        arrays = _load(where, key)
        if arrays is None:
            continue
        try:
            found = [arrays[f"a{i}"] for i in range(len(arrays))]
        except KeyError as exc:
            log.warning("ignoring cache %s: no array %s; rebuilding", where, exc)
            continue
        if _checked(where, found, check, kind):
            return found
    built = build()
    _store(path, key, {f"a{i}": a for i, a in enumerate(built)})
    return built

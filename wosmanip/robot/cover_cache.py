"""On-disk cache of sphere covers, keyed by what the cover depends on.

Building a Panda cover takes tens of seconds (mesh subdivision and a set cover per link), and
every process used to redo it. A cover depends only on the covered collision geometries (shape,
mesh vertices and triangles, placement on the parent joint, parent joint), on the cover
parameters and on the cover code: the key is a SHA-256 of exactly those, so any change to the
URDF, a mesh file or the parameters misses the cache instead of returning a stale cover.

Lookup order: the covers shipped with the package (``wosmanip/data/covers``, for the named robots'
default parameters), then the user cache folder: ``$WOSMANIP_CACHE_DIR`` if set, else
``$XDG_CACHE_HOME/wosmanip`` (``~/.cache/wosmanip`` by default), under ``covers/``. Writes go to
the user folder through a temporary file and a rename, so concurrent processes never read a
partial file; a folder that cannot be written only costs the cache.
"""

from __future__ import annotations

import hashlib
import logging
import os
import tempfile
import zipfile
from collections.abc import Callable, Sequence
from importlib import resources
from pathlib import Path

import coal
import numpy as np

__all__ = ["COVER_FORMAT", "cache_dir", "cached_arrays", "cached_covers", "cover_key"]

log = logging.getLogger(__name__)

#: Bumped whenever the cover algorithm changes what it returns: old entries then miss.
COVER_FORMAT = "wosmanip-cover-v1"


def cache_dir() -> Path:
    """The user cache folder of wosmanip (not created)."""
    env = os.environ.get("WOSMANIP_CACHE_DIR")
    if env:
        return Path(env).expanduser()
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base).expanduser() / "wosmanip"


def _geometry_bytes(gobj) -> bytes:
    g = gobj.geometry
    parts = [type(g).__name__.encode(), gobj.name.encode(), str(int(gobj.parentJoint)).encode()]
    parts.append(np.round(np.asarray(gobj.placement.homogeneous, dtype=float), 12).tobytes())
    if isinstance(g, coal.BVHModelBase):
        parts.append(np.asarray(g.vertices(), dtype=float).tobytes())
        tris = [g.tri_indices(i) for i in range(g.num_tris)]
        parts.append(np.array([[t[0], t[1], t[2]] for t in tris], dtype=np.int64).tobytes())
    else:
        parts.append(g.saveToString().encode())
    return b"\0".join(parts)


def cover_key(robot, geometries: Sequence[int], params: dict[str, float]) -> str:
    """Hex SHA-256 of the covered geometries, the parameters and ``COVER_FORMAT``."""
    h = hashlib.sha256(COVER_FORMAT.encode())
    objs = robot.collision_model.geometryObjects
    for i in geometries:
        h.update(str(int(i)).encode() + b"|" + _geometry_bytes(objs[int(i)]))
    for name in sorted(params):
        h.update(f"|{name}={params[name]!r}".encode())
    return h.hexdigest()


def _shipped_dir() -> Path | None:
    try:
        path = Path(str(resources.files("wosmanip") / "data" / "covers"))
    except (ModuleNotFoundError, TypeError):
        return None
    return path if path.is_dir() else None


def _read(path: Path, n: int) -> list[dict[str, np.ndarray]] | None:
    try:
        with np.load(path) as data:
            out = [
                {k: np.array(data[f"{i}_{k}"]) for k in ("centres", "radii", "excess")}
                for i in range(n)
            ]
    except (OSError, KeyError, ValueError, EOFError, zipfile.BadZipFile) as exc:
        log.warning("ignoring unreadable cover cache %s: %s", path, exc)
        return None
    return out


def _write(path: Path, covers: list[dict[str, np.ndarray]]) -> None:
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        arrays = {f"{i}_{k}": v for i, c in enumerate(covers) for k, v in c.items()}
        with tempfile.NamedTemporaryFile(
            dir=path.parent, prefix=path.stem, suffix=".tmp.npz", delete=False
        ) as tmp:
            np.savez(tmp, **arrays)
        os.replace(tmp.name, path)
    except OSError as exc:  # a read-only home only costs the cache
        log.warning("cannot write the cover cache %s: %s", path, exc)


def cached_covers(
    robot,
    geometries: Sequence[int],
    params: dict[str, float],
    build: Callable[[], list[dict[str, np.ndarray]]],
    *,
    use_cache: bool = True,
) -> list[dict[str, np.ndarray]]:
    """The covers of ``geometries`` from the cache, or ``build()`` them and store them.

    Args:
        robot: the robot whose collision model holds the geometries.
        geometries: covered geometry indices, in order.
        params: the cover parameters (part of the key).
        build: computes the covers: one dict (centres (k, 3), radii (k,), excess (k,)) per
            geometry, in the parent joint's frame [m].
        use_cache: False always builds (and stores nothing).
    """
    if not use_cache:
        return build()
    name = cover_key(robot, geometries, params) + ".npz"
    for folder in (_shipped_dir(), cache_dir() / "covers"):
        if folder is not None and (folder / name).is_file():
            found = _read(folder / name, len(geometries))
            if found is not None:
                log.debug("cover cache hit %s", folder / name)
                return found
    covers = build()
    _write(cache_dir() / "covers" / name, covers)
    return covers


def cached_arrays(
    kind: str, parts: Sequence[bytes], build: Callable[[], list[np.ndarray]]
) -> list[np.ndarray]:
    """Arrays that ``build()`` derives from ``parts`` alone, from the user cache or built and
    stored there (under ``kind/``, keyed by a SHA-256 of ``kind`` and ``parts``).

    ``kind`` names the derivation and its version (e.g. "axis-bounds-v1"): a change to the code
    behind ``build`` must change it, as ``COVER_FORMAT`` does for covers.
    """
    h = hashlib.sha256(kind.encode())
    for part in parts:
        h.update(len(part).to_bytes(8, "little") + part)
    path = cache_dir() / kind / (h.hexdigest() + ".npz")
    if path.is_file():
        try:
            with np.load(path) as data:
                return [np.array(data[f"a{i}"]) for i in range(len(data.files))]
        except (OSError, KeyError, ValueError, EOFError, zipfile.BadZipFile) as exc:
            log.warning("ignoring unreadable cache %s: %s", path, exc)
    arrays = build()
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(
            dir=path.parent, prefix=path.stem, suffix=".tmp.npz", delete=False
        ) as tmp:
            np.savez(tmp, **{f"a{i}": a for i, a in enumerate(arrays)})
        os.replace(tmp.name, path)
    except OSError as exc:  # a read-only home only costs the cache
        log.warning("cannot write the cache %s: %s", path, exc)
    return arrays

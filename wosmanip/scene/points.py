"""Point clouds as obstacles: reading them (.npy, .ply, .pcd or inline) and checking them.

A ``points`` obstacle is the union of balls of radius ``point_radius`` [m] (>= 0; 0 is the
points themselves) centred on its N points, given in the obstacle's frame (its ``position`` and
``orientation`` place them, as for every other type). The files it reads, without a new
dependency:

- ``.npy``: a float array of shape (N, 3) (``numpy.save``; no pickles);
- ``.ply``: ASCII or binary little-endian, the ``x y z`` properties of its ``vertex`` element
  (any other properties and elements are skipped; an element before ``vertex`` with a list
  property is refused in a binary file, its size being unknown without reading it);
- ``.pcd``: ASCII or binary (not ``binary_compressed``), the fields ``x y z``.

Every point must be finite (a depth camera's organized cloud marks missing pixels with NaN:
drop them before), and a cloud needs at least one point. Files are read once per (path, time
stamp, size) and kept read-only.
"""

from __future__ import annotations

import functools
import hashlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._validate import readable_file
from ..errors import InvalidInputError

__all__ = ["POINT_FILE_SUFFIXES", "PointCloud", "as_point_cloud", "read_point_file"]

#: The file kinds a ``points`` obstacle reads, by suffix (lower case).
POINT_FILE_SUFFIXES = (".npy", ".ply", ".pcd")


@dataclass(frozen=True, eq=False)
class PointCloud:
    """A checked, read-only point set: finite, shape (N, 3), N >= 1 [m].

    Compared and hashed by content (a SHA-256 of the float64 bytes), so an ``Obstacle``
    holding one stays a frozen, hashable value without a tuple per point.

    Attributes:
        points: (N, 3) float64, read-only [m].
        digest: hex SHA-256 of ``points``' bytes (C order).
    """

    points: NDArray[np.float64]
    digest: str = field(default="")

    def __post_init__(self) -> None:
        pts = np.ascontiguousarray(self.points, dtype=np.float64)
        pts.flags.writeable = False
        object.__setattr__(self, "points", pts)
        object.__setattr__(self, "digest", hashlib.sha256(pts.tobytes()).hexdigest())

    def __len__(self) -> int:
        return int(self.points.shape[0])

    def __eq__(self, other: object) -> bool:
        return isinstance(other, PointCloud) and other.digest == self.digest

    def __hash__(self) -> int:
        return hash(self.digest)

    def __repr__(self) -> str:
        return f"PointCloud({len(self)} points, sha256 {self.digest[:12]})"


def as_point_cloud(value: ArrayLike | PointCloud, where: str, what: str = "points") -> PointCloud:
    """``value`` checked as a point cloud: N >= 1 rows [x, y, z] of finite numbers [m].

    Raises:
        InvalidInputError: wrong shape, an empty cloud, or NaN/inf coordinates (one line that
            says which, with ``where`` and ``what`` naming the entry and the source).
    """
    if isinstance(value, PointCloud):
        return value
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise InvalidInputError(
            f"{where}: {what} must be a list of points [x, y, z] of numbers [m], got "
            f"{_short(value)}",
            name="points",
            value=value,
        ) from None
    if arr.size == 0:
        raise InvalidInputError(
            f"{where}: {what} is empty; a point cloud needs at least one point [x, y, z]",
            name="points",
            value=value,
        )
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise InvalidInputError(
            f"{where}: {what} must have shape (N, 3) (rows [x, y, z] [m]), got shape {arr.shape}",
            name="points",
            value=value,
        )
    bad = ~np.all(np.isfinite(arr), axis=1)
    if np.any(bad):
        i = int(np.flatnonzero(bad)[0])
        raise InvalidInputError(
            f"{where}: {what} has {int(bad.sum())} point(s) with NaN or inf coordinates, the "
            f"first is point {i}: {arr[i].tolist()}; remove them (e.g. the missing pixels of "
            "an organized depth cloud)",
            name="points",
            value=arr[i].tolist(),
        )
    return PointCloud(arr)


def read_point_file(path: str | Path, where: str) -> PointCloud:
    """The points of a .npy, .ply or .pcd file (module docstring), checked; cached per
    (path, modification time, size).

    Raises:
        InvalidInputError: a missing or unreadable file (naming the path), an unknown suffix, a
            malformed file, or points that ``as_point_cloud`` refuses.
    """
    p, st = readable_file(path, where, "point file")
    if p.suffix.lower() not in POINT_FILE_SUFFIXES:
        raise InvalidInputError(
            f"{where}: field 'file': {str(p)!r} is not a point file; expected one of "
            f"{list(POINT_FILE_SUFFIXES)}",
            name="file",
            value=str(p),
        )
    return _read_cached(str(p), (st.st_mtime_ns, st.st_size), where)


@functools.lru_cache(maxsize=16)
def _read_cached(path: str, stamp: tuple[int, int], where: str) -> PointCloud:
    del stamp  # part of the key only: an edited file is read again
    suffix = Path(path).suffix.lower()
    try:
        data = Path(path).read_bytes()
    except OSError as exc:
        raise InvalidInputError(
            f"{where}: field 'file': cannot read point file {path!r}: {exc.strerror or exc}",
            name="file",
            value=path,
        ) from exc
    try:
        if suffix == ".npy":
            arr = _read_npy(path)
        elif suffix == ".ply":
            arr = _read_ply(data)
        else:
            arr = _read_pcd(data)
    except _FormatError as exc:
        raise InvalidInputError(
            f"{where}: field 'file': {path!r} is not a valid {suffix} point file: {exc}",
            name="file",
            value=path,
        ) from None
    return as_point_cloud(arr, where, f"point file {path!r}")


class _FormatError(Exception):
    """A malformed point file (its message says what is wrong)."""


def _read_npy(path: str) -> NDArray[np.float64]:
    try:
        arr = np.load(path, allow_pickle=False)
    except (ValueError, OSError, EOFError) as exc:
        raise _FormatError(str(exc).splitlines()[0] if str(exc) else type(exc).__name__) from None
    if not isinstance(arr, np.ndarray) or arr.dtype.kind not in "fiu":
        raise _FormatError(f"expected a numeric array of shape (N, 3), got dtype {arr.dtype}")
    return arr


#: PLY and PCD scalar types -> numpy dtype codes (little-endian).
_PLY_TYPES = {
    "char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1",
    "short": "i2", "int16": "i2", "ushort": "u2", "uint16": "u2",
    "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4",
    "float": "f4", "float32": "f4", "double": "f8", "float64": "f8",
}  # fmt: skip


def _header(data: bytes, end: bytes, limit: int = 1 << 16) -> tuple[list[str], int]:
    """The header lines (decoded, stripped) up to and including the line starting with
    ``end``, and the offset of the body."""
    lines, pos = [], 0
    while pos < min(len(data), limit):
        nl = data.find(b"\n", pos)
        if nl < 0:
            break
        line = data[pos:nl].decode("ascii", errors="replace").strip()
        pos = nl + 1
        lines.append(line)
        if line.split()[:1] == [end.decode()]:
            return lines, pos
    raise _FormatError(f"no {end.decode()!r} line ends the header")


def _read_ply(data: bytes) -> NDArray[np.float64]:
    if not data.startswith(b"ply"):
        raise _FormatError("it does not start with 'ply'")
    lines, body = _header(data, b"end_header")
    fmt = None
    elements: list[tuple[str, int, list[tuple[str, str | None, str]]]] = []
    for line in lines[1:]:
        words = line.split()
        if not words or words[0] in ("comment", "obj_info", "end_header"):
            continue
        if words[0] == "format" and len(words) >= 2:
            fmt = words[1]
        elif words[0] == "element" and len(words) == 3:
            try:
                elements.append((words[1], int(words[2]), []))
            except ValueError:
                raise _FormatError(f"bad element line {line!r}") from None
        elif words[0] == "property" and elements:
            if len(words) == 5 and words[1] == "list":
                elements[-1][2].append((words[4], words[2], words[3]))  # (name, count, item)
            elif len(words) == 3:
                elements[-1][2].append((words[2], None, words[1]))
            else:
                raise _FormatError(f"bad property line {line!r}")
    if fmt not in ("ascii", "binary_little_endian"):
        raise _FormatError(
            f"format {fmt!r} is not read; expected 'ascii' or 'binary_little_endian'"
        )
    names = [e[0] for e in elements]
    if "vertex" not in names:
        raise _FormatError("it has no 'vertex' element")
    k = names.index("vertex")
    count, props = elements[k][1], elements[k][2]
    pnames = [p[0] for p in props]
    missing = [c for c in "xyz" if c not in pnames]
    if missing:
        raise _FormatError(f"its vertex element lacks the properties {missing}")
    if fmt == "ascii":
        text = data[body:].decode("ascii", errors="replace").splitlines()
        skip = sum(e[1] for e in elements[:k])
        rows = text[skip : skip + count]
        if len(rows) < count or any(p[1] is not None for p in props):
            if len(rows) < count:
                raise _FormatError(f"it ends before its {count} vertices")
            raise _FormatError("a list property in the vertex element is not read")
        try:
            table = np.array([r.split()[: len(props)] for r in rows], dtype=np.float64)
        except ValueError:
            raise _FormatError("a vertex line is not a row of numbers") from None
        if table.shape != (count, len(props)):
            raise _FormatError("a vertex line has fewer values than properties")
        return table[:, [pnames.index(c) for c in "xyz"]]
    offset = body
    for name, n, pr in elements[: k + 1]:
        if any(p[1] is not None for p in pr):
            raise _FormatError(
                f"element {name!r} has a list property; only fixed-size elements before and "
                "in 'vertex' are read in a binary file"
            )
        try:
            dtype = np.dtype([(p[0], "<" + _PLY_TYPES[p[2]]) for p in pr])
        except KeyError as exc:
            raise _FormatError(f"unknown property type {exc.args[0]!r}") from None
        if name == "vertex":
            if len(data) - offset < n * dtype.itemsize:
                raise _FormatError(f"it ends before its {n} vertices")
            rec = np.frombuffer(data, dtype=dtype, count=n, offset=offset)
            return np.column_stack([rec[c].astype(np.float64) for c in "xyz"])
        offset += n * dtype.itemsize
    raise _FormatError("it has no 'vertex' element")  # pragma: no cover - found above


def _read_pcd(data: bytes) -> NDArray[np.float64]:
    lines, body = _header(data, b"DATA")
    head: dict[str, list[str]] = {}
    for line in lines:
        if not line or line.startswith("#"):
            continue
        words = line.split()
        head[words[0].upper()] = words[1:]
    for key in ("FIELDS", "SIZE", "TYPE", "POINTS", "DATA"):
        if key not in head:
            raise _FormatError(f"its header lacks {key}")
    fields, sizes, types = head["FIELDS"], head["SIZE"], head["TYPE"]
    counts = head.get("COUNT", ["1"] * len(fields))
    if not (len(fields) == len(sizes) == len(types) == len(counts)):
        raise _FormatError("FIELDS, SIZE, TYPE and COUNT have different lengths")
    missing = [c for c in "xyz" if c not in fields]
    if missing:
        raise _FormatError(f"its FIELDS lack {missing}")
    try:
        n = int(head["POINTS"][0])
        counts_i = [int(c) for c in counts]
        dtype = np.dtype(
            [
                (f, "<" + {"F": "f", "I": "i", "U": "u"}[t] + s, (c,) if c > 1 else ())
                for f, s, t, c in zip(fields, sizes, types, counts_i, strict=True)
            ]
        )
    except (ValueError, KeyError, TypeError, IndexError):
        raise _FormatError("bad FIELDS/SIZE/TYPE/COUNT/POINTS values") from None
    kind = head["DATA"][0].lower() if head["DATA"] else ""
    if kind == "ascii":
        rows = data[body:].decode("ascii", errors="replace").split("\n")
        rows = [r for r in rows if r.strip()][:n]
        width = sum(counts_i)
        try:
            table = np.array([r.split()[:width] for r in rows], dtype=np.float64)
        except ValueError:
            raise _FormatError("a point line is not a row of numbers") from None
        if table.shape != (n, width):
            raise _FormatError(f"expected {n} point lines of {width} values")
        start = np.cumsum([0, *counts_i])
        return table[:, [int(start[fields.index(c)]) for c in "xyz"]]
    if kind == "binary":
        if len(data) - body < n * dtype.itemsize:
            raise _FormatError(f"it ends before its {n} points")
        rec = np.frombuffer(data, dtype=dtype, count=n, offset=body)
        return np.column_stack([rec[c].astype(np.float64).reshape(n, -1)[:, 0] for c in "xyz"])
    raise _FormatError(
        f"DATA {kind!r} is not read; save it as 'ascii' or 'binary' (binary_compressed needs "
        "an LZF decoder)"
    )


def _short(value: Any, limit: int = 80) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."

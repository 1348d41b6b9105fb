"""Small argument checks shared by the public entry points."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .errors import InvalidInputError


def as_point(value: ArrayLike, name: str, dim: int | None = None) -> NDArray[np.float64]:
    """A finite 1-D float vector, optionally of a given length."""
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(
            f"{name} must be a vector of numbers, got {value!r}", name=name, value=value
        ) from exc
    if arr.ndim != 1:
        raise InvalidInputError(
            f"{name} must be a 1-D vector, got shape {arr.shape}", name=name, value=value
        )
    if dim is not None and arr.shape[0] != dim:
        raise InvalidInputError(
            f"{name} has {arr.shape[0]} components, expected {dim} (the problem's dimension)",
            name=name,
            value=value,
        )
    if not np.all(np.isfinite(arr)):
        raise InvalidInputError(
            f"{name} must be finite, got {arr.tolist()}", name=name, value=value
        )
    return arr


def positive(
    value: float, name: str, *, allow_zero: bool = False, allow_inf: bool = False
) -> float:
    """A float > 0 (or ≥ 0), finite unless ``allow_inf``."""
    try:
        v = float(value)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(
            f"{name} must be a number, got {value!r}", name=name, value=value
        ) from exc
    bad = np.isnan(v) or (np.isinf(v) and not allow_inf) or (v < 0 if allow_zero else v <= 0)
    if bad:
        need = ">= 0" if allow_zero else "> 0"
        raise InvalidInputError(
            f"{name} must be a finite number {need}, got {value!r}", name=name, value=value
        )
    return v


def positive_int(value: int, name: str, minimum: int = 1) -> int:
    """An integer ≥ ``minimum``."""
    if isinstance(value, bool) or int(value) != value or int(value) < minimum:
        raise InvalidInputError(
            f"{name} must be an integer >= {minimum}, got {value!r}", name=name, value=value
        )
    return int(value)


def finite_numbers(value: Any, n: int, name: str) -> tuple[float, ...]:
    """``value`` as n finite floats (a list of numbers from a file or an argument).

    Raises:
        InvalidInputError: not n numbers, or one of them not finite; the message names
            ``name``.
    """
    try:
        arr = np.array(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        arr = np.full(0, np.nan)
    if arr.shape != (n,) or not np.all(np.isfinite(arr)):
        raise InvalidInputError(
            f"{name} must be a list of {n} finite numbers, got {value!r}", name=name, value=value
        )
    return tuple(float(v) for v in arr)


#: A quaternion whose norm is within this of 1 is normalized; any other one is an error (it is
#: more likely a typo, or Euler angles, than a rounded unit quaternion).
QUATERNION_TOLERANCE = 1e-2


def unit_quaternion(value: Any, what: str) -> tuple[float, float, float, float]:
    """A quaternion [x, y, z, w] checked to be near-unit and normalized.

    Args:
        value: four finite numbers [x, y, z, w].
        what: names the value in error messages (file, entry, field).

    Raises:
        InvalidInputError: not four finite numbers, or a norm farther than
            ``QUATERNION_TOLERANCE`` from 1 (a zero quaternion included).
    """
    q = finite_numbers(value, 4, what)
    norm = float(np.linalg.norm(q))
    if not abs(norm - 1.0) <= QUATERNION_TOLERANCE:
        raise InvalidInputError(
            f"{what} must be a unit quaternion [x, y, z, w] (a nonzero "
            f"quaternion whose norm is within {QUATERNION_TOLERANCE} of 1; it "
            f"is then normalized), got {list(q)} of norm {norm:.6g}",
            name="orientation",
            value=value,
        )
    return (q[0] / norm, q[1] / norm, q[2] / norm, q[3] / norm)


def readable_file(path: Any, where: str, what: str) -> tuple[Path, os.stat_result]:
    """A scene entry's ``file`` as a path and its stat (its time stamp keys the caches).

    Raises:
        InvalidInputError: a path that cannot be read or is not a file, naming ``where``,
            ``what`` (e.g. "mesh file") and the path.
    """
    p = Path(str(path))
    try:
        st = p.stat()
    except OSError as exc:
        raise InvalidInputError(
            f"{where}: field 'file': cannot read {what} {str(p)!r}: {exc.strerror or exc}",
            name="file",
            value=str(p),
        ) from exc
    if not p.is_file():
        raise InvalidInputError(
            f"{where}: field 'file': {str(p)!r} is not a file", name="file", value=str(p)
        )
    return p, st

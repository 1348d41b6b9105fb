"""Small argument checks shared by the public entry points."""

from __future__ import annotations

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

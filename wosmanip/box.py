"""Axis-aligned joint-limit box, with absorbing (u = 0) or reflecting (Neumann) faces."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .errors import InvalidInputError

__all__ = ["Box"]


@dataclass(frozen=True)
class Box:
    """Joint limits lower ≤ q ≤ upper; infinite bounds leave an axis free.

    Absorbing faces are part of the zero-value boundary: they enter the safe radius. Reflecting faces
    are Neumann walls: the walk folds each sampled point back inside by mirror reflection and the
    ball radius ignores them. A folded ball stays free of obstacles because folding is 1-Lipschitz
    and fixes the centre.

    Attributes:
        lower: lower limits, shape (n,), may be -inf.
        upper: upper limits, shape (n,), may be +inf.
        reflecting: True for Neumann faces on every bounded axis, or a per-axis mask of shape (n,).
    """

    lower: NDArray[np.float64]
    upper: NDArray[np.float64]
    reflecting: NDArray[np.bool_]

    def __init__(self, lower: ArrayLike, upper: ArrayLike, reflecting: bool | ArrayLike = False):
        lo = np.array(lower, dtype=float).reshape(-1)
        hi = np.array(upper, dtype=float).reshape(-1)
        if lo.shape != hi.shape:
            raise InvalidInputError(
                f"lower has shape {lo.shape} but upper has {hi.shape}", name="upper", value=upper
            )
        if np.any(np.isnan(lo)) or np.any(np.isnan(hi)) or np.any(lo >= hi):
            raise InvalidInputError(
                f"need lower < upper on every axis, got {lo} and {hi}", name="lower", value=lower
            )
        refl = np.broadcast_to(np.asarray(reflecting, dtype=bool), lo.shape).copy()
        unbounded = ~(np.isfinite(lo) & np.isfinite(hi))
        if np.any(refl & unbounded):
            axes = np.flatnonzero(refl & unbounded).tolist()
            raise InvalidInputError(
                f"reflecting axes need finite limits on both sides; axes {axes} are unbounded",
                name="reflecting",
                value=reflecting,
            )
        for arr in (lo, hi, refl):
            arr.flags.writeable = False
        object.__setattr__(self, "lower", lo)
        object.__setattr__(self, "upper", hi)
        object.__setattr__(self, "reflecting", refl)

    @property
    def dim(self) -> int:
        return int(self.lower.shape[0])

    def contains(self, q: ArrayLike) -> NDArray[np.bool_]:
        """Whether configurations lie inside the closed box; q shape (..., n)."""
        q = np.asarray(q, dtype=float)
        return np.all((q >= self.lower) & (q <= self.upper), axis=-1)

    def face_distance(self, q: ArrayLike, *, absorbing_only: bool = True) -> NDArray[np.float64]:
        """Distance to the nearest (absorbing) face, shape (...,); +inf if there is none."""
        q = np.asarray(q, dtype=float)
        d = np.minimum(q - self.lower, self.upper - q)
        if absorbing_only:
            d = np.where(self.reflecting, np.inf, d)
        return np.min(d, axis=-1)

    def fold(self, q: ArrayLike) -> NDArray[np.float64]:
        """Mirror-fold the reflecting axes of q back into the box; q shape (..., n)."""
        q = np.array(q, dtype=float)
        width = self.upper - self.lower
        t = np.mod(q - self.lower, 2 * np.where(self.reflecting, width, 1.0))
        t = np.where(t > width, 2 * width - t, t)
        return np.where(self.reflecting, self.lower + t, q)

    def axis_kinds(self) -> NDArray[np.int8]:
        """Engine codes per axis: 0 free, 1 absorbing, 2 reflecting."""
        bounded = np.isfinite(self.lower) | np.isfinite(self.upper)
        return np.where(self.reflecting, 2, np.where(bounded, 1, 0)).astype(np.int8)

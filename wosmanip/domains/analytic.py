"""Analytic domains with compiled distances: test oracles and the paper's planar environment."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._validate import as_point, positive, positive_int
from ..errors import InvalidInputError
from .base import CompiledDistance, batched, distance_function

__all__ = ["BallDomain", "PlanarEnvironment", "SlabDomain"]


@distance_function
def _ball_distance(x, data):
    # data = [radius, c_0, ..., c_{n-1}]
    d2 = 0.0
    for a in range(x.shape[0]):
        diff = x[a] - data[1 + a]
        d2 += diff * diff
    return data[0] - np.sqrt(d2)


@distance_function
def _slab_distance(x, data):
    # data = [axis, lower, upper]
    v = x[int(data[0])]
    return min(v - data[1], data[2] - v)


@distance_function
def _planar_distance(x, data):
    # data = [r_o, r_u, r_l]; only the first two coordinates matter (extruded / unbounded axes).
    x0, x1 = x[0], x[1]
    outer = data[0] - np.sqrt(x0 * x0 + x1 * x1)
    du = x1 - data[1]
    upper = np.sqrt(x0 * x0 + du * du) - data[1]
    dl = x1 + data[2]
    lower = np.sqrt(x0 * x0 + dl * dl) - data[2]
    return min(outer, upper, lower)


@dataclass(frozen=True)
class BallDomain:
    """The inside of a ball: distance = radius - |x - center|.

    Attributes:
        center: shape (n,).
        radius: > 0, [length].
    """

    center: NDArray[np.float64]
    radius: float
    compiled: CompiledDistance = field(repr=False, compare=False)

    def __init__(self, center: ArrayLike, radius: float) -> None:
        c = as_point(center, "center")
        r = positive(radius, "radius")
        object.__setattr__(self, "center", c)
        object.__setattr__(self, "radius", r)
        object.__setattr__(self, "compiled", CompiledDistance(_ball_distance, np.r_[r, c]))

    @property
    def dim(self) -> int:
        return int(self.center.shape[0])

    @property
    def lower_bound(self) -> bool:
        """The clearance is a proven lower bound (exact distance)."""
        return True

    def clearance(self, points: NDArray[np.float64]) -> NDArray[np.float64]:
        return batched(self.compiled)(points)


@dataclass(frozen=True)
class SlabDomain:
    """The slab lower < x[axis] < upper in R^n (unbounded along every other axis).

    Attributes:
        dim: dimension n.
        axis: the bounded axis.
        lower, upper: slab faces, [length].
    """

    dim: int
    axis: int
    lower: float
    upper: float
    compiled: CompiledDistance = field(repr=False, compare=False)

    def __init__(self, dim: int, axis: int, lower: float, upper: float) -> None:
        dim = positive_int(dim, "dim", minimum=2)
        if not 0 <= axis < dim:
            raise InvalidInputError(
                f"axis must be in [0, {dim}), got {axis}", name="axis", value=axis
            )
        if not lower < upper:
            raise InvalidInputError(
                f"need lower < upper, got {lower} and {upper}", name="upper", value=upper
            )
        for k, v in (
            ("dim", dim),
            ("axis", int(axis)),
            ("lower", float(lower)),
            ("upper", float(upper)),
        ):
            object.__setattr__(self, k, v)
        data = np.array([axis, lower, upper], dtype=float)
        object.__setattr__(self, "compiled", CompiledDistance(_slab_distance, data))

    def clearance(self, points: NDArray[np.float64]) -> NDArray[np.float64]:
        return batched(self.compiled)(points)


@dataclass(frozen=True)
class PlanarEnvironment:
    """The paper's evaluation environment: an outer disk and two touching disk obstacles.

    Outer disk radius r_o centred at the origin; upper obstacle of radius r_u = k_r·r_o centred at
    (0, r_u); lower obstacle of radius r_l = r_u/2 centred at (0, -r_l). The obstacles touch at the
    origin. For n > 2 the disks are extruded along the third axis and the further axes are left
    unbounded: in both cases the distance depends on the first two coordinates only.

    Attributes:
        k_r: radius scaling parameter (larger means more cluttered); the paper uses 0.2 to 0.6.
        dim: dimension n ≥ 2.
        r_o: outer radius, [length].
    """

    k_r: float = 0.3
    dim: int = 2
    r_o: float = 10.0
    compiled: CompiledDistance = field(repr=False, compare=False, default=None)

    def __post_init__(self) -> None:
        positive(self.k_r, "k_r")
        positive_int(self.dim, "dim", minimum=2)
        positive(self.r_o, "r_o")
        object.__setattr__(self, "compiled", CompiledDistance(_planar_distance, self.params))

    @property
    def r_u(self) -> float:
        return self.k_r * self.r_o

    @property
    def r_l(self) -> float:
        return 0.5 * self.r_u

    @property
    def params(self) -> NDArray[np.float64]:
        return np.array([self.r_o, self.r_u, self.r_l])

    def clearance(self, points: NDArray[np.float64]) -> NDArray[np.float64]:
        return batched(self.compiled)(points)

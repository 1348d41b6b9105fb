"""Goal models of the navigation potential: what u is at the goal.

Both pose -Δu + c·u = f with u = 0 on obstacles (see ``wosmanip.kernels`` for the sign convention):

- ``PointSource``: f = strength·δ_z, as in the paper. Its variance is infinite for n ≥ 4, because
  the source term G_B(x, z) ~ |x - z|^{2-n} is not square-integrable there.
- ``GoalBall``: u = value on a ball (or a union of balls, a goal set) around the goal
  configuration(s), f = 0. This is the navigation-function form of the paper's eq. (2); its
  variance stays bounded in every dimension, and it supports importance sampling.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._validate import as_point, positive
from .errors import InvalidInputError

__all__ = ["GoalBall", "GoalModel", "PointSource"]


@dataclass(frozen=True)
class PointSource:
    """Unit point source at the goal: f = strength·δ(x - position).

    Attributes:
        position: goal configuration z, shape (n,).
        strength: source strength (> 0 gives u > 0).
    """

    position: NDArray[np.float64]
    strength: float = 1.0

    def __init__(self, position: ArrayLike, strength: float = 1.0) -> None:
        object.__setattr__(self, "position", as_point(position, "position"))
        s = float(strength)
        if not np.isfinite(s) or s == 0.0:
            raise InvalidInputError(
                f"strength must be finite and nonzero, got {strength!r}",
                name="strength",
                value=strength,
            )
        object.__setattr__(self, "strength", s)
        self.position.flags.writeable = False

    @property
    def dim(self) -> int:
        return int(self.position.shape[0])

    @property
    def centers(self) -> NDArray[np.float64]:
        """Goal configurations, shape (1, n)."""
        return self.position[None, :]


@dataclass(frozen=True)
class GoalBall:
    """u = value on the union of balls B(center_j, radius); a single goal or a goal set.

    Attributes:
        centers: goal configurations, shape (k, n) (a single (n,) vector is accepted).
        radius: goal-ball radius ρ > 0, [same unit as the configuration].
        value: boundary value on the goal set.
    """

    centers: NDArray[np.float64]
    radius: float
    value: float = field(default=1.0)

    def __init__(self, centers: ArrayLike, radius: float, value: float = 1.0) -> None:
        arr = np.array(centers, dtype=float)
        if arr.ndim == 1:
            arr = as_point(arr, "centers")[None, :]
        if arr.ndim != 2 or arr.shape[0] < 1:
            raise InvalidInputError(
                f"centers must have shape (n,) or (k, n), got {arr.shape}",
                name="centers",
                value=centers,
            )
        if not np.all(np.isfinite(arr)):
            raise InvalidInputError("centers must be finite", name="centers", value=centers)
        arr.flags.writeable = False
        object.__setattr__(self, "centers", arr)
        object.__setattr__(self, "radius", positive(radius, "radius"))
        v = float(value)
        if not np.isfinite(v):
            raise InvalidInputError(
                f"value must be finite, got {value!r}", name="value", value=value
            )
        object.__setattr__(self, "value", v)

    @property
    def dim(self) -> int:
        return int(self.centers.shape[1])


GoalModel = PointSource | GoalBall

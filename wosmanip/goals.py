"""Goal models of the navigation potential: what u is at the goal.

Both pose -Δu + c·u = f with u = 0 on obstacles (see ``wosmanip.green`` for the sign convention):

- ``PointSource``: f = strength·δ_z, as in the paper. Its variance is infinite for n ≥ 4, because
  the source term G_B(x, z) ~ |x - z|^{2-n} is not square-integrable there.
- ``GoalBall``: u = value on a ball (or a union of balls, a goal set) around the goal
  configuration(s), f = 0. This is the navigation-function form of the paper's eq. (2); its
  variance stays bounded in every dimension, and it supports importance sampling.

A goal model packs itself for the walk engine: it names its compiled kernel
(``wosmanip.walk._goals``), gives its parameter block and kernel rows, its deterministic
first-ball term and whether it can guide importance sampling. The engine asks nothing else of it.
A goal set that is a union of rounded boxes (a ball is a rounded box of zero size, a box one of
zero rounding, a slab one with infinite half-widths) runs on the compiled ``rounded_boxes``
kernel, so such a model is a ``GoalModel`` subclass in its own file and nothing more (see
``tests/fixtures/box_goals.py``); another kind of goal set or source also needs a kernel branch.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import green
from ._validate import as_point, positive
from .errors import InvalidInputError

if TYPE_CHECKING:
    from .box import Box

__all__ = ["GoalBall", "GoalModel", "PointSource"]


class GoalModel(ABC):
    """What u is at the goal: a source, a goal set, or both.

    Attributes:
        kernel: name of the compiled kernel of ``wosmanip.walk._goals`` that runs the model.
        centers: goal configurations, shape (k, n) (a field or a property of the subclass).
        boundary_goals: whether a centre on an absorbing boundary (a joint limit) leaves a
            potential to climb: a goal set's value holds inside it, but a point source there
            has u = 0.
    """

    kernel: ClassVar[str]
    boundary_goals: ClassVar[bool] = True
    centers: NDArray[np.float64]

    @property
    def dim(self) -> int:
        return int(self.centers.shape[1])

    @abstractmethod
    def parameters(self) -> NDArray[np.float64]:
        """The parameter block the kernel reads, float64 of shape (``_goals.N_GP``,)."""

    def kernel_rows(self) -> NDArray[np.float64]:
        """The goal rows the kernel reads: the centres (k, n) unless the kernel says otherwise
        (``rounded_boxes`` reads (k, 2n): each box's centre, then its half-widths)."""
        return self.centers

    def first_ball(
        self, x: NDArray[np.float64], radius: float, screening: float, box: Box | None
    ) -> tuple[float, NDArray[np.float64]]:
        """The deterministic part of u(x) and ∇u(x) from the first ball B(x, radius).

        Args:
            x: query point, shape (n,).
            radius: the first ball's radius R_0, [length].
            screening: c ≥ 0.
            box: the joint box (its reflecting faces mirror a source), or None.

        Returns:
            (value term, gradient term (n,)); zeros for a model without a source.
        """
        return 0.0, np.zeros(x.shape[0])

    def distance(self, q: ArrayLike) -> float:
        """Distance from q (n,) to the set where u is prescribed, ≤ 0 inside; +inf if none."""
        return float("inf")

    def check_importance(self, dim: int) -> None:
        """Raise InvalidInputError unless the model can guide importance sampling in ``dim``-D."""
        raise InvalidInputError(
            f"importance sampling needs a goal set (a GoalBall), got a {type(self).__name__}",
            name="importance",
            value=True,
        )


@dataclass(frozen=True)
class PointSource(GoalModel):
    """Unit point source at the goal: f = strength·δ(x - position).

    Attributes:
        position: goal configuration z, shape (n,).
        strength: source strength (> 0 gives u > 0).
    """

    position: NDArray[np.float64]
    strength: float = 1.0
    kernel: ClassVar[str] = "point_source"
    boundary_goals: ClassVar[bool] = False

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
    def centers(self) -> NDArray[np.float64]:
        """Goal configurations, shape (1, n)."""
        return self.position[None, :]

    def parameters(self) -> NDArray[np.float64]:
        return np.array([self.strength, 0.0])

    def first_ball(
        self, x: NDArray[np.float64], radius: float, screening: float, box: Box | None
    ) -> tuple[float, NDArray[np.float64]]:
        # Every image of z inside the first ball contributes: the walks start on its sphere.
        n = x.shape[0]
        value, grad = 0.0, np.zeros(n)
        for img in _source_images(self.position, x, radius, box):
            offset = img - x
            r = float(np.linalg.norm(offset))
            value += self.strength * float(green.green_ball(r, radius, n, screening))
            grad = grad + self.strength * green.green_ball_gradient(offset, radius, n, screening)
        return value, grad

    def check_importance(self, dim: int) -> None:
        raise InvalidInputError(
            "importance sampling needs a GoalBall goal: a point source lies inside the walk's "
            "balls, where the h-transform does not telescope",
            name="importance",
            value=True,
        )


def _source_images(
    z: NDArray[np.float64], x: NDArray[np.float64], radius: float, box: Box | None
) -> list[NDArray[np.float64]]:
    """z and its mirror images across the reflecting faces that lie within ``radius`` of x."""
    images = [z]
    if box is None:
        return images
    for a in np.flatnonzero(box.reflecting):
        lo, hi = box.lower[a], box.upper[a]
        new = []
        for face in (lo, hi):
            if abs(x[a] - face) < radius:
                for img in images:
                    mirrored = img.copy()
                    mirrored[a] = 2.0 * face - img[a]
                    new.append(mirrored)
        images += new
    return [img for img in images if np.linalg.norm(img - x) < radius]


@dataclass(frozen=True)
class GoalBall(GoalModel):
    """u = value on the union of balls B(center_j, radius); a single goal or a goal set.

    Attributes:
        centers: goal configurations, shape (k, n) (a single (n,) vector is accepted).
        radius: goal-ball radius ρ > 0, [same unit as the configuration].
        value: boundary value on the goal set.
    """

    centers: NDArray[np.float64]
    radius: float
    value: float = field(default=1.0)
    kernel: ClassVar[str] = "balls"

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

    def parameters(self) -> NDArray[np.float64]:
        return np.array([self.radius, self.value])

    def distance(self, q: ArrayLike) -> float:
        offsets = np.asarray(q, dtype=float) - self.centers
        return float(np.min(np.linalg.norm(offsets, axis=1))) - self.radius

    def check_importance(self, dim: int) -> None:
        if dim < 3:
            raise InvalidInputError(
                "importance sampling needs dimension n >= 3 (the 2-D Green's function is not "
                f"positive), got n = {dim}",
                name="importance",
                value=True,
            )

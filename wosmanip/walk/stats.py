"""Walk outcomes and the mergeable sums every estimate is computed from."""

from __future__ import annotations

import enum
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..errors import InvalidInputError
from . import _engine as E

__all__ = ["WalkBatch", "WalkOutcome", "WalkStats"]


class WalkOutcome(enum.IntEnum):
    """Why a walk ended."""

    BOUNDARY = E.BOUNDARY  #: entered the ε-shell of an obstacle or absorbing face (u = 0)
    GOAL = E.GOAL  #: entered the ε-shell of the goal set (u = goal value)
    TRUNCATED = E.TRUNCATED  #: reached max_steps; its boundary term is dropped
    ESCAPED = E.ESCAPED  #: safe radius exceeded max_radius (u = 0 at infinity)
    KILLED = E.KILLED  #: weight underflowed below e^-700 (exact to double precision)
    BAD_DISTANCE = E.BAD_DISTANCE  #: the distance function returned NaN (an error is raised)


@dataclass(frozen=True)
class WalkBatch:
    """Raw sums of a set of walks; batches from disjoint walk indices merge.

    ``estimate`` folds its 256-walk blocks into one row as it runs (constant memory); ``merge``
    stacks rows, and ``total`` adds them in order. Merged totals agree with one estimate over
    both walk ranges to rounding; ``estimate(..., previous=...)`` gives the same bits.

    Attributes:
        sums: shape (n_rows, width), see ``_engine`` for the column layout.
        dim: dimension n.
    """

    sums: NDArray[np.float64]
    dim: int

    def merge(self, other: WalkBatch) -> WalkBatch:
        if other.dim != self.dim:
            raise InvalidInputError(f"cannot merge batches of dimension {self.dim} and {other.dim}")
        return WalkBatch(np.vstack([self.sums, other.sums]), self.dim)

    def total(self) -> NDArray[np.float64]:
        """Column totals; max columns take the maximum."""
        tot = self.sums.sum(axis=0)
        tot[E.S_MAX_STEPS] = self.sums[:, E.S_MAX_STEPS].max()
        tot[E.S_MAX_ABS_U] = self.sums[:, E.S_MAX_ABS_U].max()
        return tot


@dataclass(frozen=True)
class WalkStats:
    """Statistics of the walks behind one estimate.

    Attributes:
        n_walks: number of walks.
        mean_steps: mean sphere steps per walk.
        max_steps: largest number of steps of any walk.
        contributed_fraction: share of walks whose value sample was nonzero.
        truncated_fraction: share of walks cut at max_steps.
        outcomes: count of walks per ``WalkOutcome`` name.
        max_weight_share: largest single value sample divided by the sum of all of them; near 1 it
            means one walk carries the estimate (heavy-tailed weights).
    """

    n_walks: int
    mean_steps: float
    max_steps: int
    contributed_fraction: float
    truncated_fraction: float
    outcomes: dict[str, int]
    max_weight_share: float

    @classmethod
    def from_batch(cls, batch: WalkBatch) -> WalkStats:
        t = batch.total()
        n = int(t[E.S_COUNT])
        outcomes = {o.name.lower(): int(t[E.S_OUTCOMES + o.value]) for o in WalkOutcome}
        total_u = abs(t[E.S_SUM_U])
        share = float(t[E.S_MAX_ABS_U] / total_u) if total_u > 0 else 0.0
        return cls(
            n_walks=n,
            mean_steps=float(t[E.S_STEPS] / n),
            max_steps=int(t[E.S_MAX_STEPS]),
            contributed_fraction=float(t[E.S_CONTRIB] / n),
            truncated_fraction=outcomes["truncated"] / n,
            outcomes=outcomes,
            max_weight_share=share,
        )

    @property
    def total_steps(self) -> int:
        """Total sphere steps, i.e. distance queries made by the walks."""
        return round(self.mean_steps * self.n_walks)
